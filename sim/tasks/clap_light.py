"""``clap-light``: the paper's task (phototaxis, then antiphototaxis after a clap), written through the parts API.

World: the square arena with walls (the centre is clamped inside them), a point light at a corner.
Sensors: the sound bit (1 only at a clap step) on role ``sound``, the light sector 1..8 as a 4-bit
code (reflected Gray code by default) on role ``light``; with sensor noise the sector is replaced by a
neighbour.  Actuators: two binary wheels.  Trials: :class:`sim.task_config.TaskConfig` (start near the
corner opposite the light, a clap uniform in {500..650}, one random rotation).  Score: 1 when the move
made the distance to the light strictly smaller (before the clap) or larger (after it).

The task is a :class:`sim.tasks.composed.ComposedTask`: its four parts (:func:`sense`, :func:`noise`,
:func:`sim.tasks.parts.binary_wheels`, :func:`sim.tasks.parts.arena_walls`, :func:`score`) make the one compiled
kernel (:mod:`sim._kernels.composed`, which :mod:`sim.kernel` calls) and the readable runner; two lane stages
(:mod:`sim._kernels.clap_light_lanes`) give the kernel the same results in SIMD loops.  The independent
readable reference (:mod:`sim.reference`) and the exact re-simulation of the design loop (:mod:`sim.incremental`)
run the same physics; tests check all of them bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from sim.coupling import LIGHT_CODES, Coupling
from sim.network import BooleanNetwork
from sim.task_config import TaskConfig
from sim.tasks.api import Sensor, register
from sim.tasks.composed import ComposedTask
from sim.tasks.parts import Parts, arena_walls, binary_wheels
from sim.trace import SensorTrace, Trace
from sim.trials import TrialBatch, TrialSpec
from sim.world import WorldConfig, distance2, sector_cs, sense_sector

__all__ = ["ClapLight"]


def sense(x, y, c, s, t, clap, E, values, bits):
    """The sound bit (1 at a clap step), then the 4-bit code of the light sector, most significant bit first; the
    sector is kept in ``values[0]`` for :func:`noise` (not recorded: the trace decodes it from the light bits)."""
    bits[0] = 1 if clap else 0
    sec = sector_cs(x, y, c, s, E.light_x, E.light_y)
    values[0] = sec
    _encode(sec, E, bits)
    return 0.0


def _encode(sec, E, bits):
    code = E.code[sec]
    for b in range(4):
        bits[1 + b] = (code >> (3 - b)) & 1


def noise(offset, values, bits, E):
    """Sensor noise: the sector shifted by ``offset`` (cyclically in 1..8), encoded again."""
    sec = sense_sector(int(values[0]), offset)
    values[0] = sec
    _encode(sec, E, bits)


def score(x, y, nx, ny, outs, reading, bits, blocked, phase, E):
    """The paper's score: nearer the light in an even phase (before the clap), farther in an odd one."""
    before = distance2(x, y, E.light_x, E.light_y)
    after = distance2(nx, ny, E.light_x, E.light_y)
    if phase & 1:
        return 1.0 if after > before else 0.0
    return 1.0 if after < before else 0.0


