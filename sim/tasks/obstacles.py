"""``obstacles``: obstacle avoidance with the e-puck's 8 IR proximity sensors.

The standard evolutionary-robotics task "go straight, fast, away from obstacles" (Floreano and
Mondada's fitness ``V (1 - sqrt(dv)) (1 - i)``), with the per-step objective of Braccini, Roli et al.'s
BN robots (their public controllers):

    s_t = (1 - pmax_t) (1 - sqrt(|vl_t - vr_t|)) (vl_t + vr_t) / 2,

``pmax_t`` the largest of the 8 continuous proximity readings (in [0, 1]) read at step t and ``vl, vr``
the wheel commands normalised to [0, 1].  With binary wheels ``(1 - sqrt|vl - vr|)(vl + vr)/2`` is 1 when
both wheels run and 0 otherwise, so ``s_t = 1 - pmax_t`` when the robot drives straight and 0 when it
turns or stops.  The former score is kept as the ``binary`` objective (``objective="binary"``): 1 iff both
wheels run, the move was not blocked by a contact and no input bit was set.  The trial error is
``E = 1 - sum_t s_t / T`` (one phase; no clap).  World, sensors (the readings, and the input bits
thresholded from them) and contact (the robot slides along what it touches and can always turn):
:mod:`sim.tasks.obstacle_world`.  Trials: start anywhere the body fits (uniform in the arena, drawn again
until it overlaps nothing), heading uniform, BN state zeros, no perturbation by default.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from logs.errors import ParameterError
from sim.coupling import ProxCoupling
from sim.task_config import TaskConfig
from sim.tasks.api import Sensor, Task, register
from sim.tasks.composed import ComposedTask
from sim.tasks.obstacle_world import ObstacleArena, collides, contact_move, prox_readings, step_score
from sim.tasks.parts import Parts, binary_wheels
from sim.world import WorldConfig, move_cs, pivot_constants

__all__ = ["Obstacles", "obstacle_trials"]


OBJECTIVES: tuple[str, ...] = ("proximity", "binary")
"""The per-step objectives of the task (:func:`sim.tasks.obstacle_world.step_score`; its code is the index here)."""


def obstacle_trials(world: WorldConfig | None = None, *, steps: int = 1000) -> TaskConfig:
    """The default trial distribution: T steps, no clap, no perturbation, start anywhere in the arena (*assumed*)."""
    w = world or WorldConfig()
    return TaskConfig(steps=steps, n_claps=0, perturb=False, start_box=(w.lo, w.hi, w.lo, w.hi))


def _sense(x, y, c, s, t, clap, E, values, bits):
    """The 8 readings and bits at the pose (:func:`sim.tasks.obstacle_world.prox_readings`); returns the largest reading."""
    return prox_readings(x, y, c, s, E.sensors, E.offset, E.lookup, E.threshold, E.size, E.boxes, E.cylinders, values, bits)


def _contact(x, y, nx, ny, E):
    """Slide along what the move touches (:func:`sim.tasks.obstacle_world.contact_move`)."""
    return contact_move(x, y, nx, ny, E.radius, E.size, E.boxes, E.cylinders)


def _score(x, y, nx, ny, outs, reading, bits, blocked, phase, E):
    """The objective's score of the step (:func:`sim.tasks.obstacle_world.step_score`; ``reading`` is pmax)."""
    near = False
    for b in range(bits.shape[0]):
        if bits[b]:
            near = True
    return step_score(E.objective, float(outs[0]), float(outs[1]), reading, near, blocked)


