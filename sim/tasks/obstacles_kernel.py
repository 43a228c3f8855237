"""The compiled batch kernel of the ``obstacles`` task (numba), bit for bit its reference runner.

The same bit-sliced lock-step loop as :mod:`sim.kernel` (64 trials a word, :func:`sim.kernel._update`
for the synchronous update, the same read tracking and early rejection), with the obstacle world's
sensors and collisions: the physics functions of :mod:`sim.tasks.obstacle_world` and
:mod:`sim.world`, compiled here from the very source the reference runs.
"""

from __future__ import annotations

import math
import types

import numba
import numpy as np

from sim.kernel import _FULL, BOUND_MARGIN, KernelNetwork, _drive, _heading, _turn, _update, interruptible, pivot_table
from sim.tasks import obstacle_world as _ow
from sim.trials import TrialBatch

__all__ = ["run_obstacles"]

_ray = numba.njit(inline="always")(_ow.ray_distance)
_collides = numba.njit(inline="always")(_ow.collides)
# prox_bits calls ray_distance: compile the same code object with the compiled ray_distance as its global
_prox = numba.njit(inline="always")(
    types.FunctionType(_ow.prox_bits.__code__, {**_ow.prox_bits.__globals__, "ray_distance": _ray}, "prox_bits")
)


@numba.njit(cache=True, nogil=True)
def _run(
    regs, kdeg, tabs, free, in_nodes, left_node, right_node,
    x0, y0, th0, state0, pstep, pangle, coef, wfac, noisy,
    T, speed, dt, L, radius, size, boxes, cyls, sens, offset, prange, pivots,
    record, r_states, r_pose, r_sensors, r_left, r_right, r_score, r_final,
    sel, track, reads, use_bound, lb_start, bound_total,
):  # pragma: no cover - compiled
    n = sel.size
    N = kdeg.size
    M = in_nodes.size
    K = regs.shape[1]
    sums = np.zeros((x0.size, coef.shape[1]), dtype=np.int64)
    acc = np.zeros(tabs.shape, dtype=np.uint64)
    masks = np.zeros(tabs.shape, dtype=np.uint64)
    for i in range(N):
        for r in range(tabs.shape[1]):
            if tabs[i, r]:
                masks[i, r] = _FULL
    buf = np.zeros(1 << K, dtype=np.uint64)
    mt = np.zeros(1 << K, dtype=np.uint64)
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
    xs = np.zeros(64)
    ys = np.zeros(64)
    ths = np.zeros(64)
    cs = np.zeros(64)
    sn = np.zeros(64)
    near = np.zeros(64, dtype=np.bool_)
    bits = np.zeros(M, dtype=np.uint8)
    one = np.uint64(1)
    inf = math.inf
    lb = lb_start
    simulated = 0
    rejected = False
    for c0 in range(0, n, 64):
        m = min(64, n - c0)
        valid = _FULL if m == 64 else (one << np.uint64(m)) - one
        for i in range(N):
            w = np.uint64(0)
            for j in range(m):
                if state0[sel[c0 + j], i]:
                    w |= one << np.uint64(j)
            words[i] = w
        for j in range(m):
            g = sel[c0 + j]
            xs[j] = x0[g]
            ys[j] = y0[g]
            ths[j] = th0[g]
            cs[j], sn[j] = _heading(ths[j])
        if track:
            acc[:, :] = 0
        for t in range(1, T + 1):
            # 1. proximity sensors at the current pose (after this step's perturbation) -> clamp the inputs
            for b in range(M):
                words[in_nodes[b]] = np.uint64(0)
            for j in range(m):
                g = sel[c0 + j]
                if pstep[g] == t:
                    ths[j] = _turn(ths[j], pangle[g])
                    cs[j], sn[j] = _heading(ths[j])
                near[j] = _prox(xs[j], ys[j], cs[j], sn[j], sens, offset, prange, size, boxes, cyls, bits) > 0
                bit = one << np.uint64(j)
                for b in range(M):
                    if bits[b]:
                        words[in_nodes[b]] |= bit
                if record:
                    r_pose[g, t - 1, 0] = xs[j]
                    r_pose[g, t - 1, 1] = ys[j]
                    r_pose[g, t - 1, 2] = ths[j]
                    r_pose[g, t - 1, 3] = cs[j]
                    r_pose[g, t - 1, 4] = sn[j]
                    for b in range(M):
                        r_sensors[g, t - 1, b] = bits[b]
            # 2. synchronous update of the free nodes from the clamped state
            _update(words, new, regs, kdeg, masks, free, buf)
            if track:
                for fi in range(free.size):
                    i = free[fi]
                    k = kdeg[i]
                    mt[0] = valid
                    size_ = 1
                    for jj in range(k):
                        x = words[regs[i, jj]]
                        for r in range(size_ - 1, -1, -1):
                            p = mt[r]
                            mt[2 * r + 1] = p & x
                            mt[2 * r] = p & ~x
                        size_ <<= 1
                    for r in range(size_):
                        acc[i, r] |= mt[r]
            for i in range(N):
                words[i] = new[i]
            # 3. outputs drive the wheels; 4. move unless it collides, and score
            wl = words[left_node]
            wr = words[right_node]
            for j in range(m):
                g = sel[c0 + j]
                sh = np.uint64(j)
                lft = (wl >> sh) & one
                rgt = (wr >> sh) & one
                vl = 0.0
                vr = 0.0
                if lft:
                    vl = speed * wfac[g, t - 1, 0] if noisy else speed
                if rgt:
                    vr = speed * wfac[g, t - 1, 1] if noisy else speed
                nx, ny, nth, nc, ns = _drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, dt, L, -inf, inf, noisy, pivots)
                blocked = _collides(nx, ny, radius, size, boxes, cyls)
                if not blocked:
                    xs[j], ys[j], ths[j], cs[j], sn[j] = nx, ny, nth, nc, ns
                s = lft == one and rgt == one and not blocked and not near[j]
                if s:
                    sums[g, 0] += 1
                else:
                    lb += coef[g, 0]
                if record:
                    r_left[g, t - 1] = lft
                    r_right[g, t - 1] = rgt
                    r_score[g, t - 1] = 1 if s else 0
                    for i in range(N):
                        r_states[g, t - 1, i] = (words[i] >> sh) & one
            simulated += m
            if use_bound and lb > bound_total:
                rejected = True
                return sums, simulated, rejected
        if track:
            for fi in range(free.size):
                i = free[fi]
                for r in range(1 << kdeg[i]):
                    a = acc[i, r]
                    if a != 0:
                        for j in range(m):
                            if (a >> np.uint64(j)) & one:
                                reads[sel[c0 + j], i, r] = True
        if record:
            for j in range(m):
                g = sel[c0 + j]
                r_final[g, 0] = xs[j]
                r_final[g, 1] = ys[j]
                r_final[g, 2] = ths[j]
                r_final[g, 3] = cs[j]
                r_final[g, 4] = sn[j]
    return sums, simulated, rejected


