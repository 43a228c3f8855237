"""The paper's former per-task kernel, frozen: the baseline of the composed kernel's bench row.

Before the tasks were composed from their parts, the paper's task had a compiled kernel of its own; this is its
loop as it was, kept so that ``bnrobot bench`` can time the one composed kernel (:mod:`sim._kernels.composed`,
which :mod:`sim.kernel` now calls) against it in the same process; it calls the same compiled primitives
(:mod:`sim._kernels.primitives`), so the row compares the two loops.  Nothing else uses it; a test checks that the
two give the same sums and errors.
"""

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np

from sim._kernels import primitives as pr
from sim._kernels.kernel_types import BOUND_MARGIN, Evaluation, Options, entry_point, errors_of
from sim._kernels.primitives import FULL
from sim._kernels.update_kernel import scheme_update

__all__ = ["former_evaluator", "former_evaluate"]

Record = namedtuple("Record", ["on", "states", "pose", "sector", "sound", "left", "right", "score", "final", "readw"])


@numba.njit(cache=True, nogil=True)
def _run(net, W, tr, P, D, rec, opt, T, noisy):  # pragma: no cover - compiled
    # noisy: None for a noiseless world (numba then compiles a specialisation without the noise code: 2.5 % of a
    # step, measured), else True; P.noisy says the same (_noise_flag)
    regs, kdeg, tabs, free = net
    sel = opt.sel
    n = sel.size
    N = kdeg.size
    K = regs.shape[1]
    sums = np.zeros((tr.x.size, tr.coef.shape[1]), dtype=np.int64)
    acc = np.zeros(tabs.shape, dtype=np.uint64)
    masks = pr.table_masks(tabs)
    k3 = pr.all_k3(kdeg, free)
    pv = pr.pack3v(regs, masks, free, N) if k3 else np.zeros((0, 8), dtype=np.uint64)  # (empty: update3)
    vec = pv.shape[0] > 0
    pk = pr.pack3(regs, masks, free) if k3 and not vec else np.zeros((0, 12), dtype=np.uint64)  # (update3's rows)
    nf = np.zeros(free.size, dtype=np.uint64)
    buf = np.zeros(1 << K, dtype=np.uint64)
    mt = np.zeros(1 << K, dtype=np.uint64)
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    pm = np.zeros(N, dtype=np.uint64)  # scratch of the update schemes (sim._kernels.update_kernel)
    lwords = np.zeros(4, dtype=np.uint64)
    cv = pr.code_values(W.code)
    # the lanes' state, structure of arrays
    xs = np.zeros(64)
    ys = np.zeros(64)
    ths = np.zeros(64)
    cs = np.zeros(64)
    sn = np.zeros(64)
    ph = np.zeros(64, dtype=np.int64)
    par = np.zeros(64, dtype=np.uint8)
    cnt = np.zeros(64, dtype=np.int64)  # scores of the lane's current phase not yet added to sums
    cf = np.zeros(64)  # coef of the lane's current phase
    secs = np.zeros(64, dtype=np.int64)
    lw = np.zeros(64, dtype=np.uint8)
    rw = np.zeros(64, dtype=np.uint8)
    sc = np.zeros(64, dtype=np.bool_)
    one = np.uint64(1)
    evw = np.zeros(T + 2, dtype=np.uint64)  # the lanes with an event at each step (pr.event_words)
    lb = opt.lb_start
    simulated = 0
    for c0 in range(0, n, 64):
        m = min(64, n - c0)
        valid = FULL if m == 64 else (one << np.uint64(m)) - one
        for i in range(N):
            w = np.uint64(0)
            for j in range(m):
                if tr.state0[sel[c0 + j], i]:
                    w |= one << np.uint64(j)
            words[i] = w
        for j in range(m):
            g = sel[c0 + j]
            xs[j] = tr.x[g]
            ys[j] = tr.y[g]
            ths[j] = tr.heading[g]
            cs[j], sn[j] = pr.heading(ths[j])
            ph[j] = 0
            par[j] = 0
            cnt[j] = 0
            cf[j] = tr.coef[g, 0]
        if opt.track:
            acc[:, :] = 0
        pr.event_words(tr, sel, c0, m, T, evw)
        for t in range(1, T + 1):
            # 0. the lanes perturbed, hearing the clap or changing phase at this step (pr.event_words), one at a time:
            # a scan of every lane at each of the ~80 steps where any had an event was a quarter of a 1000-step call
            snd = np.uint64(0)
            ew = evw[t]
            while ew != 0:
                low = ew & (~ew + one)
                ew ^= low
                j = pr.popcount(low - one)
                g = sel[c0 + j]
                if tr.perturb_step[g] == t:
                    ths[j] = pr.turn(ths[j], tr.perturb_angle[g])
                    cs[j], sn[j] = pr.heading(ths[j])
                p, clap = pr.advance_phase(ph[j], tr.claps, g, tr.n_claps[g], t)
                if p != ph[j]:
                    sums[g, ph[j]] += cnt[j]
                    cnt[j] = 0
                    ph[j] = p
                    par[j] = p & 1
                    cf[j] = tr.coef[g, p]
                if clap:
                    snd |= low
            # 1. sensors at the current pose (after this step's perturbation) -> clamp the inputs
            pr.lane_sectors(xs, ys, cs, sn, m, P, secs)
            if noisy is not None:
                for j in range(m):
                    secs[j] = pr.sense(secs[j], tr.sector_offset[sel[c0 + j], t - 1])
            pr.light_words(secs, m, cv, lwords)
            words[W.sound] = snd
            for b in range(4):
                words[W.light[b]] = lwords[b]
            if rec.on:
                for j in range(m):
                    g = sel[c0 + j]
                    rec.pose[g, t - 1, 0] = xs[j]
                    rec.pose[g, t - 1, 1] = ys[j]
                    rec.pose[g, t - 1, 2] = ths[j]
                    rec.pose[g, t - 1, 3] = cs[j]
                    rec.pose[g, t - 1, 4] = sn[j]
                    rec.sector[g, t - 1] = secs[j]
                    rec.sound[g, t - 1] = (snd >> np.uint64(j)) & one
            # 2. the update of the free nodes from the clamped state: synchronous (the paper), or the scheme's
            if D is None:  # (numba prunes the branch not taken: one specialisation for None, one for a Draws record)
                if opt.track:  # (the entries read by the state before the update)
                    pr.track_reads(words, regs, kdeg, free, valid, mt, acc)
                if vec:  # (the choices written out here, not in a helper: see sim._kernels.primitives.update3)
                    pr.update3v(words, pv)
                elif k3:
                    pr.update3(words, pk, nf)
                else:
                    pr.update(words, new, regs, kdeg, masks, free, buf)
                    for i in range(N):
                        words[i] = new[i]
            else:
                # the reads go to this step's row of rec.readw when it is recorded (sim.incremental's stored trajectories)
                into = rec.readw[t] if rec.readw.shape[0] > 0 else acc
                scheme_update(words, new, net, masks, buf, mt, pm, into, opt.track, D, sel, c0, m, valid, t)
            # 3. outputs of the new state drive the wheels; 4. move and score
            if noisy is not None:
                pr.lane_wheels(words[W.left], words[W.right], m, lw, rw)
                for j in range(m):
                    g = sel[c0 + j]
                    vl, vr = pr.wheel_speeds(lw[j], rw[j], P, tr.wheel_factor, g, t)
                    before = pr.dist2(xs[j], ys[j], P.light_x, P.light_y)
                    xs[j], ys[j], ths[j], cs[j], sn[j] = pr.drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, P)
                    sc[j] = pr.score(before, pr.dist2(xs[j], ys[j], P.light_x, P.light_y), ph[j])
            else:
                if rec.on:
                    pr.lane_wheels(words[W.left], words[W.right], m, lw, rw)
                pr.lane_moves(xs, ys, ths, cs, sn, words[W.left], words[W.right], m, P, par, sc)
            for j in range(pr.lanes(m)):  # (lanes >= m count too, harmlessly: a SIMD loop)
                cnt[j] += sc[j]
            if opt.use_bound:
                for j in range(m):
                    if not sc[j]:
                        lb += cf[j]
            if rec.on:
                for j in range(m):
                    g = sel[c0 + j]
                    sh = np.uint64(j)
                    rec.left[g, t - 1] = lw[j]
                    rec.right[g, t - 1] = rw[j]
                    rec.score[g, t - 1] = sc[j]
                    for i in range(N):
                        rec.states[g, t - 1, i] = (words[i] >> sh) & one
            simulated += m
            if opt.use_bound and lb > opt.bound_total:
                for j in range(m):
                    sums[sel[c0 + j], ph[j]] += cnt[j]
                return sums, simulated, True, np.empty(0)
        for j in range(m):
            sums[sel[c0 + j], ph[j]] += cnt[j]
        if opt.track:
            pr.flush_reads(acc, kdeg, free, sel, c0, m, opt.reads)
        if rec.on:
            pr.record_final(rec.final, sel, c0, m, xs, ys, ths, cs, sn)
    # the errors (sim.scoring.errors_from_sums bit for bit: errors_of), here rather than in a call of their own from Python
    errors = pr.errors_of_sums(sums, tr.coef) if tr.coef.shape[1] < 8 else np.empty(0)
    return sums, simulated, False, errors


