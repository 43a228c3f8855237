"""The incremental simulator: one object that owns the stored trajectories and proposes, commits and reverts flips.

:class:`IncrementalSimulator` holds the stored trajectories of the current network on a batch
(:class:`sim.incremental.stored.StoredTrajectories`), the network's truth tables as lane masks and the scratch
buffers of a re-simulation.  A local search talks to it only through :meth:`~IncrementalSimulator.propose` (one flip
re-simulated against a bound), :meth:`~IncrementalSimulator.propose_many` (several flips in one pass, nothing
decided), :meth:`~IncrementalSimulator.propose_resimulated` and :meth:`~IncrementalSimulator.propose_known` (a flip
whose outcome is already known), then :meth:`~IncrementalSimulator.commit` (keep the proposed flip: its trajectories
become the stored ones) or :meth:`~IncrementalSimulator.revert` (undo it).
"""

from __future__ import annotations

import numpy as np

from logs.errors import ParameterError
from sim._kernels.primitives import FULL
from sim.coupling import Coupling
from sim.incremental.composed import resimulate_task
from sim.incremental.resimulate import Resimulation, commit, new_scratch, resimulate
from sim.incremental.speculate import max_candidates, resimulate_many
from sim.incremental.stored import entry_read, record_stored, table_masks
from sim.kernel import BOUND_MARGIN, KernelNetwork, errors_of, interruptible
from sim.trials import TrialBatch
from sim.world import WorldConfig

__all__ = ["IncrementalSimulator"]