def run_obstacles(kn: KernelNetwork, batch: TrialBatch, task, *, record: bool, track: bool, bound: float | None,
                  trials: np.ndarray | None = None, known_lb: float = 0.0):
    """Call the kernel for ``task`` (an :class:`sim.tasks.obstacles.Obstacles`); returns
    ``(sums, simulated, rejected, reads, records)`` as :func:`sim.kernel._call` does, with the
    records ``(states, pose, sensors, left, right, score, final)``."""
    world, arena, coupling = task.world, task.arena, task.coupling
    n, T, N = batch.n, batch.steps, kn.n
    shape = (n, T) if record else (0, 0)
    r_states = np.zeros((n, T, N) if record else (0, 0, 0), dtype=np.uint8)
    r_pose = np.zeros((n, T, 5) if record else (0, 0, 0))
    r_sensors = np.zeros((n, T, 8) if record else (0, 0, 0), dtype=np.uint8)
    r_left, r_right, r_score = (np.zeros(shape, dtype=np.uint8) for _ in range(3))
    r_final = np.zeros((n, 5) if record else (0, 5))
    reads = np.zeros((n, *kn.tables.shape) if track else (0, 0, 0), dtype=np.bool_)
    sel = np.arange(n, dtype=np.int64) if trials is None else np.asarray(trials, dtype=np.int64)
    sums, simulated, rejected = interruptible(
        _run,
        kn.regs, kn.k, kn.tables, kn.free, np.array(coupling.prox, dtype=np.int64), coupling.left, coupling.right,
        batch.x, batch.y, batch.heading, batch.state0, batch.perturb_step, batch.perturb_angle, batch.coef,
        batch.wheel_factor, world.actuator_noise > 0.0,
        T, world.speed, world.dt, world.wheel_base, world.body_radius, world.arena_size,
        arena.box_array, arena.cylinder_array, arena.sensor_array, arena.sensor_offset, arena.prox_range, pivot_table(world),
        record, r_states, r_pose, r_sensors, r_left, r_right, r_score, r_final,
        sel, track, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n,
    )
    return sums, simulated, rejected, reads, (r_states, r_pose, r_sensors, r_left, r_right, r_score, r_final)
