"""Exact incremental re-simulation after a one-entry change of a truth table (bit-sliced, numba).

Local search evaluates networks that differ from the current one in one truth-table entry
``(node, row)``.  In a trial, the changed network behaves exactly like the current one until the
first step at which it reads that entry; once its trajectory comes back to the stored one (the same
free-node state and a bit-identical pose at the start of a step), it again behaves like the current
one until the next step at which the stored trajectory reads the entry.

:class:`Reference` stores the current network's trajectories on a batch of at most 64 trials, bit-
sliced like :mod:`sim.kernel` (trial ``j`` is bit ``j`` of every word).  :func:`resimulate` runs the
trials in lock-step, each *lane* (trial) active only between a read of the changed entry and its merge
back, and adds the stored scores for every other step.  The lower bound of the mean error used for
early rejection is the same as in :func:`sim.kernel.evaluate`: the weighted count of zero scores so
far (stored for inactive steps, simulated for active ones).  The phase score sums it returns are
exactly those of a full simulation (tests check it against :func:`sim.kernel.evaluate`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.kernel import _FULL, BOUND_MARGIN, KernelNetwork, _call, _dist2, _drive, _heading, _sector, _sense, _turn, _update, interruptible, pivot_table
from sim.trials import TrialBatch
from sim.world import WorldConfig

__all__ = ["Reference", "record_reference", "resimulate", "commit", "Resimulation", "MAX_TRIALS"]

MAX_TRIALS = 64
"""At most one 64-bit word of trials."""


@dataclass
class Reference:
    """The current network's trajectories on a batch.

    Attributes
    ----------
    words : ndarray of shape (T + 1, N), dtype=uint64
        Bit-sliced BN state after each step (row 0: the initial state).
    pose : ndarray of shape (n, T + 2, 5), float64
        Row t: the pose (x, y, theta, cos theta, sin theta) at the sensor reading of step t (after its
        perturbation); row T + 1: the final pose.
    score : ndarray of shape (n, T + 1), uint8  (row t: score of step t)
    sums : ndarray of shape (n, P), int64  (phase score sums)
    zcum : ndarray of shape (n, T + 1), float64  (per trial: sum of c_p over its zero scores in steps 1..t)
    """

    words: np.ndarray
    pose: np.ndarray
    score: np.ndarray
    sums: np.ndarray
    zcum: np.ndarray


@dataclass
class Resimulation:
    """Outcome of :func:`resimulate` (the scratch arrays hold the changed steps until :func:`commit`)."""

    sums: np.ndarray  # (n, P) int64, the candidate's phase score sums
    affected: int  # mask of the trials that read the entry
    rejected: bool
    steps_simulated: int
    first: int  # first and last step with an active lane (0 when none)
    last: int


_DEBRUIJN_INT = 0x03F79D71B4CB0A89
_DEBRUIJN = np.uint64(_DEBRUIJN_INT)
_DEBRUIJN_INDEX = np.zeros(64, dtype=np.int64)
for _i in range(64):
    _DEBRUIJN_INDEX[((_DEBRUIJN_INT << _i) & 0xFFFFFFFFFFFFFFFF) >> 58] = _i


@numba.njit(cache=True, nogil=True, inline="always")
def _lowest_lane(a):  # pragma: no cover - compiled
    """(index of the lowest set bit of a != 0, that bit)."""
    low = a & (~a + np.uint64(1))
    return _DEBRUIJN_INDEX[(low * _DEBRUIJN) >> np.uint64(58)], low


@numba.njit(cache=True, nogil=True)
def _zero_cum(score, claps, nclaps, coef, out):  # pragma: no cover - compiled
    n, T1 = score.shape
    for j in range(n):
        ph = 0
        acc = 0.0
        out[j, 0] = 0.0
        for t in range(1, T1):
            while ph < nclaps[j] and claps[j, ph] < t:
                ph += 1
            if score[j, t] == 0:
                acc += coef[j, ph]
            out[j, t] = acc


def record_reference(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig) -> Reference:
    """Simulate every trial in full (with :mod:`sim.kernel`) and store the trajectories."""
    n, T, N = batch.n, batch.steps, kn.n
    if n > MAX_TRIALS:
        raise ParameterError(f"Incremental re-simulation handles at most {MAX_TRIALS} trials; got {n}.")
    sums, _, _, _, rec = _call(kn, batch, coupling, world, record=True, track=False, bound=None)
    r_states, r_pose, _, _, _, _, r_score, r_final = rec
    lanes = np.uint64(1) << np.arange(n, dtype=np.uint64)
    words = np.zeros((T + 1, N), dtype=np.uint64)
    words[0] = np.bitwise_or.reduce(batch.state0.astype(np.uint64).T * lanes, axis=1)
    words[1:] = np.bitwise_or.reduce(r_states.astype(np.uint64).transpose(1, 2, 0) * lanes, axis=2)
    pose = np.zeros((n, T + 2, 5))
    pose[:, 1 : T + 1] = r_pose
    pose[:, T + 1] = r_final
    score = np.zeros((n, T + 1), dtype=np.uint8)
    score[:, 1:] = r_score
    zcum = np.zeros((n, T + 1))
    _zero_cum(score, batch.claps, batch.n_claps, batch.coef, zcum)
    return Reference(words, pose, score, sums, zcum)


def new_scratch(ref: Reference) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Scratch arrays for :func:`resimulate`: (words, pose, score, active mask per step)."""
    return (np.zeros_like(ref.words), np.zeros_like(ref.pose), np.zeros_like(ref.score), np.zeros(ref.words.shape[0], dtype=np.uint64))


