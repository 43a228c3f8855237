"""The compiled batch kernel: many trials of one network at once (numba).

Trials run in lock-step in groups of up to 64: the BN state is *bit-sliced*, one 64-bit word per
node whose bit ``j`` is that node's value in trial ``j``, so one synchronous update of every trial
costs ``2**k - 1`` word-wide multiplexers per node.  Sensors and kinematics are per trial and call
the physics functions of :mod:`sim.world`, compiled here from the same source the reference runs,
so both runners do identical floating-point work and agree bit for bit (tests check it).

Two entry points share one loop:

* :func:`simulate` records everything (a :class:`sim.trace.Trace`), for recordings and analysis;
* :func:`evaluate` only accumulates phase score sums, and can (a) record which truth-table entries
  any trial read, and (b) stop as soon as a lower bound of the mean error exceeds a given bound
  (early rejection in the design loop).  Both are exact: see :mod:`design.descent`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from sim import world as _world
from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.scoring import errors_from_sums
from sim.task import TaskConfig
from sim.trace import Trace
from sim.trials import TrialBatch, TrialSpec, batch_of
from sim.world import WorldConfig

__all__ = ["simulate", "evaluate", "Evaluation", "KernelNetwork", "kernel_network", "warm_up"]

_move_cs = numba.njit(inline="always")(_world.move_cs)
_pivot = numba.njit(inline="always")(_world.pivot_constants)
_heading = numba.njit(inline="always")(_world.heading_vector)
_turn = numba.njit(inline="always")(_world.turn)
_sector = numba.njit(inline="always")(_world.sector_cs)
_sense = numba.njit(inline="always")(_world.sense_sector)
_dist2 = numba.njit(inline="always")(_world.distance2)

_FULL = np.uint64(0xFFFFFFFFFFFFFFFF)
#: Margin of the early-rejection test: E values differing by less are treated as equal, far above
#: float rounding (~1e-15) and far below any real difference of two mean errors over <= 10^4-step trials.
BOUND_MARGIN = 1e-9


@dataclass(frozen=True)
class KernelNetwork:
    """A network in the kernel's form: padded regulators, in-degrees, truth tables as 0/~0 word masks."""

    regs: np.ndarray  # (N, Kmax) int64
    k: np.ndarray  # (N,) int64
    tables: np.ndarray  # (N, 2**Kmax) uint8
    free: np.ndarray  # (F,) int64: nodes updated by the network (all but the coupled inputs)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return self.k.size


def kernel_network(net: BooleanNetwork, coupling: Coupling) -> KernelNetwork:
    """Convert ``net`` for the kernel under ``coupling`` (checks that the coupled nodes exist)."""
    coupling.check(net.n)
    regs, k, tabs = net.padded()
    inputs = set(coupling.input_nodes)
    free = np.array([i for i in range(net.n) if i not in inputs], dtype=np.int64)
    return KernelNetwork(regs, k, np.array(tabs, dtype=np.uint8), free)


@dataclass(frozen=True)
class Evaluation:
    """Result of :func:`evaluate`.

    Attributes
    ----------
    errors : ndarray of shape (n,), float64, or None when rejected early
    sums : ndarray of shape (n, P), int64  (phase score sums; partial when rejected)
    reads : ndarray of shape (n, N, 2**Kmax), bool, or None  (``reads[j, i, r]``: trial j read entry (i, r))
    rejected : bool  (stopped because the error lower bound exceeded ``bound``)
    steps_simulated : int  (trial-steps actually simulated)
    """

    errors: np.ndarray | None
    sums: np.ndarray
    reads: np.ndarray | None
    rejected: bool
    steps_simulated: int

    @property
    def reads_any(self) -> np.ndarray | None:
        """Entries read by any trial, bool array of shape (N, 2**Kmax)."""
        return None if self.reads is None else self.reads.any(axis=0)

    @property
    def mean_error(self) -> float:
        """Mean error over the trials (``inf`` when rejected early)."""
        return float(np.mean(self.errors)) if self.errors is not None else float("inf")


