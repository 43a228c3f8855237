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
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.scoring import errors_from_sums
from sim.task import TaskConfig
from sim.trace import Trace
from sim.trials import TrialBatch, TrialSpec, batch_of
from sim.world import WorldConfig

__all__ = ["simulate", "evaluate", "Evaluation", "KernelNetwork", "kernel_network", "warm_up"]

from sim import primitives as pr
from sim.primitives import FULL as _FULL, pivot_table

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


def entry_point(compiled, args):
    """The compiled entry of the numba function ``compiled`` for the types of ``args`` (compiled or loaded now if needed).

    Calling it skips numba's type dispatch of every call (tens of microseconds for arguments that are
    records), so call it only with arguments of exactly these types -- the hot loops that use it keep
    their records and change only scalars of the same type between calls.
    """
    sig = tuple(compiled.typeof_pyval(a) for a in args)
    if sig not in compiled.overloads:
        compiled.compile(sig)
    return compiled.overloads[sig].entry_point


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


Record = namedtuple("Record", ["on", "states", "pose", "sector", "sound", "left", "right", "score", "final"])
Record.__doc__ = """What :func:`_run` records (``on``) into arrays of shape (n, T, ...) (empty when off)."""
Options = namedtuple("Options", ["sel", "track", "reads", "use_bound", "lb_start", "bound_total"])
Options.__doc__ = """Which trials (``sel``), read tracking into ``reads``, early rejection at ``bound_total``."""


@numba.njit(cache=True, nogil=True)
def _run(net, W, tr, P, rec, opt, T):  # pragma: no cover - compiled
    regs, kdeg, tabs, free = net
    sel = opt.sel
    n = sel.size
    N = kdeg.size
    K = regs.shape[1]
    sums = np.zeros((tr.x.size, tr.coef.shape[1]), dtype=np.int64)
    acc = np.zeros(tabs.shape, dtype=np.uint64)
    masks = pr.table_masks(tabs)
    buf = np.zeros(1 << K, dtype=np.uint64)
    mt = np.zeros(1 << K, dtype=np.uint64)
    words = np.zeros(N, dtype=np.uint64)
    new = np.zeros(N, dtype=np.uint64)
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
    lb = opt.lb_start
    simulated = 0
    for c0 in range(0, n, 64):
        m = min(64, n - c0)
        valid = _FULL if m == 64 else (one << np.uint64(m)) - one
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
        next_event = 1
        for t in range(1, T + 1):
            # 0. the steps at which some lane is perturbed, hears the clap or changes phase (scalar)
            snd = np.uint64(0)
            if t >= next_event:
                next_event = T + 1
                for j in range(m):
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
                        snd |= one << np.uint64(j)
                    e = tr.perturb_step[g] if tr.perturb_step[g] > t else T + 1
                    if p < tr.n_claps[g]:
                        cl = tr.claps[g, p]
                        e = min(e, cl if cl > t else t + 1)
                    next_event = min(next_event, e)
            # 1. sensors at the current pose (after this step's perturbation) -> clamp the inputs
            pr.lane_sectors(xs, ys, cs, sn, m, P, secs)
            if P.noisy:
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
            # 2. synchronous update of the free nodes from the clamped state
            pr.update(words, new, regs, kdeg, masks, free, buf)
            if opt.track:
                pr.track_reads(words, regs, kdeg, free, valid, mt, acc)
            for i in range(N):
                words[i] = new[i]
            # 3. outputs of the new state drive the wheels; 4. move and score
            pr.lane_wheels(words[W.left], words[W.right], m, lw, rw)
            if P.noisy:
                for j in range(m):
                    g = sel[c0 + j]
                    vl, vr = pr.wheel_speeds(lw[j], rw[j], P, tr.wheel_factor, g, t)
                    before = pr.dist2(xs[j], ys[j], P.light_x, P.light_y)
                    xs[j], ys[j], ths[j], cs[j], sn[j] = pr.drive(xs[j], ys[j], ths[j], cs[j], sn[j], vl, vr, P)
                    sc[j] = pr.score(before, pr.dist2(xs[j], ys[j], P.light_x, P.light_y), ph[j])
            else:
                pr.lane_moves(xs, ys, ths, cs, sn, lw, rw, m, P, par, sc)
            for j in range(m):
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
                return sums, simulated, True
        for j in range(m):
            sums[sel[c0 + j], ph[j]] += cnt[j]
        if opt.track:
            pr.flush_reads(acc, kdeg, free, sel, c0, m, opt.reads)
        if rec.on:
            for j in range(m):
                g = sel[c0 + j]
                rec.final[g, 0] = xs[j]
                rec.final[g, 1] = ys[j]
                rec.final[g, 2] = ths[j]
                rec.final[g, 3] = cs[j]
                rec.final[g, 4] = sn[j]
    return sums, simulated, False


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
        _run, pr.net_arrays(kn), pr.wiring(coupling), pr.trial_arrays(batch), pr.physics(world),
        Record(record, r_states, r_pose, r_sector, r_sound, r_left, r_right, r_score, r_final),
        Options(sel, track, reads, bound is not None, float(known_lb), 0.0 if bound is None else (bound + BOUND_MARGIN) * n), T,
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
