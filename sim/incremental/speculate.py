"""Several candidates at once: the re-simulation of up to :func:`max_candidates` one-entry flips in one pass.

Candidate c of a pass occupies lanes ``c * s .. c * s + n - 1`` of the words (``n`` trials, ``s`` =
:func:`lane_stride`): its lanes read the tables with its own entry flipped, and everything else of the pass is per
lane, so each candidate's lanes do exactly what a pass of its own (:func:`sim.incremental.resimulate.resimulate`)
does -- same steps, same merges, same lower bound summed in the same order, the same early rejection -- while the
per-step costs (the bit-sliced update, the SIMD physics) are paid once for all of them.  The pass keeps no changed
steps: an accepted candidate is re-simulated alone before its commit (most candidates are rejected).
"""

from __future__ import annotations

import numba
import numpy as np

from logs.errors import ParameterError
from sim._kernels import primitives as pr
from sim._kernels.primitives import FULL as _FULL
from sim.incremental.lanes import BLOCK, SPARSE, bound_of, checkpoint, join_poses, largest_coef, lowest_lane, next_read, tally
from sim.incremental.resimulate import Resimulation
from sim.incremental.stored import MAX_TRIALS, StoredTrajectories, read_schedule, stored_arrays
from sim.kernel import BOUND_MARGIN, KernelNetwork, entry_point, interruptible
from sim.trials import TrialBatch

__all__ = ["max_candidates", "lane_stride", "resimulate_many"]

def max_candidates(n: int) -> int:
    """How many candidates of ``n`` trials fit one pass (64-bit words)."""
    return MAX_TRIALS // n