def interruptible(compiled, *args):
    """Call a compiled function; a Ctrl-C that arrives inside it comes out as KeyboardInterrupt.

    (numba reports a signal received during a nopython call as ``SystemError: ... returned a result
    with an exception set`` whose cause is the KeyboardInterrupt.)
    """
    try:
        return compiled(*args)
    except SystemError as exc:
        if isinstance(exc.__cause__, KeyboardInterrupt) or isinstance(exc.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise


def pivot_table(world: WorldConfig) -> np.ndarray:
    """The pivot constants of the two noiseless pivots: row 0 left wheel stopped, row 1 right wheel stopped."""
    return np.array([_world.pivot_constants(0.0, world.speed, world.dt, world.wheel_base),
                     _world.pivot_constants(world.speed, 0.0, world.dt, world.wheel_base)])


@numba.njit(cache=True, nogil=True, inline="always")
def _drive(x, y, th, c, s, vl, vr, dt, L, lo, hi, noisy, pivots):  # pragma: no cover - compiled
    """One move with the pivot constants looked up (noiseless) or computed (noisy), as the reference does."""
    if vl == vr:
        return _move_cs(x, y, th, c, s, vl, vr, dt, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, lo, hi)
    if noisy:
        a, chord, ch, sh, ca, sa = _pivot(vl, vr, dt, L)
        return _move_cs(x, y, th, c, s, vl, vr, dt, a, chord, ch, sh, ca, sa, lo, hi)
    k = 0 if vl == 0.0 else 1
    return _move_cs(x, y, th, c, s, vl, vr, dt, pivots[k, 0], pivots[k, 1], pivots[k, 2], pivots[k, 3], pivots[k, 4], pivots[k, 5], lo, hi)


@numba.njit(cache=True, nogil=True, inline="always")
def _update(words, new, regs, kdeg, masks, free, buf):  # pragma: no cover - compiled
    """One synchronous update of bit-sliced ``words`` into ``new`` (inputs copied, free nodes updated).

    Node i's value is its truth table (``masks[i, r]``: 0 or all ones) read through a multiplexer
    tree on its regulators, the last regulator (least significant bit of the row) first.
    """
    for i in range(words.size):
        new[i] = words[i]
    for fi in range(free.size):
        i = free[fi]
        k = kdeg[i]
        if k == 3:  # the paper's K: the same tree, unrolled
            x2 = words[regs[i, 2]]
            x1 = words[regs[i, 1]]
            x0 = words[regs[i, 0]]
            m01 = (x2 & masks[i, 1]) | (~x2 & masks[i, 0])
            m23 = (x2 & masks[i, 3]) | (~x2 & masks[i, 2])
            m45 = (x2 & masks[i, 5]) | (~x2 & masks[i, 4])
            m67 = (x2 & masks[i, 7]) | (~x2 & masks[i, 6])
            m03 = (x1 & m23) | (~x1 & m01)
            m47 = (x1 & m67) | (~x1 & m45)
            new[i] = (x0 & m47) | (~x0 & m03)
            continue
        size = 1 << k
        for r in range(size):
            buf[r] = masks[i, r]
        for jj in range(k - 1, -1, -1):
            x = words[regs[i, jj]]
            nx = ~x
            size >>= 1
            for r in range(size):
                buf[r] = (x & buf[2 * r + 1]) | (nx & buf[2 * r])
        new[i] = buf[0]


@numba.njit(cache=True, nogil=True)
def _run(
    regs, kdeg, tabs, free, sound_node, light_nodes, code, left_node, right_node,
    x0, y0, th0, state0, claps, nclaps, pstep, pangle, coef, soff, wfac, noisy,
    T, speed, dt, L, lo, hi, lx, ly, pivots,
    record, r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final,
    sel, track, reads, use_bound, lb_start, bound_total,
):  # pragma: no cover - compiled
    n = sel.size
    N = kdeg.size
    P = coef.shape[1]
    K = regs.shape[1]
    sums = np.zeros((x0.size, P), dtype=np.int64)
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
    ph = np.zeros(64, dtype=np.int64)
    one = np.uint64(1)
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
            ph[j] = 0
        if track:
            acc[:, :] = 0
        for t in range(1, T + 1):
            # 1. sensors at the current pose (after this step's perturbation) -> clamp the inputs
            words[sound_node] = np.uint64(0)
            for b in range(4):
                words[light_nodes[b]] = np.uint64(0)
            for j in range(m):
                g = sel[c0 + j]
                if pstep[g] == t:
                    ths[j] = _turn(ths[j], pangle[g])
                    cs[j], sn[j] = _heading(ths[j])
                while ph[j] < nclaps[g] and claps[g, ph[j]] < t:
                    ph[j] += 1
                snd = ph[j] < nclaps[g] and claps[g, ph[j]] == t
                sec = _sector(xs[j], ys[j], cs[j], sn[j], lx, ly)
                if noisy:
                    sec = _sense(sec, soff[g, t - 1])
                bit = one << np.uint64(j)
                if snd:
                    words[sound_node] |= bit
                for b in range(4):
                    if code[sec, b]:
                        words[light_nodes[b]] |= bit
                if record:
                    r_pose[g, t - 1, 0] = xs[j]
                    r_pose[g, t - 1, 1] = ys[j]
                    r_pose[g, t - 1, 2] = ths[j]
                    r_pose[g, t - 1, 3] = cs[j]
                    r_pose[g, t - 1, 4] = sn[j]
                    r_sector[g, t - 1] = sec
                    r_sound[g, t - 1] = 1 if snd else 0
            # 2. synchronous update of the free nodes from the clamped state
            _update(words, new, regs, kdeg, masks, free, buf)
            if track:
                for fi in range(free.size):
                    i = free[fi]
                    k = kdeg[i]
                    mt[0] = valid
                    size = 1
                    for jj in range(k):
                        x = words[regs[i, jj]]
                        for r in range(size - 1, -1, -1):
                            p = mt[r]
                            mt[2 * r + 1] = p & x
                            mt[2 * r] = p & ~x
                        size <<= 1
                    for r in range(size):
                        acc[i, r] |= mt[r]
            for i in range(N):
                words[i] = new[i]
            # 3. outputs of the new state drive the wheels; 4. move and score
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
                before = _dist2(xs[j], ys[j], lx, ly)
                xs[j], ys[j], ths[j], cs[j], sn[j] = _drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, dt, L, lo, hi, noisy, pivots)
                after = _dist2(xs[j], ys[j], lx, ly)
                if ph[j] % 2 == 0:
                    s = after < before
                else:
                    s = after > before
                if s:
                    sums[g, ph[j]] += 1
                else:
                    lb += coef[g, ph[j]]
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


