"""The paper's stochastic descent over truth-table flips, and its variants.

At each iteration a free (non-input) node is drawn uniformly, then a row of its truth table
uniformly; the entry is flipped and the new network is kept when its mean training error is not
worse (``<=``) than the current one.  The topology never changes.  The schedule's phases run in
order and the current network is re-evaluated when the phase (and so the training task) changes.

Variants (``config.method``), on the same move set and evaluation budget: ``restarts`` (fresh random
tables after ``patience`` iterations without improvement), ``annealing`` (a candidate is accepted
when its error is below the current one plus ``-temp * ln(u)``, the temperature falling linearly to
0 — the drawn threshold keeps early rejection exact), ``ils`` (iterated local search: after
``patience`` stale iterations, restart from the best network with ``kick`` random flips).  With
``config.move == "flip+rewire"`` half of the moves rewire one regulator instead.  The variants
return the best network seen in the last phase; the descent returns its current one (which is the best).

The loop knows nothing of files or terminals: it reports to *callbacks* (:class:`Callback`), e.g. a
progress bar or the MCAP search recorder of :mod:`design.search_log`.

Reproducibility: the network and the move sequence come from ``SeedSequence(seed).spawn(2)``; the
moves do not depend on the shortcuts, so a search with and without them is the same search.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from design.config import DesignConfig
from design.evaluator import REJECTED_EARLY, UNREACHABLE, FlipEvaluator
from design.objective import TrialSets, make_sets
from sim.kernel import kernel_network
from sim.network import BooleanNetwork, random_network

__all__ = ["Callback", "DescentResult", "ITERATION_DTYPE", "run_descent", "initial_network", "run_streams"]

#: One row of the search history.  ``status``: 0 evaluated in full, 1 rejected early, 2 unread entry
#: (error known exactly without simulating).  ``candidate_error`` is NaN when rejected early.
#: ``kind``: 0 truth-table flip (``row`` = the entry), 1 rewire (``row`` = -1 - slot, ``regulator`` = new one).
#: ``status``: :data:`design.evaluator.EVALUATED` (0), ``REJECTED_EARLY`` (1), ``UNREAD`` (2), ``UNREACHABLE`` (3).
ITERATION_DTYPE = np.dtype(
    [
        ("iteration", "<u4"),
        ("phase", "u1"),
        ("kind", "u1"),
        ("node", "<i2"),
        ("row", "<i4"),
        ("regulator", "<i2"),
        ("status", "u1"),
        ("accepted", "u1"),
        ("candidate_error", "<f8"),
        ("current_error", "<f8"),
    ]
)


class Callback:
    """Hooks of a search; override what you need (all no-ops here)."""

    def on_start(self, config: DesignConfig, network: BooleanNetwork, seed: int) -> None:
        """Before the first phase."""

    def on_phase(self, index: int, error: float) -> None:
        """At the start of phase ``index``, with the current network's error on the new task."""

    def on_iteration(self, record: np.void) -> None:
        """After each iteration, with its row of :data:`ITERATION_DTYPE`."""

    def on_end(self, result: DescentResult) -> None:
        """After the last iteration."""


@dataclass
class DescentResult:
    """Outcome of one search."""

    network: BooleanNetwork
    """The final network."""
    initial_network: BooleanNetwork
    """The starting network."""
    error: float
    """Final mean training error (last phase)."""
    train_errors: np.ndarray
    """Final per-trial training errors (last phase), shape (n_train,)."""
    history: np.ndarray
    """One row per iteration, dtype :data:`ITERATION_DTYPE`."""
    phase_start_errors: list[float] = field(default_factory=list)
    """The current network's error at the start of each phase."""
    seed: int = 0
    steps_simulated: int = 0
    steps_full: int = 0

    @property
    def saved_fraction(self) -> float:
        """Fraction of trial-steps the exact shortcuts saved."""
        return 1.0 - self.steps_simulated / self.steps_full if self.steps_full else 0.0


