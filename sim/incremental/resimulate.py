"""One candidate's exact re-simulation from the stored trajectories, and its commit.

A network that differs from the current one in one truth-table entry ``(node, row)`` behaves exactly like the
current one in a trial until the first step at which it reads that entry; once its trajectory comes back to the
stored one (the same state of the relevant nodes and a bit-identical pose at the start of a step), it again behaves
like the current one until the next step at which the stored trajectory reads the entry.

:func:`resimulate` runs the trials in lock-step, each *lane* (trial) active from the block of a read of the changed
entry until it merges back at a block's first step (:data:`sim.incremental.lanes.BLOCK`), and adds the stored scores
for every other step.  The lower bound of the mean error used for early rejection is that of
:func:`sim.kernel.evaluate`: the weighted count of zero scores so far (stored for inactive steps, simulated for
active ones).  The phase score sums it returns are exactly those of a full simulation (tests check it against
:func:`sim.kernel.evaluate`).  :func:`commit` copies an accepted candidate's changed steps into the stored
trajectories.

Every step computes the physics of all lanes with the SIMD lane loops of :mod:`sim._kernels.primitives` (the
lanes not active are computed and ignored: cheaper than picking them out), updates only the nodes that reach an
output, and counts the lanes' score changes and zeros in word counters (:func:`sim.incremental.lanes.count_step`);
per lane it handles only the merge, the pose of a lane that joins and a phase change.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from logs.errors import ParameterError
from sim._kernels import primitives as pr
from sim._kernels.primitives import FULL as _FULL
from sim._kernels.update_kernel import scheme_update
from sim.coupling import Coupling
from sim.incremental.lanes import (BLOCK, SPARSE, bound_of, checkpoint, count_step, flush_counts, flush_lane, join_poses, largest_coef,
                                  lowest_lane, next_read)
from sim.incremental.stored import EMPTY_READS, EMPTY_STEPS, StoredTrajectories, read_schedule, score_cum, stored_arrays, zero_cum
from sim.kernel import BOUND_MARGIN, KernelNetwork, entry_point, interruptible
from sim.trials import TrialBatch
from sim.world import WorldConfig

__all__ = ["Resimulation", "new_scratch", "resimulate", "commit"]

_Scratch = namedtuple("_Scratch", ["words", "pose", "score", "active", "readw", "steps"])
"""The scratch arrays of :func:`new_scratch` as one record for the compiled pass."""


@dataclass
class Resimulation:
    """Outcome of :func:`resimulate` (the scratch arrays hold the changed steps until :func:`commit`)."""

    sums: np.ndarray  # (n, P) int64, the candidate's phase score sums
    affected: int  # mask of the trials that read the entry
    rejected: bool
    steps_simulated: int
    first: int  # first and last step with an active lane (0 when none)
    last: int
    kept: bool = True  # the changed steps are in the scratch arrays (resimulate(keep=True)): commit can use them


def new_scratch(stored: StoredTrajectories) -> tuple[np.ndarray, ...]:
    """Scratch arrays for :func:`resimulate` (and :mod:`sim.incremental.composed`'s pass): (words, pose, score, active
    mask per step, reads per step or empty, per-step scores of a composed task or empty)."""
    return (np.zeros_like(stored.words), np.zeros_like(stored.pose), np.zeros_like(stored.score),
            np.zeros(stored.words.shape[0], dtype=np.uint64),
            EMPTY_READS if stored.readw is None else np.zeros_like(stored.readw),
            EMPTY_STEPS if stored.steps is None else np.zeros_like(stored.steps))


@numba.njit(cache=True, nogil=True, inline="always")
def _keep_poses(pose, q, lanes, xs, ys, ths, cs, sn):  # pragma: no cover - compiled
    """``pose[q, :, j]`` = the pose of lane j for the lanes set in ``lanes`` (a pass that keeps its changed steps)."""
    while lanes:
        j, bit = lowest_lane(lanes)
        lanes ^= bit
        pose[q, 0, j] = xs[j]
        pose[q, 1, j] = ys[j]
        pose[q, 2, j] = ths[j]
        pose[q, 3, j] = cs[j]
        pose[q, 4, j] = sn[j]


@numba.njit(cache=True, nogil=True)
def _resim(node, row, net, is_input, W, tr, P, FW, D, tabs, St, S, use_bound, bound_total, keep):  # pragma: no cover - compiled
    regs, kdeg, masks, free = net
    n = St.sums.shape[0]
    T = St.words.shape[0] - 1
    N = kdeg.size
    one = np.uint64(1)
    valid = _FULL if n == 64 else (one << np.uint64(n)) - one
    # 1. lanes reading (node, row) at each step of the stored trajectories, and in each block
    reads = np.zeros(T + 1, dtype=np.uint64)
    breads = np.zeros((T - 1) // BLOCK + 1, dtype=np.uint64)
    frontier = np.full(n, T, dtype=np.int64)  # steps up to which each lane's candidate zeros are known
    affected, first_read, last_read = read_schedule(St, regs, is_input, node, row, kdeg[node], valid, D is None, reads, breads,
                                                    frontier)
    sums = St.sums.copy()
    if affected == 0:
        return sums, affected, False, 0, 0, 0
    first = checkpoint(first_read, T)
    # 2. lock-step re-simulation of the active lanes (the physics of all lanes in SIMD loops)
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    buf = np.zeros(masks.shape[1], dtype=np.uint64)
    # only the nodes that reach an output are updated: the others change no score, and their stored states may lag
    # (sim.incremental.stored.relevant_nodes); a quarter fewer updates in a paper network with 4 of its 15 free nodes cut off
    upd = St.relevant
    k3 = pr.all_k3(kdeg, free)
    pk = pr.pack3(regs, masks, upd) if k3 else np.zeros((0, 12), dtype=np.uint64)
    pv = pr.pack3v(regs, masks, upd, N) if k3 and upd.size > 0 else np.zeros((0, 8), dtype=np.uint64)  # (empty: update3)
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
    nib = pr.code_nibbles(W.code)
    L = pr.lanes(n)
    # the other update schemes (sim._kernels.update_kernel.scheme_update on the active lanes, reads tracked per step)
    pm = np.zeros(N, dtype=np.uint64)
    mt = np.zeros(masks.shape[1], dtype=np.uint64)
    sel = np.arange(n)
    active = np.uint64(0)
    # lower bound of the sum of the candidate's errors: its zeros up to each lane's frontier (+ the lanes' lz)
    lb = 0.0
    for j in range(n):
        lb += St.zcum[frontier[j], j]
    if use_bound and lb > bound_total:
        return sums, affected, True, 0, first, 0
    dcnt = np.zeros(64, dtype=np.int64)
    lz = np.zeros(64)
    C = np.zeros(12, dtype=np.uint64)  # the counts since the last block's first step (sim.incremental.lanes.count_step)
    cf = np.zeros(64)
    for j in range(n):
        cf[j] = tr.coef[j, St.phase[first, j]]
        par[j] = St.phase[first, j] & 1
    cmax = largest_coef(tr.coef)
    slack = bound_total - lb
    est = 0.0
    simulated = 0
    last_active = 0
    tnow = first
    sparse = True
    for t in range(first, T + 1):
        tnow = t
        pcw = St.pchange[t]  # the lanes' phase changes: their score changes into the sums, their new coefficient
        while pcw:
            j, bit = lowest_lane(pcw)
            pcw ^= bit
            flush_lane(dcnt, lz, cf, C, j, bit)
            sums[j, St.phase[t - 1, j]] += dcnt[j]
            dcnt[j] = 0
            cf[j] = tr.coef[j, St.phase[t, j]]
            par[j] = St.phase[t, j] & 1
        if active != 0:  # this step's perturbations
            pt = St.perturbed[t] & active
            while pt:
                j, bit = lowest_lane(pt)
                pt ^= bit
                ths[j] = pr.turn(ths[j], tr.perturb_angle[j])
                cs[j], sn[j] = pr.heading(ths[j])
        check = (t - 1) % BLOCK == 0
        if check:  # a block's first step: merges (lanes back on the stored trajectory that do not read the entry in the block), joins
            q = (t - 1) // BLOCK
            flush_counts(dcnt, lz, cf, C, L)  # (the counters hold at most a block's steps)
            C[:] = 0
            if active != 0:
                diff = np.uint64(0)  # (the relevant nodes alone decide: relevant_nodes)
                for fi in range(St.relevant.size):
                    i = St.relevant[fi]
                    diff |= words[i] ^ St.words[t - 1, i]
                same = np.uint64(0)
                cand = active & ~diff & ~breads[q]  # only these lanes' poses can make a merge
                if cand == 0:
                    pass
                elif pr.popcount(active) <= SPARSE:
                    a = cand
                    while a:
                        j, bit = lowest_lane(a)
                        a ^= bit
                        if (xs[j] == St.pose[q, 0, j] and ys[j] == St.pose[q, 1, j] and ths[j] == St.pose[q, 2, j]
                                and cs[j] == St.pose[q, 3, j] and sn[j] == St.pose[q, 4, j]):
                            same |= bit
                else:
                    for j in range(L):
                        eq = ((xs[j] == St.pose[q, 0, j]) & (ys[j] == St.pose[q, 1, j]) & (ths[j] == St.pose[q, 2, j])
                              & (cs[j] == St.pose[q, 3, j]) & (sn[j] == St.pose[q, 4, j]))
                        same |= np.uint64(eq) << np.uint64(j)
                merged = cand & same
                while merged:
                    j, bit = lowest_lane(merged)
                    merged ^= bit
                    active &= ~bit
                    # merged: on the stored trajectory until the block of its next read of the entry
                    back = checkpoint(next_read(reads, j, t, T), T)
                    lb += St.zcum[back - 1, j] - St.zcum[t - 1, j]
                    est = np.inf  # (the bound is added up at this step's check)
            join = breads[q] & ~active
            if join != 0:
                for i in range(N):
                    words[i] = (words[i] & ~join) | (St.words[t - 1, i] & join)
                join_poses(St.pose, q, join, sel, xs, ys, ths, cs, sn)
                active |= join
            sparse = pr.popcount(active) <= SPARSE  # (the active lanes change only here)
            if keep and active != 0:
                if sparse:
                    _keep_poses(S.pose, q, active, xs, ys, ths, cs, sn)
                else:
                    for j in range(L):
                        S.pose[q, 0, j] = xs[j]
                        S.pose[q, 1, j] = ys[j]
                        S.pose[q, 2, j] = ths[j]
                        S.pose[q, 3, j] = cs[j]
                        S.pose[q, 4, j] = sn[j]
        if active == 0:
            if t > last_read:
                break
            continue
        last_active = t
        S.active[t] = active
        # sensors (few active lanes: lane by lane; else every lane in SIMD loops, the active ones clamped)
        if sparse:
            for b in range(4):
                lwords[b] = 0
            a = active
            while a:
                j, bit = lowest_lane(a)
                a ^= bit
                sec = pr.sense_light(xs[j], ys[j], cs[j], sn[j], P, tr.sector_offset, j, t)
                for b in range(4):
                    if (cv[b] >> np.uint64(sec)) & one:
                        lwords[b] |= bit
        elif P.noisy:
            pr.lane_sectors(xs, ys, cs, sn, n, P, secs)
            for j in range(n):
                secs[j] = pr.sense(secs[j], tr.sector_offset[j, t - 1])
            pr.light_words(secs, n, cv, lwords)
        else:  # (the codes looked up in the sectors' loop: pr.lane_codes)
            pr.lane_codes(xs, ys, cs, sn, n, P, nib, secs)
            pr.code_words(secs, n, lwords)
        keep = ~active
        words[W.sound] = (words[W.sound] & keep) | (St.sound[t] & active)
        for b in range(4):
            words[W.light[b]] = (words[W.light[b]] & keep) | (lwords[b] & active)
        if D is None:  # synchronous update (all lanes; only the active ones matter), then the step's flips (noisy:P)
            if vec:  # (the choices written out here, not in a helper: see sim._kernels.primitives.update3)
                pr.update3v(words, pv)
            elif k3:
                pr.update3(words, pk, nf)
            else:
                pr.update(words, new, regs, kdeg, masks, upd, buf)
                for i in range(N):
                    words[i] = new[i]
            if FW is not None:  # (a specialisation of its own: numba prunes this for None)
                for fi in range(free.size):
                    i = free[fi]
                    words[i] ^= FW[t, i]
            if keep:
                for i in range(N):
                    S.words[t, i] = words[i]
        else:  # the scheme's update of the active lanes, in place, and the entries they read this step (into S.readw[t])
            rt = S.readw[t]
            rt[:, :] = 0
            scheme_update(words, new, pr.Net(regs, kdeg, tabs, free), masks, buf, mt, pm, rt, True, D, sel, 0, n, active, t)
            for i in range(N):
                S.words[t, i] = words[i]
        # move and score
        if P.noisy or sparse:
            pr.lane_wheels(words[W.left], words[W.right], n, lw, rw)
            a = active
            while a:
                j, bit = lowest_lane(a)
                a ^= bit
                vl, vr = pr.wheel_speeds(lw[j], rw[j], P, tr.wheel_factor, j, t)
                before = pr.dist2(xs[j], ys[j], P.light_x, P.light_y)
                xs[j], ys[j], ths[j], cs[j], sn[j] = pr.drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, P)
                sc[j] = pr.score(before, pr.dist2(xs[j], ys[j], P.light_x, P.light_y), par[j])
        else:
            pr.lane_moves(xs, ys, ths, cs, sn, words[W.left], words[W.right], n, P, par, sc)
        sw = pr.lane_word(sc, n) & active
        if keep:
            S.score[t] = sw
        zeros = active & ~sw
        old = St.score[t]
        count_step(C, sw & ~old, zeros & old, zeros)
        simulated += pr.popcount(active)
        if use_bound:
            est += pr.popcount(zeros) * cmax
            if est > slack:
                flush_counts(dcnt, lz, cf, C, L)
                C[:] = 0
                bnd = bound_of(lb, lz, 0, n)
                if bnd > bound_total:
                    for j in range(n):
                        sums[j, St.phase[t, j]] += dcnt[j]
                    return sums, affected, True, simulated, first, last_active
                slack = bound_total - bnd
                est = 0.0
    flush_counts(dcnt, lz, cf, C, L)
    for j in range(n):
        sums[j, St.phase[tnow, j]] += dcnt[j]
    return sums, affected, False, simulated, first, last_active


@numba.njit(cache=True, nogil=True)
def _commit(first, last, S, St):  # pragma: no cover - compiled
    """Copy the active lanes' steps ``first .. last`` of the scratch into the stored trajectories (poses at the blocks' first
    steps); returns the lanes changed."""
    N = St.words.shape[1]
    L = St.pose.shape[2]
    changed = np.uint64(0)
    for t in range(first, last + 1):
        a = S.active[t]
        if a == 0:
            continue
        changed |= a
        for i in range(N):
            St.words[t, i] = (St.words[t, i] & ~a) | (S.words[t, i] & a)
        if St.steps.shape[0] > 0:  # (a composed task's scores, per lane)
            b = a
            while b:
                j, bit = lowest_lane(b)
                b ^= bit
                St.steps[t, j] = S.steps[t, j]
        else:
            St.score[t] = (St.score[t] & ~a) | (S.score[t] & a)
        if S.readw.shape[0] > 0:
            for i in range(N):
                for r in range(S.readw.shape[2]):
                    St.readw[t, i, r] = (St.readw[t, i, r] & ~a) | (S.readw[t, i, r] & a)
        if (t - 1) % BLOCK == 0:
            q = (t - 1) // BLOCK
            if pr.popcount(a) <= SPARSE:
                b = a
                while b:
                    j, bit = lowest_lane(b)
                    b ^= bit
                    for c in range(5):
                        St.pose[q, c, j] = S.pose[q, c, j]
            else:  # (every lane, the active ones selected: SIMD loops; the scratch holds every lane of a dense step)
                for c in range(5):
                    for j in range(L):
                        if (a >> np.uint64(j)) & np.uint64(1):
                            St.pose[q, c, j] = S.pose[q, c, j]
        S.active[t] = 0
    return changed


def resimulate(
    kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, stored: StoredTrajectories,
    node: int, row: int, masks: np.ndarray, scratch: tuple, bound: float | None = None, *, keep: bool = True,
) -> Resimulation:
    """Phase score sums of ``kn`` (whose entry ``(node, row)`` differs from the network of the stored trajectories).

    ``masks`` are ``kn``'s tables as words (:func:`sim.incremental.stored.table_masks`, kept in sync by the caller);
    ``scratch`` comes from :func:`new_scratch`.  With ``bound``, stops (``rejected=True``) as soon as a
    lower bound of the mean error exceeds ``bound`` + :data:`sim.kernel.BOUND_MARGIN`.

    ``keep=False`` leaves the changed states, poses and scores out of the scratch arrays (about a third of
    the time of a re-simulation): for candidates that will most likely be rejected; :func:`commit` then
    needs the candidate re-simulated with ``keep=True`` (the same result, deterministically).
    """
    if keep:  # (the active steps commit reads; without keep nothing reads them)
        scratch[3][:] = 0
    is_input, wiring, trials, physics = stored.records  # those of (coupling, batch, world): record_stored built them
    key = (id(kn.regs), id(kn.k), id(kn.free), id(kn.tables), id(masks), id(scratch[0]))
    if stored.entry is None or stored.entry[0] != key:  # the same records and types on every call with them: build
        rec = (pr.Net(kn.regs, kn.k, masks, kn.free), is_input, wiring, trials, physics, stored.flipw, stored.draws,
               None if stored.draws is None else kn.tables, stored_arrays(stored), _Scratch(*scratch))
        stored.entry = (key, rec, None)  # them and dispatch once
    rec = stored.entry[1]
    args = (int(node), int(row), *rec, bound is not None, 0.0 if bound is None else float((bound + BOUND_MARGIN) * batch.n), bool(keep))
    if stored.entry[2] is None:
        stored.entry = (key, rec, entry_point(_resim, args))
    sums, affected, rejected, simulated, first, last = interruptible(stored.entry[2], *args)
    return Resimulation(sums, int(affected), bool(rejected), int(simulated), int(first), int(last), bool(keep))


def commit(res: Resimulation, stored: StoredTrajectories, scratch: tuple, batch: TrialBatch) -> None:
    """Make the accepted candidate's trajectories the stored ones (copy its changed steps in)."""
    if res.affected and not res.kept:
        raise ParameterError("commit needs the candidate's changed steps: resimulate it with keep=True first.")
    if res.affected:
        key = id(scratch[0])
        if stored.entry_commit is None or stored.entry_commit[0] != key:  # (the records and dispatch once, as for resimulate)
            args = (_Scratch(*scratch), stored_arrays(stored))
            cum, scores = (zero_cum, stored.score) if stored.steps is None else (score_cum, stored.steps)
            stored.entry_commit = (key, args, entry_point(_commit, (res.first, res.last, *args)),
                                   entry_point(cum, (scores, stored.phase, stored.pchange, batch.coef, stored.zcum, res.first)))
        _, args, commit_entry, cum_entry = stored.entry_commit
        commit_entry(int(res.first), int(res.last), *args)
        cum_entry(stored.score if stored.steps is None else stored.steps, stored.phase, stored.pchange, batch.coef, stored.zcum,
                  int(res.first))
    stored.sums[...] = res.sums