class IncrementalSimulator:
    """The stored trajectories of a network on a batch, and exact evaluation of its one-entry flips.

    Parameters
    ----------
    kn : KernelNetwork
        The current network.  It is shared with the caller, who flips an entry of ``kn.tables`` before proposing
        that flip and flips it back after :meth:`revert` (the tables are read under the asynchronous schemes; the
        simulator keeps its own lane masks in step).  A change of its wiring needs a new simulator.
    batch : TrialBatch
        At most :data:`sim.incremental.stored.MAX_TRIALS` trials.
    coupling, world : the robot's coupling and physics.
    task : sim.tasks.ComposedTask, optional
        A composed task whose parts the trajectories are simulated with (:mod:`sim.incremental.composed`; its
        ``coupling`` and ``world`` are the ones above).  Default: the paper's ``clap-light`` physics, re-simulated
        by :mod:`sim.incremental.resimulate`'s SIMD pass, which alone also evaluates several flips in one pass
        (:meth:`propose_many`).

    Notes
    -----
    At most one flip is proposed at a time: every ``propose*`` call is followed by :meth:`commit` or :meth:`revert`.
    """

    def __init__(self, kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, task=None) -> None:
        self._kn = kn
        self._batch = batch
        self._coupling = coupling
        self._world = world
        self._task = task
        self._stored = record_stored(kn, batch, coupling, world, task=task)
        self._masks = table_masks(kn)
        self._scratch = new_scratch(self._stored)
        self._pending: tuple[int, int, Resimulation | None] | None = None
        # the paper's pass entered directly after its first call (its compiled entry and records stay those of this
        # simulator's network, masks and scratch arrays, which it keeps for its life): a sixth of a propose's Python
        self._fast: tuple | None = None

    @property
    def trial_errors(self) -> np.ndarray:
        """The current network's error on each trial, shape (n,), float64 (a new array)."""
        return errors_of(self._stored.sums, self._batch.coef)

    @property
    def records_reads(self) -> bool:
        """Whether the stored trajectories record the entries read at each step (the asynchronous schemes, whose reads
        depend on the updates before them in a step); under the synchronous update they follow from the states."""
        return self._stored.readw is not None

    @property
    def width(self) -> int:
        """How many flips :meth:`propose_many` re-simulates in one pass (0: none, where the batch has update draws or
        the trajectories are a composed task's)."""
        return max_candidates(self._batch.n) if self._batch.draws is None and self._task is None else 0

    def reads(self, node: int, row: int) -> bool:
        """Whether some stored trajectory reads entry ``(node, row)`` (needs :attr:`width` > 0): a flip no trial
        reads leaves every trajectory as it is."""
        return entry_read(self._stored, self._kn, node, row)

    def _hold(self, node: int, row: int, res: Resimulation | None) -> None:
        if self._pending is not None:
            raise ParameterError(f"A flip is proposed already ({self._pending[0]}, {self._pending[1]}): commit or revert it "
                                 f"before proposing ({node}, {row}).")
        self._masks[node, row] ^= FULL
        self._pending = (int(node), int(row), res)

    def propose(self, node: int, row: int, bound: float | None = None) -> Resimulation:
        """Re-simulate the network with entry ``(node, row)`` flipped (``kn.tables`` flipped by the caller already).

        Returns its :class:`sim.incremental.resimulate.Resimulation`: the phase score sums, the trials that read the
        entry (``affected == 0``: none, the current error), and ``rejected=True`` where a lower bound of the mean
        error exceeded ``bound`` + :data:`sim.kernel.BOUND_MARGIN` (None: no bound).  No changed steps are kept
        (most candidates are rejected): :meth:`commit` re-simulates an accepted one.
        """
        self._hold(node, row, None)
        fast = self._fast
        if fast is None:
            res = self._resimulate(node, row, bound, keep=False)
            if self._task is None:  # (the compiled entry and its records, for the next calls: see _fast)
                self._fast = (self._stored.entry[2], self._stored.entry[1], self._batch.n)
        else:
            entry, rec, n = fast
            out = interruptible(entry, node, row, *rec, bound is not None, 0.0 if bound is None else (bound + BOUND_MARGIN) * n, False)
            res = Resimulation(out[0], int(out[1]), bool(out[2]), out[3], out[4], out[5], False)
        self._pending = (int(node), int(row), res)
        return res

    def _resimulate(self, node: int, row: int, bound: float | None, keep: bool) -> Resimulation:
        if self._task is None:
            return resimulate(self._kn, self._batch, self._coupling, self._world, self._stored, node, row, self._masks,
                              self._scratch, bound, keep=keep)
        if not self._task.SCORES_AT_MOST_ONE:  # (no early rejection: its bound needs scores <= 1)
            bound = None
        return resimulate_task(self._task, self._kn, self._batch, self._stored, node, row, self._masks, self._scratch, bound,
                               keep=keep)

    def propose_many(self, cands, bounds=None) -> list[Resimulation]:
        """Re-simulate the flips ``cands`` (``(node, row)`` pairs, at most :attr:`width`) in one pass, each against the
        current network with its own bound ``bounds[c]`` (None: none); each result is that of :meth:`propose` of the
        flip alone.  Nothing is proposed: hand a result to :meth:`propose_resimulated` while the current network is
        the one of the pass."""
        if self.width == 0:
            raise ParameterError("propose_many needs a synchronous batch without update draws and the paper's trajectories "
                                 "(width 0 here).")
        return resimulate_many(self._kn, self._batch, self._stored, np.array(cands, dtype=np.int64), self._masks,
                               None if bounds is None else np.array(bounds, dtype=np.float64))

    def propose_resimulated(self, node: int, row: int, res: Resimulation) -> None:
        """Propose the flip of ``(node, row)`` whose re-simulation ``res`` came from :meth:`propose_many`."""
        self._hold(node, row, res)

    def propose_known(self, node: int, row: int) -> None:
        """Propose the flip of ``(node, row)`` without re-simulating it (its outcome is known otherwise: the node
        reaches no output, so the flip changes no trajectory a re-simulation depends on, or it is a repeat of a flip
        rejected before, to be reverted)."""
        self._hold(node, row, None)

    def commit(self) -> None:
        """Keep the proposed flip: the current network is the flipped one, and the stored trajectories are its own
        (an accepted flip that some trial reads is re-simulated with its changed steps kept, and they are copied in;
        the result is the same, deterministically)."""
        node, row, res = self._pending
        self._pending = None
        if res is not None and res.affected:
            res = self._resimulate(node, row, None, keep=True)
            commit(res, self._stored, self._scratch, self._batch)

    def revert(self) -> None:
        """Undo the proposed flip (the caller flips ``kn.tables`` back)."""
        node, row, _ = self._pending
        self._pending = None
        self._masks[node, row] ^= FULL
