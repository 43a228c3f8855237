"""The compiled kernel of the non-default update schemes (asynchronous, noisy): one trial at a time.

The bit-sliced kernel of :mod:`sim.kernel` updates 64 trials in lock-step with word-wide operations,
which needs every trial to update the same nodes in the same way.  Under the schemes of
:mod:`sim.update` each trial has its own random order, picks and flips, so this kernel runs the
trials one after the other with the state as one byte per node.  The sensors, the kinematics and the
score are the compiled primitives of :mod:`sim.primitives` that every kernel shares, and the update follows
:func:`sim.update.scheme_step` operation for operation, so the result equals the reference runner
bit for bit (tests check it, and that the synchronous mode equals the bit-sliced kernel).

:func:`sim.kernel.simulate` and :func:`sim.kernel.evaluate` dispatch here when their batch carries
update draws (``TrialBatch.draws``, made by :func:`sim.trials.batch_of` with ``update=``).  It
supports what :func:`sim.kernel.evaluate` does: read tracking (exact for the shortcut "a flip of an
entry no trial read changes nothing": the draws do not depend on the network), early rejection on
a lower bound of the mean error, and a subset of trials.
"""

from __future__ import annotations

import numba
import numpy as np

from logs.errors import ParameterError
from sim.coupling import Coupling
from collections import namedtuple

from sim import primitives as pr
from sim.kernel import BOUND_MARGIN, Evaluation, KernelNetwork, Options, Record, interruptible
from sim.scoring import errors_from_sums
from sim.trace import Trace
from sim.trials import TrialBatch
from sim.update import MODES
from sim.world import WorldConfig

__all__ = ["simulate_batch", "evaluate_batch"]


@numba.njit(cache=True, nogil=True, inline="always")
def _row(state, regs, k, i):  # pragma: no cover - compiled
    """Truth-table row of node i in ``state`` (first regulator = most significant bit)."""
    if k == 3:  # the paper's K, unrolled
        return (state[regs[i, 0]] << 2) | (state[regs[i, 1]] << 1) | state[regs[i, 2]]
    r = 0
    for jj in range(k):
        r = (r << 1) | state[regs[i, jj]]
    return r


Draws = namedtuple("Draws", ["mode", "order", "picks", "flips", "flip_on"])
Draws.__doc__ = """The update scheme's draws as the kernel reads them (``mode``: index in :data:`sim.update.MODES`)."""


@numba.njit(cache=True, nogil=True)
def _run_scheme(net, W, tr, P, D, rec, opt, T):  # pragma: no cover - compiled
    regs, kdeg, tabs, free = net
    sel = opt.sel
    N = kdeg.size
    F = free.size
    sums = np.zeros((tr.x.size, tr.coef.shape[1]), dtype=np.int64)
    state = np.zeros(N, dtype=np.int64)
    new = np.zeros(N, dtype=np.int64)
    isfree = np.zeros(N, dtype=np.bool_)
    for fi in range(F):
        isfree[free[fi]] = True
    M = D.picks.shape[2]
    lb = opt.lb_start
    simulated = 0
    for jj in range(sel.size):
        g = sel[jj]
        for i in range(N):
            state[i] = tr.state0[g, i]
        x = tr.x[g]
        y = tr.y[g]
        th = tr.heading[g]
        c, s = pr.heading(th)
        ph = 0
        for t in range(1, T + 1):
            # 1. sensors at the current pose (after this step's perturbation) -> clamp the inputs
            if tr.perturb_step[g] == t:
                th = pr.turn(th, tr.perturb_angle[g])
                c, s = pr.heading(th)
            ph, snd = pr.advance_phase(ph, tr.claps, g, tr.n_claps[g], t)
            sec = pr.sense_light(x, y, c, s, P, tr.sector_offset, g, t)
            state[W.sound] = 1 if snd else 0
            for b in range(4):
                state[W.light[b]] = W.code[sec, b]
            if rec.on:
                rec.pose[g, t - 1, 0] = x
                rec.pose[g, t - 1, 1] = y
                rec.pose[g, t - 1, 2] = th
                rec.sector[g, t - 1] = sec
                rec.sound[g, t - 1] = 1 if snd else 0
            # 2. the update of the scheme
            if D.mode == 0:  # synchronous: every free node from the clamped state
                for fi in range(F):
                    i = free[fi]
                    r = _row(state, regs, kdeg[i], i)
                    v = tabs[i, r]
                    if D.flip_on:
                        v ^= D.flips[g, t - 1, i]
                    new[i] = v
                    if opt.track:
                        opt.reads[g, i, r] = True
                for fi in range(F):
                    i = free[fi]
                    state[i] = new[i]
            elif D.mode == 1:  # random order: every free node once, in this step's permutation
                for p in range(N):
                    i = D.order[g, t - 1, p]
                    if not isfree[i]:
                        continue
                    r = _row(state, regs, kdeg[i], i)
                    v = tabs[i, r]
                    if D.flip_on:
                        v ^= D.flips[g, t - 1, i]
                    state[i] = v
                    if opt.track:
                        opt.reads[g, i, r] = True
            elif F > 0:  # random node / count: M picks of a free node, one after the other
                for slot in range(M):
                    i = free[(np.uint64(D.picks[g, t - 1, slot]) * np.uint64(F)) >> np.uint64(32)]
                    r = _row(state, regs, kdeg[i], i)
                    v = tabs[i, r]
                    if D.flip_on:
                        v ^= D.flips[g, t - 1, slot]
                    state[i] = v
                    if opt.track:
                        opt.reads[g, i, r] = True
            # 3. outputs of the new state drive the wheels; 4. move and score
            lft = state[W.left]
            rgt = state[W.right]
            vl, vr = pr.wheel_speeds(lft, rgt, P, tr.wheel_factor, g, t)
            before = pr.dist2(x, y, P.light_x, P.light_y)
            x, y, th, c, s = pr.drive(x, y, th, c, s, vl, vr, P)
            sc = pr.score(before, pr.dist2(x, y, P.light_x, P.light_y), ph)
            if sc:
                sums[g, ph] += 1
            else:
                lb += tr.coef[g, ph]
            if rec.on:
                rec.left[g, t - 1] = lft
                rec.right[g, t - 1] = rgt
                rec.score[g, t - 1] = 1 if sc else 0
                for i in range(N):
                    rec.states[g, t - 1, i] = state[i]
            simulated += 1
            if opt.use_bound and lb > opt.bound_total:
                return sums, simulated, True
        if rec.on:
            rec.final[g, 0] = x
            rec.final[g, 1] = y
            rec.final[g, 2] = th
    return sums, simulated, False