@register
@dataclass(frozen=True, kw_only=True)
class Obstacles(ComposedTask):
    """Obstacle avoidance: go straight and fast, away from walls and obstacles."""

    NAME: ClassVar[str] = "obstacles"
    DESCRIPTION: ClassVar[str] = "obstacle avoidance: go straight, fast, away from walls and obstacles (8 IR proximity bits)"
    COUPLING: ClassVar[type] = ProxCoupling
    SUCCESS_ERROR: ClassVar[float] = 0.5
    """*Assumed*, as the adaptation study of docs/studies.md (the hand-made avoider's median test error is about 0.65)."""

    world: WorldConfig = field(default_factory=WorldConfig)
    trials: TaskConfig = field(default_factory=obstacle_trials)
    coupling: ProxCoupling = field(default_factory=ProxCoupling)
    arena: ObstacleArena = field(default_factory=ObstacleArena)
    """The obstacles and the proximity sensors."""
    objective: str = "proximity"
    """The per-step score: ``"proximity"`` (Braccini et al.'s, with the continuous readings) or ``"binary"``
    (1 iff straight, unblocked and no input bit set)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"The 'objective' parameter must be one of {list(OBJECTIVES)}; got {self.objective!r}.")
        if self.world.sensor_noise > 0:
            raise ParameterError(
                f"The obstacles task has no light sensor, so 'sensor_noise' must be 0; got {self.world.sensor_noise}."
            )
        if self.trials.n_claps != 0:
            raise ParameterError(f"The obstacles task has no clap: 'n_claps' must be 0; got {self.trials.n_claps}.")

    @classmethod
    def default(cls) -> Obstacles:
        """The documented default layout and sensors."""
        return cls()

    @classmethod
    def _extra_from_params(cls, params: Mapping[str, Any], base: Task) -> dict[str, Any]:
        return {"arena": ObstacleArena.from_dict(params["arena"]) if "arena" in params else base.arena,
                "objective": str(params.get("objective", base.objective))}

    def params(self) -> dict[str, Any]:
        """World, trials, coupling, the obstacle arena and the objective."""
        return {**super().params(), "arena": self.arena.to_dict(), "objective": self.objective}

    @property
    def score_dtype(self) -> str:
        """``"<f8"``: the default objective scores a step with a real number; the binary one 0/1 (``"u1"``)."""
        return "u1" if self.objective == "binary" else "<f8"

    @property
    def objective_code(self) -> int:
        """The objective's code for :func:`sim.tasks.obstacle_world.step_score` (its index in :data:`OBJECTIVES`)."""
        return OBJECTIVES.index(self.objective)

    def sensors(self) -> tuple[Sensor, ...]:
        """The 8 proximity sensors."""
        return tuple(
            Sensor(f"prox{i + 1}", ("prox",), 1, f"e-puck ps{i} (axis {np.degrees(a):+.0f} deg from the heading): 1 when its "
                   f"reading (Webots' e-puck IR response to the distance along its axis, in [0, 1]) is above "
                   f"{self.arena.prox_threshold}")
            for i, a in enumerate(self.arena.prox_angles)
        )

    def elements(self) -> dict[str, Any]:
        """The arena and the obstacles."""
        obstacles = [{"box": list(b)} for b in self.arena.boxes] + [{"cylinder": list(c)} for c in self.arena.cylinders]
        return {**super().elements(), "obstacles": obstacles}

    def score_doc(self) -> str:
        """Score and error in words."""
        if self.objective == "binary":
            return ("s_t = 1 iff both wheels are on, the move was not blocked by a contact and no proximity bit was set "
                    "at step t; E = 1 - sum_t s_t / T")
        return ("s_t = (1 - pmax)(1 - sqrt|vl - vr|)(vl + vr)/2 with pmax the largest proximity reading in [0, 1] "
                "and the wheels in {0, 1} (1 - pmax when both run, else 0); E = 1 - sum_t s_t / T")

    def is_free(self, x: float, y: float) -> bool:
        """Whether the body fits at (x, y) (no wall or obstacle overlapped)."""
        a = self.arena
        return not collides(x, y, self.world.body_radius, self.world.arena_size, a.box_array, a.cylinder_array)

    # ------------------------------------------------------------------ parts (the kernel and the reference runner)
    def parts(self) -> Parts:
        """Sense the 8 proximity readings, two binary wheels, slide along contacts, score by the objective."""
        return Parts(sense=_sense, actuate=binary_wheels, constrain=_contact, score=_score, n_values=8)

    def element_values(self) -> dict[str, Any]:
        """The obstacles, the sensors' axes and response curve, the threshold and the objective's code."""
        a = self.arena
        return {"boxes": a.box_array, "cylinders": a.cylinder_array, "sensors": a.sensor_array, "offset": float(a.sensor_offset),
                "lookup": a.lookup_array, "threshold": float(a.prox_threshold), "objective": int(self.objective_code)}

    # ----------------------------------------------------------------- one step of the world, for the readable runners
    @cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arena as arrays, made once: boxes, cylinders, sensor axes, the IR response curve."""
        a = self.arena
        return a.box_array, a.cylinder_array, a.sensor_array, a.lookup_array

    def sense(self, x: float, y: float, c: float, s: float, values: np.ndarray, bits: np.ndarray) -> float:
        """Fill ``values`` (8 readings in [0, 1]) and ``bits`` (the network's input bits) at the pose; returns pmax.

        The readable runners' sensing (:meth:`reference`, :class:`sim.obstacle_env.ObstacleEnv`), the same
        function the kernel compiles (:func:`sim.tasks.obstacle_world.prox_readings`).
        """
        a, w = self.arena, self.world
        boxes, cyls, sens, lookup = self._arrays
        return prox_readings(x, y, c, s, sens, a.sensor_offset, lookup, a.prox_threshold, w.arena_size, boxes, cyls, values, bits)

    def move(self, x: float, y: float, theta: float, c: float, s: float, left: int, right: int,
             factor: np.ndarray) -> tuple[float, float, float, float, float, bool]:
        """The pose after a step of wheel commands ``left``, ``right`` (0/1) with the trial's wheel-speed
        ``factor`` row of this step: ``(x, y, theta, c, s, blocked)``, sliding along a contact
        (:func:`sim.tasks.obstacle_world.contact_move`)."""
        w = self.world
        vl = w.speed * factor[0] if left else 0.0
        vr = w.speed * factor[1] if right else 0.0
        pc = pivot_constants(vl, vr, w.dt, w.wheel_base) if vl != vr else (0.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        inf = float("inf")
        nx, ny, theta, c, s = move_cs(x, y, theta, c, s, vl, vr, w.dt, *pc, -inf, inf)
        boxes, cyls, _, _ = self._arrays
        x, y, blocked = contact_move(x, y, nx, ny, w.body_radius, w.arena_size, boxes, cyls)
        return x, y, theta, c, s, bool(blocked)

    def score(self, left: int, right: int, pmax: float, near: bool, blocked: bool) -> float:
        """The step's score under the task's objective (:func:`sim.tasks.obstacle_world.step_score`)."""
        return float(step_score(self.objective_code, float(left), float(right), pmax, near, blocked))
