"""The stored trajectories of the current network, and the facts about them a re-simulation reads.

:class:`StoredTrajectories` holds the current network's trajectories on a batch of at most :data:`MAX_TRIALS`
trials, bit-sliced like :mod:`sim.kernel` (trial ``j`` is bit ``j`` of every word; the poses as structure of arrays,
kept at the first step of each block of :data:`sim.incremental.lanes.BLOCK` steps).  :func:`record_stored` simulates
every trial in full and stores them; :func:`sim.incremental.resimulate.commit` keeps them those of the current
network when a candidate is accepted.  Which trials read a truth-table entry follows from them
(:func:`stored_reads`, :func:`entry_read`), and :func:`relevant_nodes` says which nodes' states they must keep exact.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from logs.errors import ParameterError
from sim._kernels import primitives as pr
from sim._kernels.primitives import FULL as _FULL
from sim._kernels.update_kernel import draws_record
from sim.coupling import Coupling
from sim.incremental.lanes import BLOCK, checkpoint, lowest_lane
from sim.kernel import KernelNetwork, record_steps
from sim.trials import TrialBatch
from sim.world import WorldConfig

__all__ = ["MAX_TRIALS", "MIN_UPDATES", "StoredTrajectories", "StoredArrays", "EMPTY_READS", "record_stored", "stored_arrays",
           "stored_reads", "read_schedule", "entry_read", "zero_cum", "score_cum", "EMPTY_STEPS", "supports", "worthwhile", "flip_words", "relevant_nodes", "table_masks"]

MAX_TRIALS = 64
"""At most one 64-bit word of trials."""


@dataclass
class StoredTrajectories:
    """The current network's trajectories on a batch (``L`` = the lanes, ``n`` rounded up to a multiple of 16).

    Attributes
    ----------
    words : ndarray of shape (T + 1, N), dtype=uint64
        Bit-sliced BN state after each step (row 0: the initial state).
    pose : ndarray of shape (Q, 5, L), float64
        ``pose[q, :, j]``: trial j's pose (x, y, theta, cos theta, sin theta) at the sensor reading of step
        ``1 + q * BLOCK`` (after its perturbation), the first step of block q (:data:`~sim.incremental.lanes.BLOCK`;
        ``Q = (T - 1) // BLOCK + 1`` blocks).  Lanes ``>= n`` are zero.
    score : ndarray of shape (T + 1,), uint64  (bit j of row t: trial j's score of step t)
    sums : ndarray of shape (n, P), int64  (phase score sums)
    zcum : ndarray of shape (T + 1, n), float64  (``zcum[t, j]``: sum of c_p over trial j's zero scores in steps 1..t)
    phase : ndarray of shape (T + 1, n), int64  (trial j's phase at step t; network-independent, as the rest below)
    sound : ndarray of shape (T + 1,), uint64  (the trials that hear a clap at step t)
    perturbed : ndarray of shape (T + 1,), uint64  (the trials turned at step t)
    pchange : ndarray of shape (T + 1,), uint64  (the trials whose phase at step t differs from that at step t - 1)
    """

    words: np.ndarray
    pose: np.ndarray
    score: np.ndarray
    sums: np.ndarray
    zcum: np.ndarray
    phase: np.ndarray
    sound: np.ndarray
    perturbed: np.ndarray
    pchange: np.ndarray
    records: tuple = ()
    """(is_input, Wiring -- a composed task's Wires --, Trials, Physics) of the batch, built once for every re-simulation
    (:func:`sim.incremental.resimulate.resimulate`, :func:`sim.incremental.speculate.resimulate_many`)."""
    entry: tuple | None = None
    """(key, records, entry point) of :func:`sim.incremental.resimulate.resimulate`'s compiled call, built on its first
    call (the records of the network, masks and scratch arrays it was given, and :func:`sim.kernel.entry_point` for their types)."""
    entry_many: tuple | None = None
    """The same for :func:`sim.incremental.speculate.resimulate_many` (the records of the network and masks)."""
    entry_commit: tuple | None = None
    """(key, records, entry points) of :func:`sim.incremental.resimulate.commit`'s two compiled calls, built on its
    first call."""
    flipw: np.ndarray | None = None
    """The batch's update flips as words (:func:`flip_words`), or None (the deterministic update)."""
    draws: tuple | None = None
    """Under an asynchronous scheme: the batch's draws (:func:`sim._kernels.update_kernel.draws_record`), else None."""
    readw: np.ndarray | None = None
    """Under an asynchronous scheme: shape (T + 1, N, 2**Kmax), uint64, the lanes that read each entry at each step
    (which entry a node update reads depends there on the updates before it in the step), else None."""
    relevant: np.ndarray | None = None
    """The free nodes with a path to an output node (:func:`relevant_nodes`), int64: only their states decide
    whether a re-simulated trial is back on the stored one."""
    steps: np.ndarray | None = None
    """A composed task's trajectories (:func:`record_stored` with ``task``): shape (T + 1, n), each step's score as
    the task's kernel holds it (bool for 0/1 scores, float64 for others; row 0 unused), from which
    :mod:`sim.incremental.composed` sums a candidate's phases in the kernel's order; None for the paper's passes,
    which keep 0/1 scores as lane words (``score``)."""


StoredArrays = namedtuple("StoredArrays", ["words", "pose", "score", "sums", "zcum", "phase", "sound", "perturbed", "pchange",
                                           "readw", "relevant", "steps"])
"""The arrays of :class:`StoredTrajectories` as one record for the compiled passes (:func:`stored_arrays`)."""
EMPTY_READS = np.zeros((0, 0, 0), dtype=np.uint64)
"""The per-step reads where there are none (the synchronous update: reads follow from the stored states)."""
EMPTY_STEPS = np.zeros((0, 0), dtype=np.bool_)
"""The per-step scores where there are none (the paper's passes keep the scores as lane words)."""
_NO_WORDS = np.zeros(0, dtype=np.uint64)


@numba.njit(cache=True, nogil=True, inline="always")
def stored_reads(words, regs, is_input, node, row, k, valid, out):  # pragma: no cover - compiled
    """``out[t]`` = the lanes (of ``valid``) whose synchronous update of step ``t`` reads entry ``(node, row)`` on the
    stored trajectory ``words`` (the free regulators' values of step ``t - 1``, the inputs' of step ``t``), t = 1 .. T.

    Each regulator's row and polarity are looked up once, not at every step (in-degree 3: three loads and six word
    operations a step; about 20 of the 25 us a call spent here, docs/performance.md)."""
    T = words.shape[0] - 1
    if k == 3:
        r0 = regs[node, 0]
        r1 = regs[node, 1]
        r2 = regs[node, 2]
        d0 = 0 if is_input[r0] else 1
        d1 = 0 if is_input[r1] else 1
        d2 = 0 if is_input[r2] else 1
        p0 = _FULL if (row >> 2) & 1 else np.uint64(0)  # (~(w ^ p) is w where the row's bit is 1, ~w where it is 0)
        p1 = _FULL if (row >> 1) & 1 else np.uint64(0)
        p2 = _FULL if row & 1 else np.uint64(0)
        for t in range(1, T + 1):
            out[t] = valid & ~(words[t - d0, r0] ^ p0) & ~(words[t - d1, r1] ^ p1) & ~(words[t - d2, r2] ^ p2)
        return
    for t in range(1, T + 1):
        m = valid
        for jj in range(k):
            r = regs[node, jj]
            w = words[t, r] if is_input[r] else words[t - 1, r]
            if (row >> (k - 1 - jj)) & 1:
                m &= w
            else:
                m &= ~w
        out[t] = m


@numba.njit(cache=True, nogil=True, inline="always")
def read_schedule(St, regs, is_input, node, row, k, valid, synchronous, reads, breads, frontier):  # pragma: no cover - compiled
    """Which lanes of the stored trajectories ``St`` read entry ``(node, row)``: at each step into ``reads`` (T + 1),
    in each block into ``breads``, and, for each lane that reads it, the last step before its first read's block into
    ``frontier`` (the steps up to which the candidate's scores are the stored ones; left as it is for the others).
    Returns ``(affected, first_read, last_read)``: the lanes that read it, and the first and last step at which one
    does (0 when none).  ``synchronous``: the entry a node reads follows from the state before the step
    (:func:`stored_reads`); else the reads recorded with the stored trajectories (``St.readw``) are used."""
    T = St.words.shape[0] - 1
    if synchronous:
        stored_reads(St.words, regs, is_input, node, row, k, valid, reads)
    else:
        for t in range(1, T + 1):
            reads[t] = valid & St.readw[t, node, row]
    affected = np.uint64(0)
    first_read = 0
    last_read = 0
    for t in range(1, T + 1):
        m = reads[t]
        if m != 0:
            breads[(t - 1) // BLOCK] |= m
            fresh = m & ~affected
            while fresh:
                j, bit = lowest_lane(fresh)
                fresh ^= bit
                frontier[j] = checkpoint(t, T) - 1
            affected |= m
            if first_read == 0:
                first_read = t
            last_read = t
    return affected, first_read, last_read


@numba.njit(cache=True, nogil=True)
def _read_anywhere(words, regs, kdeg, is_input, node, row, n):  # pragma: no cover - compiled
    """Whether some trial reads entry ``(node, row)`` at some step of the stored trajectories ``words`` (synchronous)."""
    valid = _FULL if n == 64 else (np.uint64(1) << np.uint64(n)) - np.uint64(1)
    reads = np.zeros(words.shape[0], dtype=np.uint64)
    stored_reads(words, regs, is_input, node, row, kdeg[node], valid, reads)
    for t in range(1, words.shape[0]):
        if reads[t] != 0:
            return True
    return False


def entry_read(stored: StoredTrajectories, kn: KernelNetwork, node: int, row: int) -> bool:
    """Whether some stored trajectory reads entry ``(node, row)`` of ``kn`` (the deterministic synchronous
    update, as :func:`sim.incremental.speculate.resimulate_many` needs): a flip that no trial reads leaves every stored trajectory as it is."""
    if stored.flipw is not None or stored.draws is not None:
        raise ParameterError("entry_read needs the deterministic synchronous update; the batch of these stored trajectories has update draws.")
    return bool(_read_anywhere(stored.words, kn.regs, kn.k, stored.records[0], int(node), int(row), stored.sums.shape[0]))


@numba.njit(cache=True, nogil=True, inline="always")
def _cum(score, steps, phase, pchange, coef, out, first):  # pragma: no cover - compiled
    """:func:`zero_cum` of the 0/1 scores as lane words ``score``, or (``steps`` not empty) of per-step scores."""
    T1 = phase.shape[0]
    n = out.shape[1]
    one = np.uint64(1)
    acc = np.zeros(n)
    cf = np.zeros(n)
    for j in range(n):
        out[0, j] = 0.0
        acc[j] = out[first - 1, j]
        cf[j] = coef[j, phase[first, j]] if first < T1 else 0.0
    for t in range(first, T1):
        pc = pchange[t]
        while pc:
            j, bit = lowest_lane(pc)
            pc ^= bit
            cf[j] = coef[j, phase[t, j]]
        if steps.shape[0] > 0:
            for j in range(n):
                acc[j] += cf[j] * (1.0 - steps[t, j])
                out[t, j] = acc[j]
        else:
            s = score[t]
            for j in range(n):
                acc[j] += cf[j] * np.float64(((s >> np.uint64(j)) & one) ^ one)
                out[t, j] = acc[j]


@numba.njit(cache=True, nogil=True)
def zero_cum(score, phase, pchange, coef, out, first):  # pragma: no cover - compiled
    """``out[t, j]`` for every trial j and the steps ``t >= first`` (``first >= 1``), on from ``out[first - 1, j]``: each
    trial's sums in the order of its steps, so the trials a commit did not change come out as they were.

    (The trials are the inner loop, a SIMD loop on running sums and the coefficients of the trials' phases, these
    changed at the phase changes ``pchange``; a zero score adds ``c_p * 1.0``, a one ``c_p * 0.0``: the same sums as
    adding only at the zeros, since every partial sum is >= +0.)"""
    _cum(score, EMPTY_STEPS, phase, pchange, coef, out, first)


@numba.njit(cache=True, nogil=True)
def score_cum(steps, phase, pchange, coef, out, first):  # pragma: no cover - compiled
    """:func:`zero_cum` of per-step scores ``steps`` (T + 1, n; bool or float64): ``out[t, j]`` = the sum of
    ``c_p * (1 - s)`` over trial j's steps 1..t, on from ``out[first - 1, j]`` (the lower bound's share of each step;
    a bound, not an error, so any order of the sums serves)."""
    _cum(_NO_WORDS, steps, phase, pchange, coef, out, first)


def _schedule(batch: TrialBatch) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The network-independent per-step facts of the batch: (phase, sound, perturbed, pchange)."""
    n, T = batch.n, batch.steps
    t = np.arange(T + 1)
    phase = np.zeros((T + 1, n), dtype=np.int64)
    sound = np.zeros((T + 1, n), dtype=bool)
    for j in range(n):
        claps = batch.claps[j, : batch.n_claps[j]]
        phase[:, j] = np.searchsorted(np.sort(claps), t, side="left")
        sound[claps, j] = True
    lanes = np.uint64(1) << np.arange(n, dtype=np.uint64)
    word = lambda flags: np.bitwise_or.reduce(np.where(flags, lanes, np.uint64(0)), axis=1)  # noqa: E731
    perturbed = batch.perturb_step[None, :] == t[:, None]
    change = np.zeros((T + 1, n), dtype=bool)
    change[1:] = phase[1:] != phase[:-1]
    return phase, word(sound), word(perturbed), word(change)


def supports(batch: TrialBatch) -> bool:
    """Whether the incremental re-simulation handles ``batch``: at most :data:`MAX_TRIALS` trials, under any update
    scheme -- the draws of every scheme are fixed in advance and do not depend on the network, so a lane back on
    the stored state and pose stays on the stored trajectory until its next read of the changed entry.  Under the
    synchronous update (with or without flips) a step's reads follow from the state before it; under the other
    schemes they are recorded with the stored trajectories (:attr:`StoredTrajectories.readw`)."""
    return batch.n <= MAX_TRIALS


MIN_UPDATES = 5
"""Under an asynchronous scheme the design loop re-simulates incrementally only with at least this many node
updates per step (random order: every node; count:M: M): a 250 + 1000-iteration design run took 1.5 x less CPU
time incrementally under random order and count:5, but 1.1 x more under random node and count:2, where the
update is too cheap to outweigh the re-simulation's per-step costs (docs/performance.md)."""


def worthwhile(batch: TrialBatch) -> bool:
    """Whether the design loop should re-simulate ``batch`` incrementally (:func:`supports` it, and under an
    asynchronous scheme with at least :data:`MIN_UPDATES` node updates per step)."""
    d = batch.draws
    if not supports(batch):
        return False
    if d is None or d.scheme.mode == "synchronous":
        return True
    return (d.order.shape[2] if d.scheme.mode == "random_order" else d.picks.shape[2]) >= MIN_UPDATES


def flip_words(batch: TrialBatch, n_nodes: int) -> np.ndarray | None:
    """The batch's update flips as words, shape (T + 1, N), uint64 (bit j of ``[t, i]``: trial j's update of node i at
    step t is negated; row 0 unused), or None without flips."""
    d = batch.draws
    if d is None or not d.flips.size:
        return None
    n, T = batch.n, batch.steps
    lanes = np.uint64(1) << np.arange(n, dtype=np.uint64)
    out = np.zeros((T + 1, n_nodes), dtype=np.uint64)
    out[1:] = np.bitwise_or.reduce(d.flips.astype(np.uint64).transpose(1, 2, 0) * lanes, axis=2)
    return out


def relevant_nodes(kn: KernelNetwork, coupling) -> np.ndarray:
    """Which nodes can change what the robot does: the output nodes and every node with a path to one, bool (N,).

    A path runs from a regulator to the node it regulates and stops at the input nodes, which the sensors
    clamp at every step (their regulators and tables are never used).  A node outside this set influences
    no output under any update scheme whose draws do not depend on the state (all of :mod:`sim.update`):
    every node's update reads only its regulators, so the states of the relevant nodes, and with them the
    wheels, the poses and the scores, do not depend on the others.  Hence (exactly):

    * a flip in the table of a node outside the set leaves every trial's error unchanged
      (:data:`design.evaluator.UNREACHABLE`);
    * a re-simulated trial is back on its stored trajectory as soon as its pose and the states of the relevant
      nodes are (:func:`sim.incremental.resimulate.resimulate`), whatever the others hold.
    """
    inputs = set(int(i) for i in coupling.input_nodes)
    reach = np.zeros(kn.n, dtype=np.bool_)
    stack = [int(i) for i in coupling.output_nodes]
    reach[stack] = True
    while stack:
        i = stack.pop()
        if i in inputs:
            continue
        for r in kn.regs[i, : kn.k[i]]:
            if not reach[r]:
                reach[r] = True
                stack.append(int(r))
    return reach


def record_stored(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, task=None) -> StoredTrajectories:
    """Simulate every trial in full and store the trajectories: with the paper's kernel (:mod:`sim.kernel`), or with
    the kernel of ``task`` (a :class:`sim.tasks.ComposedTask`; its per-step scores kept in
    :attr:`StoredTrajectories.steps` for :mod:`sim.incremental.composed`)."""
    n, T, N = batch.n, batch.steps, kn.n
    if n > MAX_TRIALS:
        raise ParameterError(f"Incremental re-simulation handles at most {MAX_TRIALS} trials; got {n}.")
    asynchronous = batch.draws is not None and batch.draws.scheme.mode != "synchronous"
    readw = np.zeros((T + 1, N, kn.tables.shape[1]), dtype=np.uint64) if asynchronous else None
    if task is None:
        sums, rec = record_steps(kn, batch, coupling, world, readw)
    else:
        sums, _, _, _, rec, _ = task._kernel_call(kn, batch, record=True, track=readw is not None, bound=None, step_reads=readw)
    r_states, r_pose, r_score = rec.states, rec.pose, rec.score
    lanes = np.uint64(1) << np.arange(n, dtype=np.uint64)
    words = np.zeros((T + 1, N), dtype=np.uint64)
    words[0] = np.bitwise_or.reduce(batch.state0.astype(np.uint64).T * lanes, axis=1)
    words[1:] = np.bitwise_or.reduce(r_states.astype(np.uint64).transpose(1, 2, 0) * lanes, axis=2)
    pose = np.zeros(((T - 1) // BLOCK + 1, 5, (n + 15) & ~15))
    pose[:, :, :n] = r_pose[:, ::BLOCK].transpose(1, 2, 0)
    score = np.zeros(T + 1, dtype=np.uint64)
    phase, sound, perturbed, pchange = _schedule(batch)
    zcum = np.zeros((T + 1, n))
    steps = None
    if task is None:
        score[1:] = np.bitwise_or.reduce(r_score.astype(np.uint64).T * lanes, axis=1)
        zero_cum(score, phase, pchange, batch.coef, zcum, 1)
    else:
        steps = np.zeros((T + 1, n), dtype=np.bool_ if task.score_dtype == "u1" else np.float64)
        steps[1:] = r_score.T if steps.dtype == np.float64 else r_score.T != 0
        score_cum(steps, phase, pchange, batch.coef, zcum, 1)
    is_input = np.zeros(kn.n, dtype=np.bool_)
    is_input[list(coupling.input_nodes)] = True
    if task is None:
        records = (is_input, pr.wiring(coupling), pr.trial_arrays(batch), pr.physics(world))
    else:  # (the task's input and output wires and its kernel's physics: sim.tasks.ComposedTask's composition)
        _, _, wires, physics = task._composition
        records = (is_input, wires, pr.trial_arrays(batch), physics)
    reach = relevant_nodes(kn, coupling)
    return StoredTrajectories(words, pose, score, sums, zcum, phase, sound, perturbed, pchange, records, flipw=flip_words(batch, N),
                              draws=draws_record(batch.draws) if asynchronous else None, readw=readw,
                              relevant=np.array([i for i in kn.free if reach[i]], dtype=np.int64), steps=steps)


def stored_arrays(stored: StoredTrajectories) -> StoredArrays:
    """The arrays of ``stored`` as the record the compiled passes read (:data:`EMPTY_READS` for no per-step reads)."""
    return StoredArrays(stored.words, stored.pose, stored.score, stored.sums, stored.zcum, stored.phase, stored.sound,
                        stored.perturbed, stored.pchange, EMPTY_READS if stored.readw is None else stored.readw, stored.relevant,
                        EMPTY_STEPS if stored.steps is None else stored.steps)


def table_masks(kn: KernelNetwork) -> np.ndarray:
    """The truth tables as 0 / all-ones words, shape (N, 2**Kmax), uint64."""
    return np.where(kn.tables.astype(bool), _FULL, np.uint64(0))
