"""Tasks given by their parts: one compiled kernel and one readable runner for every such task.

Subclass :class:`ComposedTask`, give it a :attr:`~sim.tasks.Task.NAME`, a coupling class (its roles), its
sensors (:meth:`~sim.tasks.Task.sensors`, for the docs and the checks), its trials and the four parts
(:meth:`ComposedTask.parts`, :mod:`sim.tasks.parts`), and every runner exists: :meth:`~ComposedTask.simulate`
and :meth:`~ComposedTask.evaluate` run the composed kernel (:mod:`sim._kernels.composed`),
:meth:`~ComposedTask.reference` the readable runner (:mod:`sim.tasks.runner`), bit for bit the same.  The parts
read the task's numbers and arrays from one record, ``E``: the world's constants (:meth:`world_values`) and
the task's own (:meth:`element_values`).

A task says which exact shortcuts of the descent hold for it (:meth:`~sim.tasks.Task.shortcuts`): the read-set
shortcut (a flip of an entry no trial read changes nothing) holds for every task and is always used; early
rejection where no step score exceeds 1 (:attr:`~sim.tasks.Task.SCORES_AT_MOST_ONE`, checked by the readable
runner); and exact partial re-simulation (:attr:`~sim.tasks.Task.INCREMENTAL`, true here), which
:mod:`sim.incremental.composed` builds from the same parts as the kernel.
"""

from __future__ import annotations

import functools
import hashlib
import weakref
from collections import namedtuple
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from logs.errors import ParameterError
from sim._kernels.kernel_types import BOUND_MARGIN, Evaluation, Options, entry_point, errors_of, interruptible
from sim.coupling import CouplingBase
from sim.network import BooleanNetwork
from sim.task_config import TaskConfig
from sim.tasks.api import Task
from sim.tasks.parts import LANE_STAGES, OPTIONAL_PARTS, PART_NAMES, Parts, part_digest
from sim.trace import SensorTrace
from sim.trials import TrialBatch, TrialSpec, make_trials
from sim.world import WorldConfig

if TYPE_CHECKING:
    from sim._kernels.kernel_types import KernelNetwork

__all__ = ["ComposedTask"]

_KERNEL_SOURCES = ("_kernels/composed.py", "_kernels/primitives.py", "_kernels/update_kernel.py", "_kernels/simd_update.py",
                   "_kernels/lane_masks.py", "_kernels/clap_light_lanes.py", "world.py", "tasks/parts.py")


@functools.lru_cache(maxsize=1)
def _kernel_sources_digest() -> str:
    """A digest of the sources the composed kernel is compiled from besides the parts."""
    import numba

    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256(numba.__version__.encode())
    for rel in _KERNEL_SOURCES:
        h.update((root / rel).read_bytes())
    return h.hexdigest()


