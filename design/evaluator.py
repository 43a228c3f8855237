"""Exact, fast evaluation of one-flip candidates for local search.

:class:`FlipEvaluator` holds the current network (in the kernel's form, its truth tables edited in
place), its error on the current phase's training batch and its complete trajectories.  With
``shortcuts=True`` a candidate that flips entry ``(node, row)`` is evaluated exactly but cheaply
exactly:

0. *Unreachable nodes.*  A node with no path to an output node (:func:`sim.incremental.stored.relevant_nodes`:
   the clamped inputs cut the paths) changes no trial's outputs, so a flip in its table leaves the error as
   it is; nothing is simulated.
1. *Unread entries.*  A trial that never reads the entry keeps its trajectory and its score sums;
   if no trial reads it, the candidate's error is the current error and nothing is simulated.
2. *Partial re-simulation* (:class:`sim.incremental.IncrementalSimulator`, up to 64 trials; every composed task).  A trial that reads it is
   re-simulated only from a step that reads it until its trajectory merges back into the stored one
   (same state and pose).  With more trials, every trial that read the entry is simulated again.
3. *Early rejection.*  A candidate is accepted when its error is ``<= threshold`` (the current error
   for a descent; a drawn threshold for annealing); re-simulation stops as soon as a lower bound of
   the mean error exceeds the threshold.
4. *Repeated rejections.*  A flip rejected early stays rejected, for any threshold up to the one it was
   rejected at, until the trajectories change: until a candidate other than a flip of an unreachable
   node is accepted (those change no trajectory a candidate's re-simulation depends on).  About a tenth
   of the rejections of a paper-length run are such repeats.

With ``shortcuts=False`` every candidate is simulated in full by :func:`sim.kernel.evaluate`;
tests check that both give the same search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.coupling import Coupling
from sim import incremental as inc
from sim.kernel import KernelNetwork, errors_of, evaluate
from sim.tasks import ClapLight
from sim.trials import TrialBatch
from sim.world import WorldConfig

__all__ = ["FlipEvaluator", "EVALUATED", "REJECTED_EARLY", "UNREAD", "UNREACHABLE", "NEUTRAL_UNSIMULATED"]

EVALUATED = 0
"""Status: the candidate was simulated in full."""
REJECTED_EARLY = 1
"""Status: the candidate was stopped when its error lower bound exceeded the threshold."""
UNREAD = 2
"""Status: the flipped entry was read by no trial, so the candidate's error is the current error."""
UNREACHABLE = 3
"""Status: the flipped node has no path to an output node, so the candidate's error is the current error."""
NEUTRAL_UNSIMULATED = (UNREAD, UNREACHABLE)
"""The statuses of candidates known without simulation to have the current error."""


@dataclass
class _Pending:
    kind: str  # "flip" | "unreachable" (a flip decided without simulation) | "rewire"
    node: int
    row: int = -1
    slot: int = -1
    old_regulator: int = -1
    error: float = float("nan")
    trials: np.ndarray | None = None
    sums: np.ndarray | None = None
    reads: np.ndarray | None = None