@numba.njit(cache=True, nogil=True)
def lane_stride(n: int) -> int:  # pragma: no cover - compiled (and called from Python)
    """The lanes between two candidates' first trials in a pass of ``max_candidates(n)``: ``n`` rounded up to a
    multiple of 16 where they still fit the word (30 trials: candidates at lanes 0 and 32), else ``n``; the SIMD
    loops of a step then cover only the candidates with active lanes."""
    s = (n + 15) & ~15
    return s if (64 // n) * s <= 64 else n


@numba.njit(cache=True, nogil=True, inline="always")
def _spread(w, s, G):  # pragma: no cover - compiled
    """The trial word ``w`` repeated for each of the G candidates, ``s`` lanes apart (:func:`lane_stride`)."""
    out = w
    for c in range(1, G):
        out |= w << np.uint64(c * s)
    return out


@numba.njit(cache=True, nogil=True)
def _resim_many(cands, net, is_input, W, tr, P, St, use_bound, bound_total):  # pragma: no cover - compiled
    regs, kdeg, base_masks, free = net
    G = cands.shape[0]
    n = St.sums.shape[0]
    T = St.words.shape[0] - 1
    N = kdeg.size
    one = np.uint64(1)
    valid = _FULL if n == 64 else (one << np.uint64(n)) - one
    s = lane_stride(n)
    trial = np.zeros(64, dtype=np.int64)
    group = np.zeros(64, dtype=np.int64)
    gmask = np.zeros(G, dtype=np.uint64)
    for c in range(G):
        gmask[c] = valid << np.uint64(c * s)
        for jj in range(n):
            trial[c * s + jj] = jj
            group[c * s + jj] = c
    masks = base_masks.copy()
    for c in range(G):
        masks[cands[c, 0], cands[c, 1]] ^= gmask[c]
    # 1. per candidate: the lanes reading its entry at each step of the stored trajectories, and in each block
    reads = np.zeros(T + 1, dtype=np.uint64)
    breads = np.zeros((T - 1) // BLOCK + 1, dtype=np.uint64)
    affected = np.zeros(G, dtype=np.uint64)
    first = np.zeros(G, dtype=np.int64)
    last_read = np.zeros(G, dtype=np.int64)
    lb = np.zeros(G)
    frontier = np.full(n, T, dtype=np.int64)
    rc = np.zeros(T + 1, dtype=np.uint64)
    bc = np.zeros_like(breads)
    for c in range(G):
        node = cands[c, 0]
        row = cands[c, 1]
        frontier[:] = T
        bc[:] = 0
        aff, first_read, last_read[c] = read_schedule(St, regs, is_input, node, row, kdeg[node], valid, True, rc, bc, frontier)
        sh = np.uint64(c * s)  # (the candidate's lanes)
        for t in range(1, T + 1):
            reads[t] |= rc[t] << sh
        for q in range(bc.size):
            breads[q] |= bc[q] << sh
        if first_read != 0:
            first[c] = checkpoint(first_read, T)
        affected[c] = aff
        for j in range(n):
            lb[c] += St.zcum[frontier[j], j]
    sums = np.zeros((G, n, St.sums.shape[1]), dtype=np.int64)
    for c in range(G):
        sums[c] = St.sums
    rejected = np.zeros(G, dtype=np.bool_)
    simulated = np.zeros(G, dtype=np.int64)
    last = np.zeros(G, dtype=np.int64)
    alive = np.uint64(0)
    t0 = T + 1
    for c in range(G):
        if affected[c] == 0:
            continue
        if use_bound and lb[c] > bound_total[c]:
            rejected[c] = True
            continue
        alive |= gmask[c]
        t0 = min(t0, first[c])
    # 2. lock-step re-simulation of the active lanes of every candidate still alive
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    buf = np.zeros(masks.shape[1], dtype=np.uint64)
    k3 = pr.all_k3(kdeg, free)
    pk = pr.pack3(regs, masks, free) if k3 else np.zeros((0, 12), dtype=np.uint64)
    pv = pr.pack3v(regs, masks, free, N) if k3 else np.zeros((0, 8), dtype=np.uint64)  # (empty: update3)
    vec = pv.shape[0] > 0
    nf = np.zeros(free.size, dtype=np.uint64)
    xs = np.zeros(64)
    ys = np.zeros(64)
    ths = np.zeros(64)
    cs = np.zeros(64)
    sn = np.zeros(64)
    secs = np.ones(64, dtype=np.int64)
    lw = np.zeros(64, dtype=np.uint8)
    rw = np.zeros(64, dtype=np.uint8)
    par = np.zeros(64, dtype=np.uint8)
    sc = np.zeros(64, dtype=np.bool_)
    lwords = np.zeros(4, dtype=np.uint64)
    cv = pr.code_values(W.code)
    active = np.uint64(0)
    # the phase score sums and the bound per lane, as in _resim (each candidate's lanes as a pass of its own)
    dcnt = np.zeros(64, dtype=np.int64)
    lz = np.zeros(64)
    cf = np.zeros(64)
    tt0 = min(t0, T)
    for c in range(G):
        for jj in range(n):
            cf[c * s + jj] = tr.coef[jj, St.phase[tt0, jj]]
            par[c * s + jj] = St.phase[tt0, jj] & 1
    cmax = largest_coef(tr.coef)
    slack = np.zeros(G)
    est = np.zeros(G)
    for c in range(G):
        slack[c] = bound_total[c] - lb[c]
    tnow = tt0
    later = 0  # the last read of the candidates still alive
    for c in range(G):
        if alive & gmask[c]:
            later = max(later, last_read[c])
    sparse = True
    lo = 0
    hi = 0
    for t in range(t0, T + 1):
        if alive == 0:
            break
        tnow = t
        pcw = _spread(St.pchange[t], s, G)
        while pcw:
            j, bit = lowest_lane(pcw)
            pcw ^= bit
            tj = trial[j]
            sums[group[j], tj, St.phase[t - 1, tj]] += dcnt[j]
            dcnt[j] = 0
            cf[j] = tr.coef[tj, St.phase[t, tj]]
            par[j] = St.phase[t, tj] & 1
        if active != 0:
            pt = _spread(St.perturbed[t], s, G) & active
            while pt:
                j, bit = lowest_lane(pt)
                pt ^= bit
                ths[j] = pr.turn(ths[j], tr.perturb_angle[trial[j]])
                cs[j], sn[j] = pr.heading(ths[j])
        if (t - 1) % BLOCK == 0:  # a block's first step: merges and joins, as in _resim
            q = (t - 1) // BLOCK
            breads_q = breads[q] & alive
            if active != 0:
                diff = np.uint64(0)  # (the relevant nodes alone decide: relevant_nodes)
                for fi in range(St.relevant.size):
                    i = St.relevant[fi]
                    diff |= words[i] ^ _spread(St.words[t - 1, i], s, G)
                same = np.uint64(0)
                a = active & ~diff & ~breads_q
                if pr.popcount(a) <= SPARSE:
                    while a:
                        j, bit = lowest_lane(a)
                        a ^= bit
                        tj = trial[j]
                        if (xs[j] == St.pose[q, 0, tj] and ys[j] == St.pose[q, 1, tj] and ths[j] == St.pose[q, 2, tj]
                                and cs[j] == St.pose[q, 3, tj] and sn[j] == St.pose[q, 4, tj]):
                            same |= bit
                else:  # (as in _resim: every lane of the candidates concerned, in SIMD loops)
                    for c in range(G):
                        if a & gmask[c]:
                            o = c * s
                            for jj in range(min(pr.lanes(n), 64 - o)):
                                eq = ((xs[o + jj] == St.pose[q, 0, jj]) & (ys[o + jj] == St.pose[q, 1, jj]) & (ths[o + jj] == St.pose[q, 2, jj])
                                      & (cs[o + jj] == St.pose[q, 3, jj]) & (sn[o + jj] == St.pose[q, 4, jj]))
                                same |= np.uint64(eq) << np.uint64(o + jj)
                    same &= a
                merged = active & ~diff & ~breads_q & same
                while merged:
                    j, bit = lowest_lane(merged)
                    merged ^= bit
                    active &= ~bit
                    back = checkpoint(next_read(reads, j, t, T), T)
                    tj = trial[j]
                    lb[group[j]] += St.zcum[back - 1, tj] - St.zcum[t - 1, tj]
                    est[group[j]] = np.inf
            join = breads_q & ~active
            if join != 0:
                for i in range(N):
                    words[i] = (words[i] & ~join) | (_spread(St.words[t - 1, i], s, G) & join)
                join_poses(St.pose, q, join, trial, xs, ys, ths, cs, sn)
                active |= join
            sparse = pr.popcount(active) <= SPARSE
            lo = 64
            hi = 0
            for c in range(G):
                if active & gmask[c]:
                    lo = min(lo, c * s)
                    hi = max(hi, c * s + n)
            lo &= ~15  # the SIMD loops cover lanes lo .. hi - 1: the candidates with active lanes (multiples of 16)
            hi = min(64, (hi + 15) & ~15)
        if active == 0:
            if t > later:
                break
            continue
        for c in range(G):
            if active & gmask[c]:
                last[c] = t
        ml = hi - lo
        slo = np.uint64(lo)
        if sparse:
            for b in range(4):
                lwords[b] = 0
            a = active
            while a:
                j, bit = lowest_lane(a)
                a ^= bit
                sec = pr.sense_light(xs[j], ys[j], cs[j], sn[j], P, tr.sector_offset, trial[j], t)
                for b in range(4):
                    if (cv[b] >> np.uint64(sec)) & one:
                        lwords[b] |= bit
        else:
            pr.lane_sectors(xs[lo:], ys[lo:], cs[lo:], sn[lo:], ml, P, secs[lo:])
            if P.noisy:
                for j in range(lo, hi):
                    secs[j] = pr.sense(secs[j], tr.sector_offset[trial[j], t - 1])
            pr.light_words(secs[lo:], ml, cv, lwords)
            for b in range(4):
                lwords[b] <<= slo
        keep = ~active
        words[W.sound] = (words[W.sound] & keep) | (_spread(St.sound[t], s, G) & active)
        for b in range(4):
            words[W.light[b]] = (words[W.light[b]] & keep) | (lwords[b] & active)
        if vec:  # (the choices written out here, not in a helper: see sim._kernels.primitives.update3)
            pr.update3v(words, pv)
        elif k3:
            pr.update3(words, pk, nf)
        else:
            pr.update(words, new, regs, kdeg, masks, free, buf)
            for i in range(N):
                words[i] = new[i]
        if P.noisy or sparse:
            pr.lane_wheels(words[W.left] >> slo, words[W.right] >> slo, ml, lw[lo:], rw[lo:])
            a = active
            while a:
                j, bit = lowest_lane(a)
                a ^= bit
                vl, vr = pr.wheel_speeds(lw[j], rw[j], P, tr.wheel_factor, trial[j], t)
                before = pr.dist2(xs[j], ys[j], P.light_x, P.light_y)
                xs[j], ys[j], ths[j], cs[j], sn[j] = pr.drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, P)
                sc[j] = pr.score(before, pr.dist2(xs[j], ys[j], P.light_x, P.light_y), par[j])
        else:
            pr.lane_moves(xs[lo:], ys[lo:], ths[lo:], cs[lo:], sn[lo:], words[W.left] >> slo, words[W.right] >> slo, ml, P, par[lo:],
                          sc[lo:])
        sw = (pr.lane_word(sc[lo:], ml) << slo) & active
        zeros = active & ~sw
        tally(dcnt[lo:], lz[lo:], cf[lo:], sc[lo:], _spread(St.score[t], s, G) >> slo, active >> slo, zeros >> slo, ml)
        for c in range(G):
            simulated[c] += pr.popcount(active & gmask[c])
        if use_bound:
            for c in range(G):  # checked, as in a pass of its own, only at a step where the candidate had active lanes
                if last[c] == t and (alive & gmask[c]):
                    est[c] += pr.popcount(zeros & gmask[c]) * cmax
                    if est[c] > slack[c]:
                        bnd = bound_of(lb[c], lz, c * s, n)
                        if bnd > bound_total[c]:
                            rejected[c] = True
                            alive &= ~gmask[c]
                            active &= ~gmask[c]
                            for jj in range(n):
                                sums[c, jj, St.phase[t, jj]] += dcnt[c * s + jj]
                                dcnt[c * s + jj] = 0
                            later = 0
                            for cc in range(G):
                                if alive & gmask[cc]:
                                    later = max(later, last_read[cc])
                        else:
                            slack[c] = bound_total[c] - bnd
                            est[c] = 0.0
    for c in range(G):
        if affected[c] != 0 and not rejected[c]:
            for jj in range(n):
                sums[c, jj, St.phase[tnow, jj]] += dcnt[c * s + jj]
    return sums, affected, rejected, simulated, first, last


def resimulate_many(
    kn: KernelNetwork, batch: TrialBatch, stored: StoredTrajectories, cands: np.ndarray, masks: np.ndarray,
    bounds: np.ndarray | None = None,
) -> list[Resimulation]:
    """:func:`sim.incremental.resimulate.resimulate` of each candidate ``cands[c] = (node, row)`` (each a one-entry
    change of ``kn``, the network of ``stored``, whose ``masks`` are unchanged), all in one pass; at most
    :func:`max_candidates` of them.  ``bounds[c]`` is candidate c's bound (None: none).

    The results are those of :func:`sim.incremental.resimulate.resimulate` called on each alone with
    ``keep=False`` (tests check it): no changed steps are kept, and an accepted candidate is re-simulated alone
    before its :func:`sim.incremental.resimulate.commit`.
    """
    cands = np.ascontiguousarray(cands, dtype=np.int64).reshape(-1, 2)
    G = cands.shape[0]
    if not 1 <= G <= max_candidates(batch.n):
        raise ParameterError(f"One pass holds 1 to {max_candidates(batch.n)} candidates of {batch.n} trials; got {G}.")
    if stored.flipw is not None or stored.draws is not None:
        raise ParameterError("Several candidates in one pass need the deterministic synchronous update; the batch of these stored "
                             "trajectories has update draws.")
    is_input, wiring, trials, physics = stored.records
    bt = np.zeros(G) if bounds is None else (np.asarray(bounds, dtype=np.float64) + BOUND_MARGIN) * batch.n
    key = (id(kn.regs), id(kn.k), id(kn.free), id(masks))
    if stored.entry_many is None or stored.entry_many[0] != key:  # as resimulate: the records built and dispatched once
        rec = (pr.Net(kn.regs, kn.k, masks, kn.free), is_input, wiring, trials, physics, stored_arrays(stored))
        stored.entry_many = (key, rec, entry_point(_resim_many, (cands, *rec, bounds is not None, bt)))
    _, rec, fn = stored.entry_many
    sums, affected, rejected, simulated, first, last = interruptible(fn, cands, *rec, bounds is not None, bt)
    return [Resimulation(sums[c], int(affected[c]), bool(rejected[c]), int(simulated[c]),
                         int(first[c]) if affected[c] else 0, int(last[c]) if affected[c] else 0, False)
            for c in range(G)]