_E3 = np.zeros((0, 0, 0), dtype=np.uint8)
_E2 = np.zeros((0, 0), dtype=np.uint8)
_NO_RECORD = Record(False, _E3, np.zeros((0, 0, 0)), _E2, _E2, _E2, _E2, _E2, np.zeros((0, 5)), np.zeros((0, 0, 0), dtype=np.uint64))
_NO_READS = np.zeros((0, 0, 0), dtype=np.bool_)


def former_evaluator(kn, batch, coupling, world):
    """A call of no arguments giving ``(sums, errors)`` of every trial of a synchronous ``batch`` under ``kn`` (the former
    kernel's whole-batch evaluation, its compiled entry and arguments found once, as its own cache kept them)."""
    P, W = pr.physics(world), pr.wiring(coupling)
    opt = Options(np.arange(batch.n, dtype=np.int64), False, _NO_READS, False, 0.0, 0.0)
    args = (pr.net_arrays(kn), W, pr.trial_arrays(batch), P, None, _NO_RECORD, opt, batch.steps, True if P.noisy else None)
    entry = entry_point(_run, args)

    def call():
        sums, _, _, errors = entry(*args)
        return sums, errors

    return call


def former_evaluate(kn, batch, coupling, world, *, track_reads=False, bound=None, trials=None, known_lb=0.0):
    """:func:`sim.kernel.evaluate` as the former kernel ran it (a synchronous batch): read tracking, early rejection and
    trial subsets, the records built per call (its per-call Python was a few microseconds less than this; see
    docs/performance.md)."""
    P, W = pr.physics(world), pr.wiring(coupling)
    n = batch.n
    reads = np.zeros((n, *kn.tables.shape), dtype=np.bool_) if track_reads else _NO_READS
    sel = np.arange(n, dtype=np.int64) if trials is None else np.ascontiguousarray(trials, dtype=np.int64)
    opt = Options(sel, track_reads, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n)
    sums, simulated, rejected, errors = _run(pr.net_arrays(kn), W, pr.trial_arrays(batch), P, None, _NO_RECORD, opt, batch.steps,
                                             True if P.noisy else None)
    if rejected or trials is not None:
        errors = None
    elif errors.size != n:
        errors = errors_of(sums, batch.coef)
    return Evaluation(errors, sums, reads if track_reads else None, bool(rejected), int(simulated))