@numba.njit(cache=True, nogil=True)
def _resim(
    node, row, regs, kdeg, masks, free, is_input, sound_node, light_nodes, code, left_node, right_node,
    claps, nclaps, pstep, pangle, coef, soff, wfac, noisy, T, speed, dt, L, lo, hi, lx, ly, pivots,
    ref_words, ref_pose, ref_score, ref_sums, zcum,
    s_words, s_pose, s_score, s_active, use_bound, bound_total,
):  # pragma: no cover - compiled
    n = ref_pose.shape[0]
    N = kdeg.size
    one = np.uint64(1)
    valid = _FULL if n == 64 else (one << np.uint64(n)) - one
    # 1. lanes reading (node, row) at each step of the stored trajectories
    k = kdeg[node]
    reads = np.zeros(T + 1, dtype=np.uint64)
    affected = np.uint64(0)
    first_read = 0
    last_read = 0
    frontier = np.full(n, T, dtype=np.int64)  # steps up to which each lane's candidate zeros are known
    for t in range(1, T + 1):
        m = valid
        for jj in range(k):
            r = regs[node, jj]
            w = ref_words[t, r] if is_input[r] else ref_words[t - 1, r]
            if (row >> (k - 1 - jj)) & 1:
                m &= w
            else:
                m &= ~w
        reads[t] = m
        if m != 0:
            fresh = m & ~affected
            while fresh:
                j, bit = _lowest_lane(fresh)
                fresh ^= bit
                frontier[j] = t - 1
            affected |= m
            if first_read == 0:
                first_read = t
            last_read = t
    sums = ref_sums.copy()
    if affected == 0:
        return sums, affected, False, 0, 0, 0
    # 2. lock-step re-simulation of the active lanes
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    buf = np.zeros(masks.shape[1], dtype=np.uint64)
    xs = np.zeros(n)
    ys = np.zeros(n)
    ths = np.zeros(n)
    cs = np.zeros(n)
    sn = np.zeros(n)
    ph = np.zeros(n, dtype=np.int64)
    active = np.uint64(0)
    # lower bound of the sum of the candidate's errors: its zeros up to each lane's frontier
    lb = 0.0
    for j in range(n):
        lb += zcum[j, frontier[j]]
    if use_bound and lb > bound_total:
        return sums, affected, True, 0, first_read, 0
    simulated = 0
    last_active = 0
    for t in range(first_read, T + 1):
        join = reads[t] & ~active
        if active == 0 and join == 0:
            if t > last_read:
                break
            continue
        # merge check for lanes that were active in step t - 1
        if active != 0:
            diff = np.uint64(0)
            for fi in range(free.size):
                i = free[fi]
                diff |= words[i] ^ ref_words[t - 1, i]
            a = active
            while a:
                j, bit = _lowest_lane(a)
                a ^= bit
                if pstep[j] == t:
                    ths[j] = _turn(ths[j], pangle[j])
                    cs[j], sn[j] = _heading(ths[j])
                if (
                    (diff & bit) == 0 and xs[j] == ref_pose[j, t, 0] and ys[j] == ref_pose[j, t, 1] and ths[j] == ref_pose[j, t, 2]
                    and cs[j] == ref_pose[j, t, 3] and sn[j] == ref_pose[j, t, 4]
                ):
                    active &= ~bit
                    # merged: identical to the stored trajectory until its next read of the entry
                    nxt = T + 1
                    for tt in range(t, T + 1):
                        if (reads[tt] >> np.uint64(j)) & one:
                            nxt = tt
                            break
                    lb += zcum[j, nxt - 1] - zcum[j, t - 1]
                    frontier[j] = nxt - 1
            join = reads[t] & ~active
        if join != 0:
            for i in range(N):
                words[i] = (words[i] & ~join) | (ref_words[t - 1, i] & join)
            a = join
            while a:
                j, bit = _lowest_lane(a)
                a ^= bit
                if True:
                    xs[j] = ref_pose[j, t, 0]
                    ys[j] = ref_pose[j, t, 1]
                    ths[j] = ref_pose[j, t, 2]
                    cs[j] = ref_pose[j, t, 3]
                    sn[j] = ref_pose[j, t, 4]
            active |= join
        if active == 0:
            continue
        last_active = t
        s_active[t] = active
        # sensors of the active lanes
        words[sound_node] &= ~active
        for b in range(4):
            words[light_nodes[b]] &= ~active
        a = active
        while a:
            j, bit = _lowest_lane(a)
            a ^= bit
            if True:
                while ph[j] < nclaps[j] and claps[j, ph[j]] < t:
                    ph[j] += 1
                snd = ph[j] < nclaps[j] and claps[j, ph[j]] == t
                sec = _sector(xs[j], ys[j], cs[j], sn[j], lx, ly)
                if noisy:
                    sec = _sense(sec, soff[j, t - 1])
                if snd:
                    words[sound_node] |= bit
                for b in range(4):
                    if code[sec, b]:
                        words[light_nodes[b]] |= bit
                s_pose[j, t, 0] = xs[j]
                s_pose[j, t, 1] = ys[j]
                s_pose[j, t, 2] = ths[j]
                s_pose[j, t, 3] = cs[j]
                s_pose[j, t, 4] = sn[j]
        # synchronous update (all lanes; only the active ones matter)
        _update(words, new, regs, kdeg, masks, free, buf)
        for i in range(N):
            words[i] = new[i]
            s_words[t, i] = new[i]
        wl = words[left_node]
        wr = words[right_node]
        a = active
        while a:
            j, bit = _lowest_lane(a)
            a ^= bit
            if True:
                sh = np.uint64(j)
                vl = 0.0
                vr = 0.0
                if (wl >> sh) & one:
                    vl = speed * wfac[j, t - 1, 0] if noisy else speed
                if (wr >> sh) & one:
                    vr = speed * wfac[j, t - 1, 1] if noisy else speed
                before = _dist2(xs[j], ys[j], lx, ly)
                xs[j], ys[j], ths[j], cs[j], sn[j] = _drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, dt, L, lo, hi, noisy, pivots)
                after = _dist2(xs[j], ys[j], lx, ly)
                p = ph[j]
                sc = (after < before) if p % 2 == 0 else (after > before)
                s = 1 if sc else 0
                s_score[j, t] = s
                d = s - int(ref_score[j, t])
                if d != 0:
                    sums[j, p] += d
                if s == 0:
                    lb += coef[j, p]
                frontier[j] = t
                simulated += 1
                if t == T:
                    s_pose[j, T + 1, 0] = xs[j]
                    s_pose[j, T + 1, 1] = ys[j]
                    s_pose[j, T + 1, 2] = ths[j]
                    s_pose[j, T + 1, 3] = cs[j]
                    s_pose[j, T + 1, 4] = sn[j]
        if use_bound and lb > bound_total:
            return sums, affected, True, simulated, first_read, last_active
    return sums, affected, False, simulated, first_read, last_active