class FlipEvaluator:
    """Current network, its error, per-trial score sums and read sets, and exact evaluation of candidates.

    Parameters
    ----------
    kn : KernelNetwork
        The starting network (copied; the copy's ``tables`` and ``regs`` are edited in place).
    coupling, world : the robot's coupling and physics.
    shortcuts : bool, default=True
    task : sim.tasks.Task, optional
        The task whose kernel evaluates (default: the paper's, :func:`sim.kernel.evaluate`; a plain
        :class:`sim.tasks.ClapLight` is the same and runs the paper's own passes).  Partial re-simulation holds for
        the tasks whose ``Task.INCREMENTAL`` is true (every composed task: :mod:`sim.incremental.composed`); the
        others use the read-set shortcut alone.  Early rejection holds where the scores are at most 1
        (``Task.SCORES_AT_MOST_ONE``).
    """

    def __init__(self, kn: KernelNetwork, coupling: Coupling, world: WorldConfig, *, shortcuts: bool = True, task=None) -> None:
        self.kn = KernelNetwork(np.array(kn.regs), kn.k, np.array(kn.tables), kn.free)
        self.coupling = coupling
        self.world = world
        self.shortcuts = shortcuts
        self.batch: TrialBatch | None = None
        self.error = float("nan")
        self.trial_errors: np.ndarray | None = None
        self.steps_simulated = 0
        self.steps_full = 0
        self.sums: np.ndarray | None = None
        self.reads: np.ndarray | None = None
        self._inc: inc.IncrementalSimulator | None = None
        self._pending: _Pending | None = None
        if type(task) is ClapLight:  # (the paper's task: its own SIMD passes, the same results)
            task = None
        self.task = task
        self._task_incremental = task is None or task.INCREMENTAL
        self._reach = inc.relevant_nodes(self.kn, coupling)  # recomputed when the wiring changes (accept of a rewiring)
        self._rejected: dict[tuple[int, int], float] = {}  # flip -> the threshold it was rejected early at, since the last change

    def _evaluate(self, **kw):
        if self.task is None:
            return evaluate(self.kn, self.batch, self.coupling, self.world, **kw)
        if not self.task.SCORES_AT_MOST_ONE and kw.get("bound") is not None:  # (no early rejection: its bound needs scores <= 1)
            kw = {**kw, "bound": None, "known_lb": 0.0}
        return self.task.evaluate(self.kn, self.batch, **kw)

    def set_batch(self, batch: TrialBatch) -> float:
        """Switch to a new training batch (a phase change) and re-evaluate the current network."""
        self.batch = batch
        self._batch_steps = batch.n * batch.steps
        self._inc = None
        self._reach = inc.relevant_nodes(self.kn, self.coupling)
        self._rejected.clear()
        # the incremental re-simulation, where it pays (every scheme is exact: inc.supports; inc.worthwhile)
        if self.shortcuts and self._task_incremental and inc.worthwhile(batch):
            self._inc = inc.IncrementalSimulator(self.kn, batch, self.coupling, self.world, task=self.task)
            self.trial_errors = self._inc.trial_errors
            self.error = float(np.mean(self.trial_errors))
            self._count(batch.n * batch.steps)
            return self.error
        ev = self._evaluate(track_reads=self.shortcuts)
        self._count(ev.steps_simulated)
        self.trial_errors, self.sums, self.reads = ev.errors, ev.sums, ev.reads
        self.error = ev.mean_error
        return self.error

    @property
    def incremental(self) -> inc.IncrementalSimulator | None:
        """The incremental simulator of the current batch, or None where candidates are simulated in full or with the
        read sets alone (no shortcuts, a task without exact partial re-simulation, or
        :func:`sim.incremental.worthwhile` false)."""
        return self._inc

    def _count(self, simulated: int) -> None:
        self.steps_simulated += simulated
        self.steps_full += self._batch_steps

    def propose_flip(self, node: int, row: int, threshold: float) -> tuple[int, float]:
        """Apply the flip of ``(node, row)`` and evaluate it against ``threshold``.

        Returns
        -------
        status : int
            :data:`EVALUATED`, :data:`REJECTED_EARLY`, :data:`UNREAD` or :data:`UNREACHABLE`.
        error : float
            The candidate's mean error (``nan`` when rejected early).

        Call :meth:`accept` or :meth:`reject` next.
        """
        self.kn.tables[node, row] ^= 1
        p = _Pending("flip", node, row)
        self._pending = p
        if not self.shortcuts:
            return self._full(p)
        if not self._reach[node]:  # no trial's outputs can change (the stored trajectories keep only the relevant nodes exact)
            if self._inc is not None:
                self._inc.propose_known(node, row)
            self.steps_full += self._batch_steps
            p.kind = "unreachable"
            p.error, p.trials = self.error, self.trial_errors
            return UNREACHABLE, self.error
        if threshold <= self._rejected.get((node, row), -np.inf):  # rejected before, at this threshold or a higher one
            if self._inc is not None:
                self._inc.propose_known(node, row)  # (as for every flip: reject() undoes it)
            self.steps_full += self._batch_steps
            return REJECTED_EARLY, float("nan")
        if self._inc is not None:
            return self._outcome(p, self._inc.propose(node, row, threshold), threshold)
        affected = np.flatnonzero(self.reads[:, node, row])
        if affected.size == 0:
            self.steps_full += self._batch_steps
            p.error, p.trials, p.sums, p.reads = self.error, self.trial_errors, self.sums, self.reads
            return UNREAD, self.error
        status, err = self._partial(p, threshold, None if affected.size == self.batch.n else affected)
        if status == REJECTED_EARLY:
            self._rejected[(node, row)] = threshold
        return status, err

    @property
    def speculation_width(self) -> int:
        """How many flips :meth:`resimulate_flips` evaluates in one pass (0: it cannot: no incremental simulator, or update
        draws)."""
        return self._inc.width if self._inc is not None else 0

    def flip_kind(self, node: int, row: int, threshold: float, *, reads: bool = True) -> str:
        """How :meth:`propose_flip` would decide the flip of ``(node, row)`` now: ``"known"`` (without simulation:
        the node reaches no output, or the flip was rejected early before at this threshold or a higher one),
        ``"unread"`` (no stored trajectory reads the entry; not looked for with ``reads=False``) or
        ``"simulate"``.  Needs :attr:`speculation_width`."""
        if not self._reach[node] or threshold <= self._rejected.get((int(node), int(row)), -np.inf):
            return "known"
        return "simulate" if not reads or self._inc.reads(node, row) else "unread"

    def resimulate_flips(self, cands, thresholds) -> list[inc.Resimulation]:
        """Re-simulate the flips ``cands`` (``(node, row)`` pairs, at most :attr:`speculation_width`, each of kind
        ``"simulate"``) in one pass, each against the current network with its own ``threshold``.

        Nothing is decided or counted: hand each result to :meth:`propose_resimulated` in the search's order
        while the current network is the one of the pass -- until a candidate is accepted (other than a flip
        of a node that reaches no output: those change no trajectory the others' results depend on).
        """
        return self._inc.propose_many(cands, thresholds)

    def propose_resimulated(self, node: int, row: int, threshold: float, res: inc.Resimulation) -> tuple[int, float]:
        """:meth:`propose_flip` with the candidate's re-simulation ``res`` from :meth:`resimulate_flips` (the same
        status, error and counts); call :meth:`accept` or :meth:`reject` next."""
        self.kn.tables[node, row] ^= 1
        self._inc.propose_resimulated(node, row, res)
        self._pending = _Pending("flip", int(node), int(row))
        return self._outcome(self._pending, res, threshold)

    def _outcome(self, p: _Pending, res: inc.Resimulation, threshold: float) -> tuple[int, float]:
        """The status and error of the flip ``p`` from its re-simulation ``res`` (counted; a rejection remembered)."""
        self._count(res.steps_simulated)
        if res.rejected:
            self._rejected[(p.node, p.row)] = threshold
            return REJECTED_EARLY, float("nan")
        if res.affected == 0:
            p.error, p.trials = self.error, self.trial_errors
            return UNREAD, self.error
        p.trials = errors_of(res.sums, self.batch.coef)
        p.error = float(p.trials.mean())
        return EVALUATED, p.error

    def propose_rewire(self, node: int, slot: int, regulator: int, threshold: float) -> tuple[int, float]:
        """Apply the rewiring of regulator ``slot`` of ``node`` to ``regulator`` and evaluate it in full."""
        p = _Pending("rewire", node, slot=slot, old_regulator=int(self.kn.regs[node, slot]))
        self.kn.regs[node, slot] = regulator
        self._pending = p
        if not self.shortcuts:
            return self._full(p)
        return self._partial(p, threshold, None)

    def _partial(self, p: _Pending, threshold: float, affected: np.ndarray | None) -> tuple[int, float]:
        """Simulate the ``affected`` trials (all if None) with early rejection; merge with the others."""
        known = 0.0
        if affected is not None:
            keep = np.ones(self.batch.n, dtype=bool)
            keep[affected] = False
            known = float(self.trial_errors[keep].sum())
        ev = self._evaluate(track_reads=True, bound=threshold, trials=affected, known_lb=known)
        self._count(ev.steps_simulated)
        if ev.rejected:
            return REJECTED_EARLY, float("nan")
        if affected is None:
            sums, reads = ev.sums, ev.reads
        else:
            sums, reads = self.sums.copy(), self.reads.copy()
            sums[affected] = ev.sums[affected]
            reads[affected] = ev.reads[affected]
        p.trials = errors_of(sums, self.batch.coef)
        p.sums, p.reads = sums, reads
        p.error = float(np.mean(p.trials))
        return EVALUATED, p.error

    def _full(self, p: _Pending) -> tuple[int, float]:
        ev = self._evaluate()
        self._count(ev.steps_simulated)
        p.trials, p.error = ev.errors, ev.mean_error
        return EVALUATED, p.error

    def accept(self) -> None:
        """Keep the proposed candidate as the current network."""
        p = self._pending
        self.error, self.trial_errors = p.error, p.trials
        if p.kind == "unreachable":  # the tables hold the flip already; no trajectory a re-simulation reads changes
            if self._inc is not None:
                self._inc.commit()
            self._pending = None
            return
        self._rejected.clear()  # the trajectories (or the tables they read) changed
        if self._inc is not None:
            if p.kind == "flip":
                self._inc.commit()
            else:
                self._inc = inc.IncrementalSimulator(self.kn, self.batch, self.coupling, self.world, task=self.task)
        elif self.shortcuts:
            self.sums, self.reads = p.sums, p.reads
        if p.kind == "rewire":
            self._reach = inc.relevant_nodes(self.kn, self.coupling)
        self._pending = None

    def reject(self) -> None:
        """Undo the proposed candidate."""
        p = self._pending
        if p.kind in ("flip", "unreachable"):
            self.kn.tables[p.node, p.row] ^= 1
            if self._inc is not None:
                self._inc.revert()
        else:
            self.kn.regs[p.node, p.slot] = p.old_regulator
        self._pending = None

    @property
    def saved_fraction(self) -> float:
        """Fraction of trial-steps the shortcuts saved so far."""
        return 1.0 - self.steps_simulated / self.steps_full if self.steps_full else 0.0