def _call(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, *,
          record: bool, track: bool, bound: float | None, trials=None, known_lb: float = 0.0):
    d = batch.draws
    n, T, N = batch.n, batch.steps, kn.n
    if d.order.size and d.order.shape[2] != N or d.flips.size and d.scheme.per_node and d.flips.shape[2] != N:
        raise ParameterError(f"The batch's update draws are for {d.order.shape[2] or d.flips.shape[2]} nodes; the network has {N}.")
    shape = (n, T) if record else (0, 0)
    r_states = np.zeros((n, T, N) if record else (0, 0, 0), dtype=np.uint8)
    r_pose = np.zeros((n, T, 3) if record else (0, 0, 0))
    r_sector, r_sound, r_left, r_right, r_score = (np.zeros(shape, dtype=np.uint8) for _ in range(5))
    r_final = np.zeros((n, 3) if record else (0, 3))
    reads = np.zeros((n, *kn.tables.shape) if track else (0, 0, 0), dtype=np.bool_)
    sel = np.arange(n, dtype=np.int64) if trials is None else np.asarray(trials, dtype=np.int64)
    picks = d.picks if d.picks.size else np.zeros((n, 0, 0), dtype=np.uint32)
    sums, simulated, rejected = interruptible(
        _run_scheme, pr.net_arrays(kn), pr.wiring(coupling), pr.trial_arrays(batch), pr.physics(world),
        Draws(MODES.index(d.scheme.mode), d.order, picks, d.flips, d.scheme.flip > 0.0),
        Record(record, r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final),
        Options(sel, track, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n), T,
    )
    return sums, simulated, rejected, reads, (r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final)


def simulate_batch(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig) -> Trace:
    """Record every step of ``batch`` (which carries update draws) under ``kn``."""
    sums, _, _, _, rec = _call(kn, batch, coupling, world, record=True, track=False, bound=None)
    return Trace(*rec[:7], rec[7], errors_from_sums(sums, batch.coef))


def evaluate_batch(kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, *,
                   track_reads: bool = False, bound: float | None = None, trials=None, known_lb: float = 0.0) -> Evaluation:
    """As :func:`sim.kernel.evaluate`, for a batch that carries update draws."""
    sums, simulated, rejected, reads, _ = _call(kn, batch, coupling, world, record=False, track=track_reads,
                                                bound=bound, trials=trials, known_lb=known_lb)
    errors = None if (rejected or trials is not None) else errors_from_sums(sums, batch.coef)
    return Evaluation(errors, sums, reads if track_reads else None, bool(rejected), int(simulated))
