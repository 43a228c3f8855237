"""The compiled kernel of the non-default update schemes (asynchronous, noisy): one trial at a time.

The bit-sliced kernel of :mod:`sim.kernel` updates 64 trials in lock-step with word-wide operations,
which needs every trial to update the same nodes in the same way.  Under the schemes of
:mod:`sim.update` each trial has its own random order, picks and flips, so this kernel runs the
trials one after the other with the state as one byte per node.  The sensors, the kinematics and the
score are the physics functions of :mod:`sim.world` compiled exactly as :mod:`sim.kernel` compiles
them (the same ``_drive``, ``_sector``, ... objects), and the update follows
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
from sim.kernel import BOUND_MARGIN, Evaluation, KernelNetwork, _dist2, _drive, _heading, _sector, _sense, _turn, interruptible, pivot_table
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


@numba.njit(cache=True, nogil=True)
def _run_scheme(
    regs, kdeg, tabs, free, sound_node, light_nodes, code, left_node, right_node,
    x0, y0, th0, state0, claps, nclaps, pstep, pangle, coef, soff, wfac, noisy,
    T, speed, dt, L, lo, hi, lx, ly, pivots,
    mode, order, picks, flips, flip_on,
    record, r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final,
    sel, track, reads, use_bound, lb_start, bound_total,
):  # pragma: no cover - compiled
    N = kdeg.size
    P = coef.shape[1]
    F = free.size
    sums = np.zeros((x0.size, P), dtype=np.int64)
    state = np.zeros(N, dtype=np.int64)
    new = np.zeros(N, dtype=np.int64)
    isfree = np.zeros(N, dtype=np.bool_)
    for fi in range(F):
        isfree[free[fi]] = True
    M = picks.shape[2]
    lb = lb_start
    simulated = 0
    for jj in range(sel.size):
        g = sel[jj]
        for i in range(N):
            state[i] = state0[g, i]
        x = x0[g]
        y = y0[g]
        th = th0[g]
        c, s = _heading(th)
        ph = 0
        for t in range(1, T + 1):
            # 1. sensors at the current pose (after this step's perturbation) -> clamp the inputs
            if pstep[g] == t:
                th = _turn(th, pangle[g])
                c, s = _heading(th)
            while ph < nclaps[g] and claps[g, ph] < t:
                ph += 1
            snd = ph < nclaps[g] and claps[g, ph] == t
            sec = _sector(x, y, c, s, lx, ly)
            if noisy:
                sec = _sense(sec, soff[g, t - 1])
            state[sound_node] = 1 if snd else 0
            for b in range(4):
                state[light_nodes[b]] = code[sec, b]
            if record:
                r_pose[g, t - 1, 0] = x
                r_pose[g, t - 1, 1] = y
                r_pose[g, t - 1, 2] = th
                r_sector[g, t - 1] = sec
                r_sound[g, t - 1] = 1 if snd else 0
            # 2. the update of the scheme
            if mode == 0:  # synchronous: every free node from the clamped state
                for fi in range(F):
                    i = free[fi]
                    r = _row(state, regs, kdeg[i], i)
                    v = tabs[i, r]
                    if flip_on:
                        v ^= flips[g, t - 1, i]
                    new[i] = v
                    if track:
                        reads[g, i, r] = True
                for fi in range(F):
                    i = free[fi]
                    state[i] = new[i]
            elif mode == 1:  # random order: every free node once, in this step's permutation
                for p in range(N):
                    i = order[g, t - 1, p]
                    if not isfree[i]:
                        continue
                    r = _row(state, regs, kdeg[i], i)
                    v = tabs[i, r]
                    if flip_on:
                        v ^= flips[g, t - 1, i]
                    state[i] = v
                    if track:
                        reads[g, i, r] = True
            elif F > 0:  # random node / count: M picks of a free node, one after the other
                for slot in range(M):
                    i = free[(np.uint64(picks[g, t - 1, slot]) * np.uint64(F)) >> np.uint64(32)]
                    r = _row(state, regs, kdeg[i], i)
                    v = tabs[i, r]
                    if flip_on:
                        v ^= flips[g, t - 1, slot]
                    state[i] = v
                    if track:
                        reads[g, i, r] = True
            # 3. outputs of the new state drive the wheels; 4. move and score
            lft = state[left_node]
            rgt = state[right_node]
            vl = 0.0
            vr = 0.0
            if lft:
                vl = speed * wfac[g, t - 1, 0] if noisy else speed
            if rgt:
                vr = speed * wfac[g, t - 1, 1] if noisy else speed
            before = _dist2(x, y, lx, ly)
            x, y, th, c, s = _drive(x, y, th, c, s, vl, vr, dt, L, lo, hi, noisy, pivots)
            after = _dist2(x, y, lx, ly)
            if ph % 2 == 0:
                sc = after < before
            else:
                sc = after > before
            if sc:
                sums[g, ph] += 1
            else:
                lb += coef[g, ph]
            if record:
                r_left[g, t - 1] = lft
                r_right[g, t - 1] = rgt
                r_score[g, t - 1] = 1 if sc else 0
                for i in range(N):
                    r_states[g, t - 1, i] = state[i]
            simulated += 1
            if use_bound and lb > bound_total:
                return sums, simulated, True
        if record:
            r_final[g, 0] = x
            r_final[g, 1] = y
            r_final[g, 2] = th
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
        _run_scheme,
        kn.regs, kn.k, kn.tables, kn.free, coupling.sound, np.array(coupling.light, dtype=np.int64), coupling.code_table,
        coupling.left, coupling.right,
        batch.x, batch.y, batch.heading, batch.state0, batch.claps, batch.n_claps, batch.perturb_step, batch.perturb_angle,
        batch.coef, batch.sector_offset, batch.wheel_factor, world.noisy,
        T, world.speed, world.dt, world.wheel_base, world.lo, world.hi, world.light_x, world.light_y, pivot_table(world),
        MODES.index(d.scheme.mode), d.order, picks, d.flips, d.scheme.flip > 0.0,
        record, r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final,
        sel, track, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n,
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