@numba.njit(cache=True, nogil=True)
def _commit(first, last, T, s_words, s_pose, s_score, s_active, ref_words, ref_pose, ref_score):  # pragma: no cover
    n = ref_pose.shape[0]
    N = ref_words.shape[1]
    one = np.uint64(1)
    for t in range(first, last + 1):
        a = s_active[t]
        if a == 0:
            continue
        for i in range(N):
            ref_words[t, i] = (ref_words[t, i] & ~a) | (s_words[t, i] & a)
        for j in range(n):
            if (a >> np.uint64(j)) & one:
                ref_score[j, t] = s_score[j, t]
                for c in range(5):
                    ref_pose[j, t, c] = s_pose[j, t, c]
                if t == T:
                    for c in range(5):
                        ref_pose[j, T + 1, c] = s_pose[j, T + 1, c]
        s_active[t] = 0


def _args(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, masks: np.ndarray):
    is_input = np.zeros(kn.n, dtype=np.bool_)
    is_input[list(coupling.input_nodes)] = True
    return (
        kn.regs, kn.k, masks, kn.free, is_input, coupling.sound, np.array(coupling.light, dtype=np.int64), coupling.code_table,
        coupling.left, coupling.right, batch.claps, batch.n_claps, batch.perturb_step, batch.perturb_angle, batch.coef,
        batch.sector_offset, batch.wheel_factor, world.noisy, batch.steps, world.speed, world.dt, world.wheel_base,
        world.lo, world.hi, world.light_x, world.light_y, pivot_table(world),
    )