@register
@dataclass(frozen=True, kw_only=True)
class ClapLight(ComposedTask):
    """The paper's task: go towards the light until a clap, then away from it."""

    NAME: ClassVar[str] = "clap-light"
    DESCRIPTION: ClassVar[str] = "the paper's task: phototaxis until a clap, then antiphototaxis (sound + 4-bit light code)"
    COUPLING: ClassVar[type] = Coupling
    SUCCESS_ERROR: ClassVar[float] = 0.25
    """*Assumed*: the paper's successful runs are well separated from the ≈ 0.5 'phototaxis only' ones."""

    world: WorldConfig = field(default_factory=WorldConfig)
    trials: TaskConfig = field(default_factory=TaskConfig)
    coupling: Coupling = field(default_factory=Coupling)

    @classmethod
    def default(cls) -> ClapLight:
        """The paper's defaults (docs/architecture.md)."""
        return cls()

    def sensors(self) -> tuple[Sensor, ...]:
        """Sound, then the light code."""
        return (
            Sensor("sound", ("sound",), 1, "1 only at a clap step, else 0"),
            Sensor("light", ("light",), 4, f"sector 1..8 of the light's bearing (1 = ahead, clockwise) as the 4-bit "
                   f"{self.coupling.light_code} code, most significant bit first"),
        )

    def elements(self) -> dict[str, Any]:
        """The arena and the light."""
        return {**super().elements(), "light": (self.world.light_x, self.world.light_y)}

    def score_doc(self) -> str:
        """Score and error in words."""
        return ("s_t = 1 if the move made the distance to the light strictly smaller (before the clap, and in every even "
                "phase) or strictly larger (after it); E = alpha (1 - S_before / t_c) + (1 - alpha)(1 - S_after / (T - t_c))")

    def parts(self) -> Parts:
        """:func:`sense` and :func:`noise`, two binary wheels, the walls' clamp, :func:`score`, and the lane stages."""
        from sim._kernels.clap_light_lanes import move_lanes, sense_lanes  # (numba: imported when a kernel is made)

        return Parts(sense=sense, actuate=binary_wheels, constrain=arena_walls, score=score, noise=noise, sense_lanes=sense_lanes,
                     move_lanes=move_lanes)

    def element_values(self) -> dict[str, Any]:
        """The light code of sector k at index k (index 0 unused), the same as the lane stages take it (``cv``:
        :func:`~sim._kernels.primitives.code_values`; ``nib``: :func:`~sim._kernels.primitives.code_nibbles`), and
        the two noiseless pivots' constants."""
        from sim._kernels.primitives import code_nibbles, code_values, pivot_table

        table = np.ascontiguousarray(self.coupling.code_table, dtype=np.uint8)
        return {"code": np.array((0, *LIGHT_CODES[self.coupling.light_code]), dtype=np.int64), "cv": code_values(table),
                "nib": int(code_nibbles(table)), "pivots": pivot_table(self.world)}

    def input_columns(self) -> tuple[str, ...]:
        """None beyond the paper's ``sector`` and ``sound`` columns."""
        return ()

    def simulate(self, net: BooleanNetwork, specs: Sequence[TrialSpec] | TrialBatch, *, update=None) -> Trace:
        """Every trial with the composed kernel, recorded as the paper's :class:`~sim.trace.Trace` (the perceived
        sector, the sound, the two wheels, 0/1 scores)."""
        return self._paper_trace(super().simulate(net, specs, update=update))

    def composed_reference(self, net: BooleanNetwork, specs: Sequence[TrialSpec], *, update=None) -> Trace:
        """Every trial with the readable runner of the parts (:func:`sim.tasks.runner.run_reference`)."""
        return self._paper_trace(super().reference(net, specs, update=update))

    def reference(self, net: BooleanNetwork, specs: Sequence[TrialSpec], *, update=None) -> Trace:
        """:func:`sim.reference.run_reference`: the paper's readable runner, written apart from the parts."""
        from sim.reference import run_reference

        return run_reference(net, specs, coupling=self.coupling, world=self.world, task=self.trials, update=update)

    def _paper_trace(self, tr: SensorTrace) -> Trace:
        """A composed trace of the paper's task as the paper's :class:`~sim.trace.Trace`: the perceived sector decoded
        from the recorded light bits (the code is one-to-one), 0/1 scores."""
        weights = np.array([8, 4, 2, 1], dtype=np.int64)
        sector_of = np.zeros(16, dtype=np.uint8)
        for k in range(1, 9):
            sector_of[int(self.coupling.code_table[k] @ weights)] = k
        sector = sector_of[tr.sensors[..., 1:5].astype(np.int64) @ weights]
        return Trace(tr.states, tr.pose, sector, tr.sound, tr.left, tr.right, tr.score.astype(np.uint8), tr.final_pose, tr.errors)