def _value(name: str, v: Any) -> Any:
    """An element value as the kernel takes it: a float, an int, a bool or a contiguous array."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, (np.ndarray, list, tuple)):
        a = np.ascontiguousarray(v)
        if a.dtype.kind not in "biuf":
            raise ParameterError(f"The element {name!r} must be numbers; got an array of {a.dtype}.")
        return a.astype(np.float64) if a.dtype.kind == "f" else a
    raise ParameterError(f"The element {name!r} must be a number or an array of numbers; got {type(v).__name__}.")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    skip = ("\x1b", "During:", "File ", "Failed in nopython mode pipeline", "Failed in object mode pipeline")
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith(skip)]
    return lines[0] if lines else type(exc).__name__


def _selection(n: int) -> np.ndarray:
    """``arange(n)`` as int64, one shared array per ``n`` (the kernel never writes it)."""
    sel = _ALL.get(n)
    return sel if sel is not None else _ALL.setdefault(n, np.arange(n, dtype=np.int64))


def _complete(errors: np.ndarray, sums: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """The errors the kernel summed, or (8 or more phases: it sums none) :func:`~sim._kernels.kernel_types.errors_of` of its sums."""
    return errors if errors.size == sums.shape[0] else errors_of(sums, coef)


_Kept = namedtuple("_Kept", ["net", "batch", "entry", "args", "base", "fast"])
_Kept.__doc__ = """The arguments kept for one (network, batch) pair: weak references to both, the compiled entry and the
whole call's arguments of a plain evaluation (None until one is made), the arguments that depend on the pair alone
(``base``) and whether the compiled entry of the kept types serves it (``fast``: synchronous, contiguous arrays)."""


def _dropper(kept: dict, key):
    """The weak references' callback that drops ``key``'s kept arguments (bound to the dict itself: at interpreter exit
    the module's globals may already be gone when the last batches die)."""
    return lambda _ref: kept.pop(key, None)


def _contiguous(*records) -> bool:
    """Whether every array of the records is C-contiguous (the types the cached compiled entry was found for)."""
    return all(a.flags.c_contiguous for r in records for a in r if isinstance(a, np.ndarray))


@functools.lru_cache(maxsize=1)
def _no_record():
    """What a call that records nothing passes (shared: the kernel never writes an empty array)."""
    from sim._kernels.composed import CRecord

    e3, e2 = np.zeros((0, 0, 0), dtype=np.uint8), np.zeros((0, 0), dtype=np.uint8)
    return CRecord(False, e3, np.zeros((0, 0, 0)), e3, np.zeros((0, 0, 0)), e3, e2, np.zeros((0, 0)), np.zeros((0, 5)), _NO_WORDS)


_ALL: dict[int, np.ndarray] = {}
_NO_READS = np.zeros((0, 0, 0), dtype=np.bool_)
_NO_WORDS = np.zeros((0, 0, 0), dtype=np.uint64)
_BINARY = (np.zeros(0, dtype=np.bool_), np.zeros(0, dtype=np.int64))  # the kernel's score and sum types of 0/1 scores
_REAL = (np.zeros(0), np.zeros(0))  # of real ones


@dataclass(frozen=True, kw_only=True)
class ComposedTask(Task):
    """A task given by its parts (see the module docstring).  Subclasses implement :meth:`parts`, and
    :meth:`element_values` when their parts read more than the world's constants."""

    world: WorldConfig = field(default_factory=WorldConfig)
    """The robot's physics (default: the paper's e-puck and arena)."""
    trials: TaskConfig = field(default_factory=TaskConfig)
    """The trial distribution (default: the paper's)."""
    coupling: CouplingBase | None = None
    """Which nodes play the roles (default: the :attr:`~sim.tasks.Task.COUPLING`'s default numbering)."""

    INCREMENTAL: ClassVar[bool] = True
    """Exact partial re-simulation holds (:mod:`sim.incremental.composed`): the parts keep no state of their own."""

    def __post_init__(self) -> None:
        if self.coupling is None:
            object.__setattr__(self, "coupling", self.COUPLING())
        super().__post_init__()
        if self.world.sensor_noise > 0 and self.parts().noise is None:
            raise ParameterError(f"The task {self.NAME!r} has no noisy sensor (no 'noise' part), so 'sensor_noise' must be 0; "
                                 f"got {self.world.sensor_noise}.")

    # ------------------------------------------------------------------ what a subclass gives
    def parts(self) -> Parts:
        """The task's four functions (:class:`sim.tasks.parts.Parts`)."""
        raise NotImplementedError

    def element_values(self) -> dict[str, Any]:
        """The task's numbers and arrays its parts read from ``E`` (beside :meth:`world_values`)."""
        return {}

    def input_columns(self) -> tuple[str, ...]:
        """The recording's sensor columns, one per input bit, from :meth:`~sim.tasks.Task.sensors`: a one-bit sensor's
        name, a wider one's name numbered from 1 (``light1..light4``)."""
        return tuple(s.name if s.bits == 1 else f"{s.name}{i}" for s in self.sensors() for i in range(1, s.bits + 1))

    # ------------------------------------------------------------------ the elements record
    def world_values(self) -> dict[str, Any]:
        """The world's constants every part may read: ``speed``, ``dt``, ``wheel_base``, ``radius`` (the body's),
        ``size`` (the arena's side), ``lo``/``hi`` (the centre's range inside the walls), ``light_x``/``light_y``."""
        w = self.world
        return {"speed": float(w.speed), "dt": float(w.dt), "wheel_base": float(w.wheel_base), "radius": float(w.body_radius),
                "size": float(w.arena_size), "lo": float(w.lo), "hi": float(w.hi), "light_x": float(w.light_x),
                "light_y": float(w.light_y)}

    def _values(self) -> dict[str, Any]:
        own = self.element_values()
        clash = sorted(set(own) & set(self.world_values()))
        if clash:
            raise ParameterError(f"The task {self.NAME!r} names elements {clash} that the world already gives; rename them.")
        return {k: _value(k, v) for k, v in {**self.world_values(), **own}.items()}

    def kernel_digest(self) -> str:
        """What the compiled kernel depends on: the parts' code, the elements' names and the kernel's sources."""
        p = self.parts()
        optional = OPTIONAL_PARTS + LANE_STAGES
        h = hashlib.sha256(part_digest([getattr(p, n) for n in PART_NAMES + optional if getattr(p, n) is not None]).encode())
        h.update(repr([getattr(p, n) is None for n in optional]).encode())
        h.update(repr(tuple(self._values())).encode())
        h.update(_kernel_sources_digest().encode())
        return h.hexdigest()

    @functools.cached_property
    def _composition(self):
        """(kernel, E, wires, physics): made once per task object (the digest and the elements cost about 0.3 ms)."""
        from sim._kernels import primitives as pr
        from sim._kernels.composed import Wires, composed_kernel

        values = self._values()
        kernel, cls = composed_kernel(self.parts(), tuple(values), self.kernel_digest())
        cp = self.coupling
        wires = Wires(np.array(cp.input_nodes, dtype=np.int64), np.array(cp.output_nodes, dtype=np.int64))
        return kernel, cls(**values), wires, pr.physics(self.world, walls=False)

    def elements_record(self):
        """``E``: the named tuple of :meth:`world_values` and :meth:`element_values` the parts read."""
        return self._composition[1]

    def reference_elements(self):
        """The elements as a plain named tuple (what the readable runner passes; no kernel is made)."""
        values = self._values()
        return namedtuple("Elements", tuple(values))(**values)

    def check_compiles(self, source: str | None = None) -> None:
        """Compile the kernel for a 1-trial batch of a few steps (loaded from numba's cache when it was compiled
        before); when that fails, compile each part alone with the types the kernel gives it, to name the one at
        fault.  The ``noise`` part, which only a noisy world's kernel calls, is compiled alone first.  A failure is
        one :class:`~logs.errors.ParameterError` line naming the task (``source``: its file), the part and numba's
        reason."""
        from sim._kernels.kernel_types import kernel_network
        from sim.network import random_network

        where = source or type(self).__module__
        n = max(self.coupling.input_nodes + self.coupling.output_nodes) + 1
        net = random_network(max(n, 4), 2, rng=np.random.default_rng(0))
        small = self.with_trials(self.trials.replace(steps=max(2, 2 * self.trials.n_claps + 1), clap_range=(1, 2)))
        self._blame_part(where, OPTIONAL_PARTS)
        try:
            small._kernel_call(kernel_network(net, self.coupling), small.batch(small.make_trials(1, net.n, 0), net.n),
                               record=True, track=True, bound=None)
        except ParameterError:
            raise
        except Exception as exc:  # numba's errors are many classes; the first line says what
            self._blame_part(where)
            raise ParameterError(f"The task {self.NAME!r} ({where}): its parts compile alone but not in the kernel (check what each "
                                 f"returns: sense a float, actuate two floats, constrain (x, y, blocked), score a float, noise nothing): "
                                 f"{_first_line(exc)}") from None

    def _blame_part(self, where: str, names: tuple[str, ...] = PART_NAMES + OPTIONAL_PARTS) -> None:
        """Raise the error of the first part of ``names`` that does not compile alone with the kernel's argument types."""
        from sim.tasks.parts import compile_part, source_line

        p = self.parts()
        E = self.elements_record()
        M, O = len(self.coupling.input_nodes), len(self.coupling.output_nodes)
        bits, values, outs = np.zeros(max(M, 1), dtype=np.uint8), np.zeros(max(p.n_values, 8)), np.zeros(max(O, 2), dtype=np.uint8)
        samples = {"sense": (0.5, 0.5, 1.0, 0.0, 1, False, E, values, bits), "actuate": (outs, E),
                   "constrain": (0.5, 0.5, 0.51, 0.5, E), "score": (0.5, 0.5, 0.51, 0.5, outs, 0.0, bits, False, 0, E),
                   "noise": (1, values, bits, E)}
        memo: dict = {}
        for name in names:
            fn = getattr(p, name)
            if fn is None:
                continue
            try:
                compile_part(fn, memo)(*samples[name])
            except Exception as exc:
                raise ParameterError(f"The task {self.NAME!r} ({where}): its part {name!r} ({source_line(fn)}) does not compile "
                                     f"with numba: {_first_line(exc)}") from None

    # ------------------------------------------------------------------ trials and runners
    def is_free(self, x: float, y: float) -> bool:
        """Whether the robot may start at (x, y) (default: anywhere the trial distribution draws)."""
        return True

    def make_trials(self, n: int, n_nodes: int, seed: int) -> list[TrialSpec]:
        """:func:`sim.trials.make_trials` of :attr:`trials`, the start drawn again until :meth:`is_free`."""
        return make_trials(n, self.trials, n_nodes, seed, free=self.is_free)

    def _keep(self, kept: dict, key: tuple, kn, batch: TrialBatch) -> tuple:
        """The arguments of the kernel that depend only on the network and the batch objects, kept by identity (up to 8
        sets per task object: an evaluation loop calls with the same objects every time, their arrays edited in place;
        a network's or batch's death drops its set, so no arrays outlive them here)."""
        from sim._kernels import primitives as pr
        from sim._kernels.update_kernel import draws_record

        N, d = kn.n, batch.draws
        if d is not None and (d.order.size and d.order.shape[2] != N or d.flips.size and d.scheme.per_node and d.flips.shape[2] != N):
            raise ParameterError(f"The batch's update draws are for {d.order.shape[2] or d.flips.shape[2]} nodes; the network has {N}.")
        kernel, E, A, P = self._composition
        net_rec, trial_rec = pr.net_arrays(kn), pr.trial_arrays(batch)
        fast = d is None and _contiguous(net_rec, trial_rec)  # (the types of the compiled entry found once: _entry)
        if len(kept) >= 8:
            kept.clear()
        drop = _dropper(kept, key)
        hit = _Kept(weakref.ref(kn, drop), weakref.ref(batch, drop), None, None,
                    (net_rec, A, E, trial_rec, P, None if d is None else draws_record(d)), fast)
        kept[key] = hit
        return hit

    def _kernel_call(self, kn, batch: TrialBatch, *, record: bool, track: bool, bound: float | None,
                     trials: np.ndarray | None = None, known_lb: float = 0.0, step_reads: np.ndarray | None = None):
        """``(sums, simulated, rejected, reads, record, errors)`` of one kernel call (``errors`` empty when the call stopped
        early or the trials have 8 phases or more; ``record`` None for a plain evaluation).  ``step_reads``
        (T + 1, N, 2**Kmax) uint64, with ``record`` and an update scheme: filled with each step's reads."""
        key = (id(kn), id(batch))
        kept = self.__dict__.get("_kept")
        if kept is None:
            kept = self.__dict__["_kept"] = {}
        hit = kept.get(key)
        if hit is None or hit.net() is not kn or hit.batch() is not batch:
            hit = self._keep(kept, key, kn, batch)
        plain = not record and not track and bound is None and trials is None and known_lb == 0.0
        if plain and hit.args is not None:
            sums, simulated, rejected, errors = interruptible(hit.entry, *hit.args)
            return sums, simulated, rejected, _NO_READS, None, errors
        from sim._kernels.composed import CRecord

        n, T, N = batch.n, batch.steps, kn.n
        kernel, _, _, P = self._composition
        if record:
            cp = self.coupling
            M, O, V = len(cp.input_nodes), len(cp.output_nodes), self.parts().n_values
            rec = CRecord(True, np.zeros((n, T, N), dtype=np.uint8), np.zeros((n, T, 5)), np.zeros((n, T, M), dtype=np.uint8),
                          np.zeros((n, T, V)), np.zeros((n, T, O), dtype=np.uint8), np.zeros((n, T), dtype=np.uint8), np.zeros((n, T)),
                          np.zeros((n, 5)), _NO_WORDS if step_reads is None else step_reads)
        else:
            rec = _no_record()
        reads = np.zeros((n, *kn.tables.shape), dtype=np.bool_) if track else _NO_READS
        sel = _selection(n) if trials is None else np.ascontiguousarray(trials, dtype=np.int64)
        opt = Options(sel, track, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n)
        args = (*hit.base, rec, opt, T, True if P.noisy else None, _BINARY if self.score_dtype == "u1" else _REAL)
        if hit.fast and not record:
            # the compiled entry of these argument types, found once: numba's type dispatch of the records was about
            # 10 % of an evaluation of 30 paper trials
            entry = self.__dict__.get("_entry")
            if entry is None:
                entry = self.__dict__["_entry"] = entry_point(kernel, args)
            if plain:
                kept[key] = hit._replace(entry=entry, args=args)
            sums, simulated, rejected, errors = interruptible(entry, *args)
        else:
            sums, simulated, rejected, errors = interruptible(kernel, *args)
        return sums, simulated, rejected, reads, rec, errors

    def compiled_evaluation(self, kn, batch: TrialBatch):
        """A call of no arguments that runs the compiled kernel's whole-batch evaluation of ``kn`` (a synchronous
        ``batch``, contiguous arrays) and gives ``(sums, simulated, rejected, errors)``: the compiled entry and the
        arguments found once (``bnrobot bench`` times the kernel alone with it)."""
        self._kernel_call(kn, batch, record=False, track=False, bound=None)
        hit = self.__dict__["_kept"].get((id(kn), id(batch)))
        if hit is None or hit.args is None:
            raise ParameterError("The 'batch' parameter must be synchronous (no update draws) for a compiled evaluation.")
        entry, args = hit.entry, hit.args
        return lambda: entry(*args)

    def simulate(self, net: BooleanNetwork, specs: Sequence[TrialSpec] | TrialBatch, *, update=None) -> SensorTrace:
        """Every trial with the composed kernel, everything recorded (``update``: the network's update scheme, for a
        list of specs; a batch carries its own)."""
        batch = specs if isinstance(specs, TrialBatch) else self.batch(specs, net.n, update)
        kn = self.kernel_network(net)
        sums, _, _, _, r, errors = self._kernel_call(kn, batch, record=True, track=False, bound=None)
        n, T = batch.n, batch.steps
        O = r.outs.shape[2]
        left = np.ascontiguousarray(r.outs[..., 0]) if O else np.zeros((n, T), dtype=np.uint8)
        right = np.ascontiguousarray(r.outs[..., 1]) if O > 1 else np.zeros((n, T), dtype=np.uint8)
        return SensorTrace(r.states, np.ascontiguousarray(r.pose[..., :3]), np.zeros((n, T), dtype=np.uint8), r.clap, left, right,
                           r.score, np.ascontiguousarray(r.final[:, :3]), _complete(errors, sums, batch.coef), r.bits,
                           r.values if r.values.shape[2] else None)

    def evaluate(
        self, kn: KernelNetwork, batch: TrialBatch, *, track_reads: bool = False, bound: float | None = None,
        trials: np.ndarray | None = None, known_lb: float = 0.0,
    ) -> Evaluation:
        """Phase score sums and errors, with read tracking and early rejection as :func:`sim.kernel.evaluate`."""
        sums, simulated, rejected, reads, _, errors = self._kernel_call(kn, batch, record=False, track=track_reads, bound=bound,
                                                                        trials=trials, known_lb=known_lb)
        errors = None if (rejected or trials is not None) else _complete(errors, sums, batch.coef)
        return Evaluation(errors, sums, reads if track_reads else None, bool(rejected), int(simulated))

    def reference(self, net: BooleanNetwork, specs: Sequence[TrialSpec], *, update=None) -> SensorTrace:
        """Every trial with the readable runner (:func:`sim.tasks.runner.run_reference`), bit for bit :meth:`simulate`."""
        from sim.tasks.runner import run_reference

        return run_reference(self, net, specs, update=update)