def table_masks(kn: KernelNetwork) -> np.ndarray:
    """The truth tables as 0 / all-ones words, shape (N, 2**Kmax), uint64."""
    return np.where(kn.tables.astype(bool), _FULL, np.uint64(0))


def resimulate(
    kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, ref: Reference,
    node: int, row: int, masks: np.ndarray, scratch: tuple, bound: float | None = None,
) -> Resimulation:
    """Phase score sums of ``kn`` (whose entry ``(node, row)`` differs from the reference network).

    ``masks`` are ``kn``'s tables as words (:func:`table_masks`, kept in sync by the caller);
    ``scratch`` comes from :func:`new_scratch`.  With ``bound``, stops (``rejected=True``) as soon as a
    lower bound of the mean error exceeds ``bound`` + :data:`sim.kernel.BOUND_MARGIN`.
    """
    s_words, s_pose, s_score, s_active = scratch
    s_active[:] = 0
    sums, affected, rejected, simulated, first, last = interruptible(
        _resim, node, row, *_args(kn, batch, coupling, world, masks), ref.words, ref.pose, ref.score, ref.sums, ref.zcum,
        s_words, s_pose, s_score, s_active, bound is not None, 0.0 if bound is None else (bound + BOUND_MARGIN) * batch.n,
    )
    return Resimulation(sums, int(affected), bool(rejected), int(simulated), int(first), int(last))


def commit(res: Resimulation, ref: Reference, scratch: tuple, batch: TrialBatch) -> None:
    """Make the accepted candidate the reference (copy its changed steps in)."""
    s_words, s_pose, s_score, s_active = scratch
    if res.affected:
        _commit(res.first, res.last, batch.steps, s_words, s_pose, s_score, s_active, ref.words, ref.pose, ref.score)
        _zero_cum(ref.score, batch.claps, batch.n_claps, batch.coef, ref.zcum)
    ref.sums[...] = res.sums
