"""Blocks and lanes: the step and bit bookkeeping shared by the passes of :mod:`sim.incremental`.

A pass re-simulates its trials in lock-step, trial ``j`` (a *lane*) being bit ``j`` of every word; a lane joins and
merges back only at the first step of a block of :data:`BLOCK` steps.  The compiled helpers here find lanes in a
word, the first step of a block, a lane's next read of the changed entry, and keep each lane's score changes and
zeros for the phase score sums and the lower bound of the error.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["BLOCK", "SPARSE", "checkpoint", "lowest_lane", "next_read", "tally", "add_word", "lane_count", "flush_counts", "flush_lane", "count_step", "join_poses",
           "bound_of", "largest_coef"]

SPARSE = 3
"""With at most this many active lanes a step runs lane by lane; with more, every lane in SIMD loops (both exact).
(3 rather than 6 since the lanes join and merge in blocks: 1000 + 4000-iteration design runs, best of 4 and 5
interleaved, 1.48 and 1.61 s against 1.58 and 1.72 s; docs/performance.md.)"""
BLOCK = 8
"""The steps of a block: a re-simulated lane joins and merges back only at a block's first step (``t = 1, 9, 17, ...``),
and the stored trajectories keep the poses of those steps alone.

* Joining early is exact: a lane whose first read of the flipped entry is at step t joins at the first step c of its
  block, and until t it does what the stored trajectory did (the changed entry is not read), to the same values.
* Merging is exact: a lane back on the stored trajectory (the same relevant state, a bit-identical pose) at a block's
  first step that does not read the entry in that block stays on the stored trajectory until the block of its next
  read, where it joins again.
* What it saves: a merge check every step cost more than the steps it saved (a paper-schedule run of 1000 + 4000
  iterations about 9 % faster with checks every 8th step; docs/performance.md); the stored poses
  take an eighth of the memory, and a pass that keeps its changed steps writes an eighth of the poses."""


@numba.njit(cache=True, nogil=True, inline="always")
def checkpoint(t, T):  # pragma: no cover - compiled
    """The first step of step t's block (:data:`BLOCK`), or T + 1 for t = T + 1 (no such step)."""
    return t - (t - 1) % BLOCK if t <= T else T + 1


_DEBRUIJN_INT = 0x03F79D71B4CB0A89
_DEBRUIJN = np.uint64(_DEBRUIJN_INT)
_DEBRUIJN_INDEX = np.zeros(64, dtype=np.int64)
for _i in range(64):
    _DEBRUIJN_INDEX[((_DEBRUIJN_INT << _i) & 0xFFFFFFFFFFFFFFFF) >> 58] = _i


@numba.njit(cache=True, nogil=True, inline="always")
def lowest_lane(a):  # pragma: no cover - compiled
    """(index of the lowest set bit of a != 0, that bit)."""
    low = a & (~a + np.uint64(1))
    return _DEBRUIJN_INDEX[(low * _DEBRUIJN) >> np.uint64(58)], low


@numba.njit(cache=True, nogil=True, inline="always")
def next_read(reads, j, t, T):  # pragma: no cover - compiled
    """The first step ``>= t`` at which lane ``j`` reads the flipped entry (``reads``: one word per step), T + 1 if none."""
    for tt in range(t, T + 1):
        if (reads[tt] >> np.uint64(j)) & np.uint64(1):
            return tt
    return T + 1


# The phase score sums and the lower bound of a pass, per lane (SIMD loops rather than a loop over the lanes whose
# score changed or is zero: those two were about a fifth of a step of a bounded pass, docs/performance.md).
# ``dcnt[j]``: lane j's score changes against the stored scores in its current phase, not yet in the sums
# (added at its next phase change and at the end); ``lz[j]``: the sum of ``cf[j]`` (the coefficient of its current
# phase) over its zero scores in the steps it was active.  The bound's check adds the lanes' ``lz`` to the rest of the
# bound only when the zeros since the last addition, each counted at the largest coefficient, could have crossed it:
# the check then fires at the same step as one made at every step.


@numba.njit(cache=True, nogil=True, inline="always")
def tally(dcnt, lz, cf, sc, stored, active, zeros, L):  # pragma: no cover - compiled
    """For the lanes ``j < L``: ``dcnt[j]`` += the change of score ``sc[j]`` against bit j of ``stored`` (lanes of
    ``active``), ``lz[j]`` += ``cf[j]`` for the lanes of ``zeros``."""
    one = np.uint64(1)
    for j in range(L):
        sh = np.uint64(j)
        dcnt[j] += (np.int64(sc[j]) - np.int64((stored >> sh) & one)) * np.int64((active >> sh) & one)
        lz[j] += cf[j] * np.float64((zeros >> sh) & one)


