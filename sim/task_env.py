"""A Gymnasium environment of one trial of any task given by its parts (:class:`sim.tasks.composed.ComposedTask`).

As :class:`sim.env.EpuckEnv` for the paper's task, the environment is the world only and the network (or any
controller) is the policy::

    import gymnasium as gym

    env = gym.make("sim.env:bnrobotics/EpuckPhototaxisObstacles-v0")  # or TaskEnv(task="phototaxis-obstacles")
    obs, info = env.reset(seed=3)
    obs, reward, terminated, truncated, info = env.step([1, 1])

* Observation (``Dict``): ``{"inputs": M bits, "step": t}``: the task's input bits (in the coupling's input
  order, :meth:`sim.tasks.Task.input_columns` names them) read at the pose of the step about to be taken
  (after that step's perturbation, if any); after the last step (``t = T + 1``) the bits at the final pose.
* Action (``MultiBinary(O)``): the output bits (the wheel commands ``(left, right)`` for the built-in tasks),
  each 0 or 1; anything else raises a ``ValueError`` (:func:`sim.env.check_action`).
* Reward: the step's score (the task's ``score`` part); the trial's error is ``1 - sum_p c_p S_p`` over its
  phases (:mod:`sim.scoring`; ``1 - mean reward`` for a one-phase task).
* The episode terminates after T steps (``task.trials.steps``); it is never truncated.

``reset(seed=s)`` runs the trial ``task.make_trials(1, n_nodes, s)[0]``.  A step is the one of the readable runner
(:func:`sim.tasks.runner.run_reference`) with the network taken out: the same parts (``sense`` and, in a noisy
world, ``noise``, ``actuate``, ``constrain``, ``score``) called as plain Python in the same order, so a network driven through the
environment gives the runner's trace bit for bit (tested).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from logs.errors import ParameterError
from sim.env import TrialEnv, check_action
from sim.tasks import get_task
from sim.tasks.composed import ComposedTask
from sim.trials import TrialSpec, noise_arrays
from sim.world import move_cs, pivot_constants

__all__ = ["TaskEnv", "task_observation_space"]


def task_observation_space(task: ComposedTask) -> spaces.Dict:
    """The observation space of one trial of ``task``: its M input bits and the step 1..T+1."""
    return spaces.Dict({"inputs": spaces.MultiBinary(len(task.coupling.input_nodes)),
                        "step": spaces.Discrete(task.trials.steps + 1, start=1)})


class TaskEnv(TrialEnv):
    """One trial of a composed task as a :class:`gymnasium.Env`.

    Parameters
    ----------
    task : ComposedTask or str, default="phototaxis-obstacles"
        The task, or the registered name of one (its defaults).
    n_nodes : int, default=20
        Size of the initial BN state drawn into each trial spec (for the policy; the environment does not run
        the network).
    render_mode : None
        No rendering.

    Attributes
    ----------
    trial : TrialSpec or None
        The trial being run (None before the first reset).
    """

    metadata = {"render_modes": [], "render_fps": 10}

    def __init__(self, *, task: ComposedTask | str = "phototaxis-obstacles", n_nodes: int = 20, render_mode: None = None) -> None:
        if render_mode is not None:
            raise ParameterError(f"The 'render_mode' parameter must be None (the environment does not render); got {render_mode!r}.")
        t = get_task(task) if isinstance(task, str) else task
        if not isinstance(t, ComposedTask):
            raise ParameterError(f"The 'task' parameter must be a task given by its parts (a ComposedTask) or its name; "
                                 f"got {type(t).__name__}.")
        if isinstance(n_nodes, bool) or not isinstance(n_nodes, (int, np.integer)) or n_nodes < 1:
            raise ParameterError(f"The 'n_nodes' parameter must be a positive integer; got {n_nodes!r}.")
        self.task = t
        self.n_nodes = int(n_nodes)
        self.render_mode = render_mode
        self.parts = t.parts()
        self.elements = t.reference_elements()
        self.n_inputs, self.n_outputs = len(t.coupling.input_nodes), len(t.coupling.output_nodes)
        self.observation_space = task_observation_space(t)
        self.action_space = spaces.MultiBinary(self.n_outputs)
        self.trial: TrialSpec | None = None
        self.t = 0
        # the parts' buffers, sized as the readable runner sizes them
        self._bits = np.zeros(max(self.n_inputs, 1), dtype=np.uint8)
        self._values = np.zeros(max(self.parts.n_values, 8))
        self._outs = np.zeros(max(self.n_outputs, 2), dtype=np.uint8)
        self._reading = 0.0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a trial: ``options["trial"]`` if given, else the trial of ``seed`` or the next one of the stream.

        Returns
        -------
        observation : dict
        info : dict
            ``{"trial": TrialSpec}``.
        """
        T = self.task.trials.steps
        spec = self._start(seed, options, lambda s: self.task.make_trials(1, self.n_nodes, s)[0], T)
        self.offset, self.factor = noise_arrays(spec.noise_seed, T, self.task.world)
        self._perturb()
        return self._observe(), {"trial": spec}

    def _phase(self) -> tuple[int, bool]:
        """(the trial's phase at step ``t``: the claps before it; whether ``t`` is a clap step)."""
        claps = self.trial.claps
        return sum(1 for c in claps if c < self.t), any(c == self.t for c in claps)

    def step(self, action):
        """Drive the outputs ``action`` (0/1 each) for one control step.

        Returns
        -------
        observation, reward, terminated, truncated, info
            ``reward`` is the score of the step; ``info["pose"]`` is the pose after the step (and after the next
            step's perturbation), ``info["blocked"]`` whether the constraint changed the move, ``info["values"]``
            the continuous readings the task's sensors reported with the observation the action answered.
        """
        if self.trial is None:
            raise ParameterError("The environment must be reset() before step().")
        T = self.task.trials.steps
        if self.t > T:
            raise ParameterError(f"The trial is over (T = {T} steps); call reset().")
        a = check_action(action, (self.n_outputs,))
        w, p, E = self.task.world, self.parts, self.elements
        self._outs[: self.n_outputs] = a
        phase, _ = self._phase()
        values = self._values[: p.n_values].copy()
        vl, vr = p.actuate(self._outs, E)
        if w.actuator_noise > 0.0:
            vl, vr = vl * self.factor[self.t - 1][0], vr * self.factor[self.t - 1][1]
        pc = pivot_constants(vl, vr, w.dt, w.wheel_base) if vl != vr else (0.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        inf = float("inf")
        nx, ny, self.theta, self.c, self.s = move_cs(self.x, self.y, self.theta, self.c, self.s, vl, vr, w.dt, *pc, -inf, inf)
        x1, y1, blocked = p.constrain(self.x, self.y, nx, ny, E)
        score = float(p.score(self.x, self.y, x1, y1, self._outs, self._reading, self._bits, bool(blocked), phase, E))
        self.x, self.y = x1, y1
        self.t += 1
        terminated = self.t > T
        if not terminated:
            self._perturb()
        return self._observe(), score, terminated, False, {"pose": self.pose, "blocked": bool(blocked), "values": values}

    def _observe(self) -> dict:
        _, clap = self._phase()
        self._reading = float(self.parts.sense(self.x, self.y, self.c, self.s, self.t, clap, self.elements, self._values, self._bits))
        if self.task.world.noisy and self.parts.noise is not None and self.t <= self.task.trials.steps:
            self.parts.noise(int(self.offset[self.t - 1]), self._values, self._bits, self.elements)
        return {"inputs": self._bits[: self.n_inputs].astype(np.int8), "step": np.int64(self.t)}