def run_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The two streams of a run: (network generator, move generator)."""
    a, b = np.random.SeedSequence(int(seed)).spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b)


def initial_network(config: DesignConfig, seed: int) -> BooleanNetwork:
    """The random starting network of run ``seed`` (N, K, bias of ``config``; no self-loops).

    With ``config.output_bias`` set, the output nodes' tables are then redrawn at that bias from the same stream.
    """
    g_net, _ = run_streams(seed)
    c = config.coupling
    net = random_network(config.n_nodes, config.k, config.bias, False, g_net, inputs=c.input_nodes, outputs=c.output_nodes)
    if config.output_bias is not None:
        tables = [np.asarray(t, dtype=np.uint8) for t in net.tables]
        for i in c.output_nodes:
            tables[i] = (g_net.random(tables[i].size) < config.output_bias).astype(np.uint8)
        net = net.with_tables(tables)
    net.metadata.update({"seed": int(seed), "origin": "random_network", "task": config.task,
                         **({"task_source": config.task_source} if config.task_source else {})})
    return net


def _restart(ev: FlipEvaluator, moves: np.random.Generator, method: str, kick: int, best_tables: np.ndarray, best_regs: np.ndarray) -> None:
    """Restarts: fresh random truth tables (same topology). ILS: the best network with ``kick`` random flips."""
    kn = ev.kn
    if method == "restarts":
        kn.tables[...] = 0
        for i in kn.free:
            kn.tables[i, : 1 << kn.k[i]] = moves.integers(0, 2, size=1 << kn.k[i])
    else:
        kn.tables[...], kn.regs[...] = best_tables, best_regs
        for _ in range(kick):
            i = int(kn.free[moves.integers(kn.free.size)])
            kn.tables[i, int(moves.integers(1 << kn.k[i]))] ^= 1
    ev.set_batch(ev.batch)


def _speculate(ev: FlipEvaluator, iterations: int, moves, method: str, free, sizes, width: int, at, total: int,
               temperature: float, record) -> None:
    """One phase of flips, several re-simulated in one pass (``run_descent(speculate=True)``), with the history of
    the one-by-one search.

    The phase's moves do not depend on the search, so they are drawn first, in the sequential order.  From
    the next undecided one, the candidates are scanned up to ``width`` that need a re-simulation
    (:meth:`FlipEvaluator.flip_kind`); the scan stops before a flip no trial reads (accepting it changes the
    tables the later candidates' re-simulations may read).  Those candidates run in one pass
    (:meth:`FlipEvaluator.resimulate_flips`), then every scanned candidate is decided in order, as one by
    one -- the others without simulation, as :meth:`FlipEvaluator.propose_flip` decides them -- until one
    is accepted that changes the trajectories; the ones after it are scanned again.  The current error
    and so every threshold stay those of the scan until then (a flip of a node that reaches no output,
    always accepted, keeps the error).
    """
    props = []
    for _ in range(iterations):
        u = moves.random() if method == "annealing" else 0.0
        node = int(free[moves.integers(free.size)])
        props.append((u, node, int(moves.integers(sizes[node]))))

    def threshold(j: int, ahead: int = 0) -> float:  # candidate j's, decided ``ahead`` iterations from now
        if method != "annealing":
            return ev.error
        return ev.error - temperature * (1.0 - (at() + ahead) / total) * np.log(1.0 - props[j][0])

    k = 0
    while k < len(props):
        sims, end = [], k
        while end < len(props) and len(sims) < width:
            _, node, row = props[end]
            kind = ev.flip_kind(node, row, threshold(end, end - k))
            if kind == "unread":  # (decided alone: accepted, it changes what later candidates may read)
                end += end == k
                break
            if kind == "simulate":
                sims.append(end)
            end += 1
        results = {}
        if len(sims) >= 2:
            thr = [threshold(j, j - k) for j in sims]
            results = dict(zip(sims, ev.resimulate_flips([props[j][1:] for j in sims], thr)))
        for j in range(k, end):
            _, node, row = props[j]
            thr = threshold(j)
            res = results.get(j)
            if res is not None and ev.flip_kind(node, row, thr, reads=False) == "simulate":  # (not a repeat of one just rejected)
                status, cand = ev.propose_resimulated(node, row, thr, res)
            else:
                status, cand = ev.propose_flip(node, row, thr)
            accepted = status != REJECTED_EARLY and cand <= thr
            if accepted:
                ev.accept()
            else:
                ev.reject()
            record(0, node, row, -1, status, cand, accepted)
            k = j + 1
            if accepted and status != UNREACHABLE:
                break


def run_descent(
    config: DesignConfig,
    seed: int,
    *,
    network: BooleanNetwork | None = None,
    sets: Sequence[TrialSets] | None = None,
    callbacks: Sequence[Callback] = (),
    speculate: bool = False,
) -> DescentResult:
    """Run one stochastic descent.

    Parameters
    ----------
    config : DesignConfig
    seed : int
        The run's seed (initial network and moves).
    network : BooleanNetwork, optional
        Start from this network instead of the seed's random one (its topology is kept).
    sets : sequence of TrialSets, optional
        One per phase; default ``make_sets(phase.task, ..., config.set_seed)``.
    callbacks : sequence of Callback
    speculate : bool, default=False
        Evaluate several flips in one pass where the search allows it (descent and annealing with flips, on
        at most 32 trials; :func:`sim.incremental.resimulate_many`): the history is identical to the
        one-by-one search (tests check it); only the time differs -- and on the paper's task it is no faster
        (a pass of two costs about what the two cost one by one, see docs/performance.md), hence off by default.

    Returns
    -------
    DescentResult
    """
    c = config.coupling
    net0 = network if network is not None else initial_network(config, seed)
    c.check(net0.n)
    if sets is None:
        sets = [make_sets(p.task, net0.n, config.set_seed, config.n_train, 0, task_def=config.task_def(p.task)) for p in config.schedule]
    _, moves = run_streams(seed)
    tdef = config.task_def()
    ev = FlipEvaluator(kernel_network(net0, c), c, config.world, shortcuts=config.shortcuts, task=tdef)
    free = ev.kn.free
    sizes = 1 << ev.kn.k
    n = net0.n
    history = np.zeros(config.total_iterations, dtype=ITERATION_DTYPE)
    for cb in callbacks:
        cb.on_start(config, net0, seed)
    starts = []
    it = 0
    total = config.total_iterations
    method = config.method
    best_tables, best_regs, best_error, stale = ev.kn.tables.copy(), ev.kn.regs.copy(), np.inf, 0
    for pi, phase in enumerate(config.schedule):
        batch = config.task_def(phase.task).batch(sets[pi].train, n, update=config.update)
        starts.append(ev.set_batch(batch))
        best_tables, best_regs, best_error, stale = ev.kn.tables.copy(), ev.kn.regs.copy(), ev.error, 0
        for cb in callbacks:
            cb.on_phase(pi, ev.error)
        width = ev.speculation_width if speculate and method in ("descent", "annealing") and config.move == "flip" else 0

        def record(kind, node, row, reg, status, cand, accepted):
            nonlocal best_error, stale, it
            if ev.error < best_error:
                best_tables[...], best_regs[...], best_error, stale = ev.kn.tables, ev.kn.regs, ev.error, 0
            else:
                stale += 1
            history[it] = (it, pi, kind, node, row, reg, status, accepted, cand, ev.error)  # (one assignment: 10x faster than by field)
            for cb in callbacks:
                cb.on_iteration(history[it])
            it += 1

        if width >= 2:
            _speculate(ev, phase.iterations, moves, method, free, sizes, width, lambda: it, total, config.temperature, record)
            continue
        # (the loop's per-iteration Python work is a tenth of a paper-length run: the constants are hoisted)
        restarts, annealing, rewiring = method in ("restarts", "ils"), method == "annealing", config.move == "flip+rewire"
        free_nodes, n_free, table_sizes = free.tolist(), free.size, sizes.tolist()
        for _ in range(phase.iterations):
            if restarts and stale >= config.patience:
                _restart(ev, moves, method, config.kick, best_tables, best_regs)
                stale = 0
            threshold = ev.error
            if annealing:
                temp = config.temperature * (1.0 - it / total)
                threshold = ev.error - temp * np.log(1.0 - moves.random())
            rewire = rewiring and moves.random() < 0.5
            node = free_nodes[moves.integers(n_free)]
            if rewire and sizes[node] > 1:
                slot = int(moves.integers(ev.kn.k[node]))
                others = np.setdiff1d(np.arange(n), np.append(ev.kn.regs[node, : ev.kn.k[node]], node))
                reg = int(others[moves.integers(others.size)]) if others.size else int(ev.kn.regs[node, slot])
                status, cand = ev.propose_rewire(node, slot, reg, threshold)
                kind, row = 1, -1 - slot
            else:
                row = int(moves.integers(table_sizes[node]))
                status, cand = ev.propose_flip(node, row, threshold)
                kind, reg = 0, -1
            accepted = status != REJECTED_EARLY and cand <= threshold
            if accepted:
                ev.accept()
            else:
                ev.reject()
            record(kind, node, row, reg, status, cand, accepted)
    if method != "descent" and best_error < ev.error:
        ev.kn.tables[...], ev.kn.regs[...] = best_tables, best_regs
        ev.set_batch(ev.batch)
    final = BooleanNetwork(
        [ev.kn.regs[i, : len(r)] for i, r in enumerate(net0.regulators)],
        [ev.kn.tables[i, : 1 << len(r)] for i, r in enumerate(net0.regulators)],
        names=net0.names, inputs=net0.inputs, outputs=net0.outputs, metadata=dict(net0.metadata),
    )
    final.metadata.update({"seed": int(seed), "origin": f"bnrobotics {method} ({config.move})", "train_error": ev.error})
    if not config.update.is_default:
        final.metadata["update"] = config.update.to_dict()
    result = DescentResult(
        network=final,
        initial_network=net0,
        error=ev.error,
        train_errors=np.asarray(ev.trial_errors),
        history=history,
        phase_start_errors=starts,
        seed=int(seed),
        steps_simulated=ev.steps_simulated,
        steps_full=ev.steps_full,
    )
    for cb in callbacks:
        cb.on_end(result)
    return result