def _call(
    kn: KernelNetwork, batch: TrialBatch, coupling: Coupling, world: WorldConfig, *,
    record: bool, track: bool, bound: float | None, trials: np.ndarray | None = None, known_lb: float = 0.0,
):
    n, T, N = batch.n, batch.steps, kn.n
    shape = (n, T) if record else (0, 0)
    r_states = np.zeros((n, T, N) if record else (0, 0, 0), dtype=np.uint8)
    r_pose = np.zeros((n, T, 5) if record else (0, 0, 0))  # x, y, theta, cos theta, sin theta
    r_sector, r_sound, r_left, r_right, r_score = (np.zeros(shape, dtype=np.uint8) for _ in range(5))
    r_final = np.zeros((n, 5) if record else (0, 5))
    reads = np.zeros((n, *kn.tables.shape) if track else (0, 0, 0), dtype=np.bool_)
    sel = np.arange(n, dtype=np.int64) if trials is None else np.asarray(trials, dtype=np.int64)
    sums, simulated, rejected = interruptible(
        _run,
        kn.regs, kn.k, kn.tables, kn.free, coupling.sound, np.array(coupling.light, dtype=np.int64), coupling.code_table,
        coupling.left, coupling.right,
        batch.x, batch.y, batch.heading, batch.state0, batch.claps, batch.n_claps, batch.perturb_step, batch.perturb_angle,
        batch.coef, batch.sector_offset, batch.wheel_factor, world.noisy,
        T, world.speed, world.dt, world.wheel_base, world.lo, world.hi, world.light_x, world.light_y, pivot_table(world),
        record, r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final,
        sel, track, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n,
    )
    return sums, simulated, rejected, reads, (r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final)