# A pass's per-lane tallies between two blocks' first steps as word counters (:func:`count_step`): each step adds its
# lanes' score changes and zeros to three 4-bit bit-sliced counters (each of four words, bit j = lane j), a few word
# operations instead of a loop over the lanes; the counts go into ``dcnt`` and ``lz`` at a block's first step (at
# most 8 steps: BLOCK), before a lane's phase change, a bound's check and the end (:func:`flush_counts`,
# :func:`flush_lane`).  The phase sums come out the same integers; ``lz``'s sums, which only bound the error from
# below, round differently from adding ``cf[j]`` at every zero (far below the bound's margin).


@numba.njit(cache=True, nogil=True, inline="always")
def add_word(c0, c1, c2, c3, w):  # pragma: no cover - compiled
    """The 4-bit counters (bit j of ``c0 .. c3``: lane j's count) plus the lanes of ``w`` (a count stays below 16)."""
    k0 = c0 & w
    c0 ^= w
    k1 = c1 & k0
    c1 ^= k0
    k2 = c2 & k1
    c2 ^= k1
    return c0, c1, c2, c3 | k2


@numba.njit(cache=True, nogil=True, inline="always")
def lane_count(c0, c1, c2, c3, sh):  # pragma: no cover - compiled
    """Lane ``sh``'s count in the 4-bit counters ``c0 .. c3``."""
    one = np.uint64(1)
    return (((c0 >> sh) & one) | (((c1 >> sh) & one) << one) | (((c2 >> sh) & one) << np.uint64(2))
            | (((c3 >> sh) & one) << np.uint64(3)))


@numba.njit(cache=True, nogil=True, inline="always")
def flush_counts(dcnt, lz, cf, C, L):  # pragma: no cover - compiled
    """For the lanes ``j < L``: ``dcnt[j]`` += the count of up minus the count of down changes, ``lz[j]`` += ``cf[j]``
    times the count of zeros (``C``: the 12 counter words, up, down, zeros; the caller clears them)."""
    for j in range(L):
        sh = np.uint64(j)
        dcnt[j] += np.int64(lane_count(C[0], C[1], C[2], C[3], sh)) - np.int64(lane_count(C[4], C[5], C[6], C[7], sh))
        lz[j] += cf[j] * np.float64(lane_count(C[8], C[9], C[10], C[11], sh))


@numba.njit(cache=True, nogil=True, inline="always")
def flush_lane(dcnt, lz, cf, C, j, bit):  # pragma: no cover - compiled
    """:func:`flush_counts` of lane ``j`` alone (``bit``: its bit), its counts cleared."""
    sh = np.uint64(j)
    dcnt[j] += np.int64(lane_count(C[0], C[1], C[2], C[3], sh)) - np.int64(lane_count(C[4], C[5], C[6], C[7], sh))
    lz[j] += cf[j] * np.float64(lane_count(C[8], C[9], C[10], C[11], sh))
    for k in range(12):
        C[k] &= ~bit


@numba.njit(cache=True, nogil=True, inline="always")
def count_step(C, up, down, zeros):  # pragma: no cover - compiled
    """Add a step's lanes to the counters ``C``: those whose score went up (0 stored, 1 now), down, and the zeros."""
    C[0], C[1], C[2], C[3] = add_word(C[0], C[1], C[2], C[3], up)
    C[4], C[5], C[6], C[7] = add_word(C[4], C[5], C[6], C[7], down)
    C[8], C[9], C[10], C[11] = add_word(C[8], C[9], C[10], C[11], zeros)


@numba.njit(cache=True, nogil=True, inline="always")
def join_poses(pose, q, lanes, trial, xs, ys, ths, cs, sn):  # pragma: no cover - compiled
    """Lane j's pose = the stored pose of its trial ``trial[j]`` at block q, for the lanes set in ``lanes`` (they join)."""
    while lanes:
        j, bit = lowest_lane(lanes)
        lanes ^= bit
        tj = trial[j]
        xs[j] = pose[q, 0, tj]
        ys[j] = pose[q, 1, tj]
        ths[j] = pose[q, 2, tj]
        cs[j] = pose[q, 3, tj]
        sn[j] = pose[q, 4, tj]


@numba.njit(cache=True, nogil=True, inline="always")
def bound_of(lb, lz, o, n):  # pragma: no cover - compiled
    """``lb`` plus the zeros of the lanes ``o .. o + n - 1`` (in lane order)."""
    acc = lb
    for jj in range(n):
        acc += lz[o + jj]
    return acc


@numba.njit(cache=True, nogil=True, inline="always")
def largest_coef(coef):  # pragma: no cover - compiled
    """The largest phase coefficient of the batch, made larger by a millionth (an upper bound of one zero's share of
    the bound whatever the rounding of the sums)."""
    c = 0.0
    for j in range(coef.shape[0]):
        for p in range(coef.shape[1]):
            c = max(c, coef[j, p])
    return c * (1.0 + 1e-6)
