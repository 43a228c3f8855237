"""A Gymnasium-style single-trial environment of the e-puck in the paper's arena.

The environment is the world only; the Boolean network is the policy.  Like ``gymnasium.Env``::

    env = EpuckEnv(world=WorldConfig(), task=TaskConfig())
    obs, info = env.reset(seed=3)               # or options={"spec": TrialSpec(...)}
    while True:
        obs, score, terminated, truncated, info = env.step((left, right))
        if terminated:
            break

An observation is ``{"sector": 1..8, "sound": 0/1, "step": t}`` for the step about to be taken,
read at the current pose (after that step's perturbation, if any).  ``step(action)`` moves the robot
for ``dt`` with the binary wheel commands and returns the score of that move.

The environment calls the same physics functions as the compiled kernel (:mod:`sim.world`).
"""

from __future__ import annotations

import numpy as np

from logs.errors import ParameterError
from sim.trials import TrialSpec, make_trials, noise_arrays
from sim.task import TaskConfig
from sim.world import WorldConfig, distance2, heading_vector, move_cs, pivot_constants, sector_cs, sense_sector, turn

__all__ = ["EpuckEnv"]


class EpuckEnv:
    """One trial of the e-puck task (Gymnasium-like ``reset``/``step``)."""

    metadata = {"render_modes": []}

    def __init__(self, *, world: WorldConfig | None = None, task: TaskConfig | None = None, n_nodes: int = 20) -> None:
        self.world = world or WorldConfig()
        self.task = task or TaskConfig()
        self.n_nodes = n_nodes
        self.spec: TrialSpec | None = None
        self._rng: np.random.Generator | None = None
        self.t = 0

    # --------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a trial: from ``options["spec"]`` if given, else a spec drawn from the environment's stream.

        Like Gymnasium, ``seed`` re-seeds that stream; ``reset()`` without a seed continues it, so
        successive trials differ.

        Returns
        -------
        observation : dict
        info : dict  (holds the spec)
        """
        spec = (options or {}).get("spec")
        if seed is not None or self._rng is None:
            self._rng = np.random.default_rng(seed)
        if spec is None:
            spec_seed = seed if seed is not None else int(self._rng.integers(2**63 - 1))
            spec = make_trials(1, self.task, self.n_nodes, spec_seed)[0]
        spec.check(len(spec.state0), self.task.steps)
        self.spec = spec
        self.x, self.y, self.theta = spec.x, spec.y, spec.heading
        self.c, self.s = heading_vector(self.theta)
        self.offset, self.factor = noise_arrays(spec.noise_seed, self.task.steps, self.world)
        self.claps = set(spec.claps)
        self.t = 1
        self._perturb()
        return self._observe(), {"spec": spec}

    def step(self, action):
        """Move for one control step with wheel commands ``action = (left, right)`` in {0, 1}.

        Returns
        -------
        observation, score, terminated, truncated, info
            ``score`` is 1 when the move went the right way (towards the light before the first clap,
            away after it, alternating at later claps).
        """
        if self.spec is None:
            raise ParameterError("The environment must be reset() before step().")
        if self.t > self.task.steps:
            raise ParameterError(f"The trial is over (T = {self.task.steps} steps); call reset().")
        left, right = (int(a) for a in action)
        w = self.world
        v_left = w.speed * self.factor[self.t - 1, 0] if left else 0.0
        v_right = w.speed * self.factor[self.t - 1, 1] if right else 0.0
        before = distance2(self.x, self.y, w.light_x, w.light_y)
        pc = pivot_constants(v_left, v_right, w.dt, w.wheel_base) if v_left != v_right else (0.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        self.x, self.y, self.theta, self.c, self.s = move_cs(
            self.x, self.y, self.theta, self.c, self.s, v_left, v_right, w.dt, *pc, w.lo, w.hi
        )
        after = distance2(self.x, self.y, w.light_x, w.light_y)
        phase = sum(1 for c in self.claps if c < self.t)
        score = int(after < before) if phase % 2 == 0 else int(after > before)
        self.t += 1
        terminated = self.t > self.task.steps
        if not terminated:
            self._perturb()
        obs = None if terminated else self._observe()
        return obs, score, terminated, False, {"pose": self.pose}

    @property
    def pose(self) -> tuple[float, float, float]:
        """Current (x, y, heading)."""
        return (self.x, self.y, self.theta)

    # --------------------------------------------------------------------------------
    def _perturb(self) -> None:
        if self.t == self.spec.perturb_step:
            self.theta = turn(self.theta, self.spec.perturb_angle)
            self.c, self.s = heading_vector(self.theta)

    def _observe(self) -> dict:
        w = self.world
        sector = sector_cs(self.x, self.y, self.c, self.s, w.light_x, w.light_y)
        sector = sense_sector(sector, int(self.offset[self.t - 1]))
        return {"sector": sector, "sound": int(self.t in self.claps), "step": self.t}