def simulate(
    net: BooleanNetwork,
    specs: Sequence[TrialSpec] | TrialBatch,
    *,
    coupling: Coupling | None = None,
    world: WorldConfig | None = None,
    task: TaskConfig | None = None,
    update=None,
) -> Trace:
    """Run every trial with the compiled kernel and record everything (same result as :func:`sim.reference.run_reference`).

    ``update`` (a :class:`sim.update.UpdateScheme`, default synchronous) applies to a list of specs;
    a :class:`TrialBatch` carries its own (``batch.draws``).
    """
    coupling = coupling or Coupling()
    world = world or WorldConfig()
    task = task or TaskConfig()
    batch = specs if isinstance(specs, TrialBatch) else batch_of(specs, task.steps, world, task.alpha, net.n, update=update)
    kn = kernel_network(net, coupling)
    if batch.draws is not None:  # asynchronous or noisy update: the per-trial kernel
        from sim.update_kernel import simulate_batch

        return simulate_batch(kn, batch, coupling, world)
    sums, _, _, _, rec = _call(kn, batch, coupling, world, record=True, track=False, bound=None)
    errors = errors_from_sums(sums, batch.coef)
    r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final = rec
    return Trace(r_states, np.ascontiguousarray(r_pose[..., :3]), r_sector, r_sound, r_left, r_right, r_score, np.ascontiguousarray(r_final[:, :3]), errors)


def evaluate(
    kn: KernelNetwork,
    batch: TrialBatch,
    coupling: Coupling,
    world: WorldConfig,
    *,
    track_reads: bool = False,
    bound: float | None = None,
    trials: np.ndarray | None = None,
    known_lb: float = 0.0,
) -> Evaluation:
    """Phase score sums (and errors) of ``batch`` under the network ``kn``.

    Parameters
    ----------
    kn : KernelNetwork
        From :func:`kernel_network`; its ``tables``/``regs`` may be edited in place between calls.
    track_reads : bool, default=False
        Also return, per trial, which truth-table entries it read.
    bound : float, optional
        Stop as soon as a lower bound of the *mean* error over the batch exceeds ``bound``
        (+ :data:`BOUND_MARGIN`); the result then has ``rejected=True`` and ``errors=None``.  A
        network whose exact mean error is ``<= bound`` is never rejected.
    trials : ndarray of int, optional
        Simulate only these trials (the rows of ``sums``/``reads`` of the others are zero and
        ``errors`` is None); the caller knows the others' results.
    known_lb : float, default=0.0
        With ``bound`` and ``trials``: the sum of the errors of the trials not simulated, so the
        bound covers the whole batch.

    A batch with update draws (``batch.draws``, see :mod:`sim.update`) runs in :mod:`sim.update_kernel`.
    """
    if batch.draws is not None:
        from sim.update_kernel import evaluate_batch

        return evaluate_batch(kn, batch, coupling, world, track_reads=track_reads, bound=bound, trials=trials, known_lb=known_lb)
    sums, simulated, rejected, reads, _ = _call(
        kn, batch, coupling, world, record=False, track=track_reads, bound=bound, trials=trials, known_lb=known_lb
    )
    errors = None if (rejected or trials is not None) else errors_from_sums(sums, batch.coef)
    return Evaluation(errors, sums, reads if track_reads else None, bool(rejected), int(simulated))


def warm_up() -> None:
    """Compile the kernel now (it is cached on disk after the first time)."""
    from sim.network import random_network
    from sim.trials import make_trials

    net = random_network(20, 3, rng=0)
    task = TaskConfig(steps=20, clap_range=(5, 10))
    simulate(net, make_trials(2, task, 20, 0), task=task)
