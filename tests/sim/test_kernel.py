"""sim.kernel: bit-for-bit equality with the reference, evaluate(), read tracking, early rejection."""

import math

import numpy as np
import pytest

from sim.coupling import Coupling
from sim.kernel import BOUND_MARGIN, evaluate, kernel_network, simulate
from sim.network import BooleanNetwork, random_network
from sim.reference import run_reference
from sim.scoring import phase_of_steps, trial_error
from sim.task_config import TaskConfig
from sim.trace import Trace
from sim.trials import TrialSpec, batch_of, make_trials
from sim.world import WorldConfig


def mixed_degree_network(n, seed):
    """Built by hand: in-degrees cycle through 0..4; regulators may include the node itself and the inputs."""
    g = np.random.default_rng(seed)
    regs, tabs = [], []
    for i in range(n):
        k = (i + seed) % 5
        regs.append(tuple(int(j) for j in g.choice(n, size=k, replace=False)))
        tabs.append(g.integers(0, 2, 1 << k))
    return BooleanNetwork(regs, tabs)


# a 7-node network written out: wheels from the light bits and a two-node memory of the clap
HAND_7 = BooleanNetwork(
    [(), (), (), (), (), (1, 2, 0), (5, 4, 3, 6)],
    [[1], [0], [1], [0], [1], [0, 1, 1, 0, 1, 0, 0, 1], [0, 1, 1, 1, 0, 0, 1, 0, 1, 1, 0, 1, 0, 0, 0, 1]],
)

COUPLINGS = [
    Coupling(),
    Coupling(light_code="johnson"),
    Coupling(sound=6, light=(5, 4, 3, 2), left=1, right=0),
]
WORLDS = [
    WorldConfig(),
    WorldConfig(sensor_noise=0.25),
    WorldConfig(actuator_noise=0.15),
    WorldConfig(sensor_noise=0.1, actuator_noise=0.3),
    WorldConfig(speed=0.05, light_x=0.0, light_y=1.0),
]


def make_case(seed):
    g = np.random.default_rng(seed)
    n = (7, 12, 20, 33)[seed % 4]
    if seed % 5 == 4:
        net = mixed_degree_network(n, seed)
    else:
        net = random_network(n, (1, 2, 3, 4)[(seed // 4) % 4], rng=seed)
    steps = int(g.integers(12, 45))
    n_claps = (0, 1, 3)[seed % 3]
    clap_range = (steps // 3, 2 * steps // 3) if n_claps == 1 else (1, 1 + steps // 10)
    task = TaskConfig(
        steps=steps,
        n_claps=n_claps,
        clap_range=clap_range,
        perturb=seed % 6 != 5,
        start_state="random" if seed % 7 < 3 else "zeros",
        alpha=float(g.choice([0.5, g.uniform()])),
    )
    world = WORLDS[seed % len(WORLDS)]
    coupling = COUPLINGS[(seed // 2) % len(COUPLINGS)]
    specs = make_trials(int(g.integers(1, 13)), task, n, seed)
    return net, specs, coupling, world, task


def run_both(net, specs, coupling, world, task):
    ref = run_reference(net, specs, coupling=coupling, world=world, task=task)
    ker = simulate(net, specs, coupling=coupling, world=world, task=task)
    return ref, ker


def assert_same(ref: Trace, ker: Trace):
    for f in ref.__dataclass_fields__:
        a, b = getattr(ref, f), getattr(ker, f)
        assert a.shape == b.shape and a.dtype == b.dtype, f
        assert np.array_equal(a, b), f
    assert ref.equals(ker) and ker.equals(ref)


# ----------------------------------------------------------------------------- reference == kernel
@pytest.mark.parametrize("seed", range(120))
def test_reference_equals_kernel(seed):
    net, specs, coupling, world, task = make_case(seed)
    ref, ker = run_both(net, specs, coupling, world, task)
    assert_same(ref, ker)


@pytest.mark.parametrize("n_trials", [63, 64, 65, 70, 129])
def test_reference_equals_kernel_across_the_64_trial_word(n_trials):
    task = TaskConfig(steps=15, clap_range=(5, 10), start_state="random")
    world = WorldConfig(sensor_noise=0.2, actuator_noise=0.1)
    net = random_network(20, 3, rng=n_trials)
    specs = make_trials(n_trials, task, 20, n_trials)
    ref, ker = run_both(net, specs, Coupling(), world, task)
    assert_same(ref, ker)
    # a trial's record does not depend on its neighbours in the word
    solo = simulate(net, specs[-1:], world=world, task=task)
    assert np.array_equal(solo.states[0], ker.states[-1]) and np.array_equal(solo.pose[0], ker.pose[-1])


def test_reference_equals_kernel_multi_clap_paper_length():
    task = TaskConfig(n_claps=3, steps=1000)
    net = random_network(20, 3, rng=5)
    specs = make_trials(3, task, 20, 5)
    assert_same(*run_both(net, specs, Coupling(), WorldConfig(sensor_noise=0.05), task))


def test_reference_equals_kernel_hand_networks_and_edge_specs():
    task = TaskConfig(steps=25, clap_range=(1, 25), alpha=0.7)
    edge = [
        TrialSpec(x=0.1, y=0.1, heading=0.0, state0=(1,) * 7, claps=(1,), perturb_step=1, perturb_angle=math.pi),
        TrialSpec(x=0.9, y=0.2, heading=-math.pi, state0=(0, 1) * 3 + (1,), claps=(25,), perturb_step=25, perturb_angle=-math.pi),
        TrialSpec(x=0.035, y=0.965, heading=math.pi / 2, state0=(0,) * 7, claps=(3, 9, 10, 24)),
        TrialSpec(x=0.5, y=0.5, heading=2.0, state0=(0,) * 7, claps=(), perturb_step=12, perturb_angle=0.5),
    ]
    for net in (HAND_7, mixed_degree_network(7, 0), mixed_degree_network(7, 3), random_network(7, 4, self_loops=True, rng=1)):
        for world in (WorldConfig(), WorldConfig(actuator_noise=0.5, sensor_noise=0.5)):
            assert_same(*run_both(net, edge, Coupling(), world, task))


def test_trace_equals_sees_a_single_difference():
    net, specs, coupling, world, task = make_case(2)
    tr = simulate(net, specs, coupling=coupling, world=world, task=task)
    for field in tr.__dataclass_fields__:
        arrays = {f: getattr(tr, f).copy() for f in tr.__dataclass_fields__}
        a = arrays[field].reshape(-1)
        a[-1] = a[-1] + 1 if a.dtype != np.uint8 else a[-1] ^ 1
        assert not tr.equals(Trace(**arrays)), field
        assert tr.equals(Trace(**{f: getattr(tr, f).copy() for f in tr.__dataclass_fields__}))


def test_simulate_accepts_a_batch():
    net, specs, coupling, world, task = make_case(3)
    batch = batch_of(specs, task.steps, world, task.alpha, net.n)
    assert simulate(net, batch, coupling=coupling, world=world, task=task).equals(
        simulate(net, specs, coupling=coupling, world=world, task=task)
    )


def test_trace_layout():
    net, specs, coupling, world, task = make_case(8)
    tr = simulate(net, specs, coupling=coupling, world=world, task=task)
    n, T, N = len(specs), task.steps, net.n
    assert tr.n_trials == n and tr.steps == T
    assert tr.states.dtype == np.uint8 and tr.pose.dtype == np.float64 and tr.errors.shape == (n,)
    assert set(np.unique(tr.sector).tolist()) <= set(range(1, 9))
    for j, s in enumerate(specs):
        assert tr.errors[j] == pytest.approx(trial_error(tr.score[j], s.claps, task.alpha), abs=1e-12)


# ----------------------------------------------------------------------------- evaluate
def prepared(seed):
    net, specs, coupling, world, task = make_case(seed)
    batch = batch_of(specs, task.steps, world, task.alpha, net.n)
    return net, specs, coupling, world, task, batch, kernel_network(net, coupling)


@pytest.mark.parametrize("seed", range(0, 60, 3))
def test_evaluate_errors_equal_simulate_errors(seed):
    net, specs, coupling, world, task, batch, kn = prepared(seed)
    tr = simulate(net, specs, coupling=coupling, world=world, task=task)
    ev = evaluate(kn, batch, coupling, world)
    assert np.array_equal(ev.errors, tr.errors)
    assert ev.mean_error == float(np.mean(tr.errors))
    assert not ev.rejected and ev.reads is None and ev.steps_simulated == len(specs) * task.steps
    for j, s in enumerate(specs):
        sums = np.bincount(phase_of_steps(s.claps, task.steps), weights=tr.score[j], minlength=ev.sums.shape[1])
        assert ev.sums[j].tolist() == sums.astype(int).tolist()


def test_kernel_network_free_nodes():
    kn = kernel_network(random_network(10, 2, rng=0), Coupling(sound=9, light=(0, 2, 4, 6), left=1, right=3))
    assert kn.free.tolist() == [1, 3, 5, 7, 8] and kn.n == 10


def expected_reads(net, specs, coupling, tr):
    """Per trial, the (node, row) pairs read by the reference's updates: rows from the clamped previous state."""
    inputs = set(coupling.input_nodes)
    out = []
    for j, s in enumerate(specs):
        reads = set()
        prev = np.array(s.state0, dtype=bool)
        for t in range(tr.steps):
            clamped = prev.copy()
            for node, v in zip(coupling.input_nodes, coupling.word(int(tr.sound[j, t]), int(tr.sector[j, t]))):
                clamped[node] = bool(v)
            for i in range(net.n):
                if i not in inputs:
                    reads.add((i, net.row(i, clamped)))
            prev = tr.states[j, t].astype(bool)
        out.append(reads)
    return out


def pairs(mask):
    return {(int(i), int(r)) for i, r in zip(*np.nonzero(mask))}


@pytest.mark.parametrize("seed", list(range(0, 60, 4)) + [59])
def test_track_reads_marks_exactly_the_rows_read(seed):
    net, specs, coupling, world, task, batch, kn = prepared(seed)
    tr = run_reference(net, specs, coupling=coupling, world=world, task=task)
    ev = evaluate(kn, batch, coupling, world, track_reads=True)
    assert ev.reads.shape == (len(specs), *kn.tables.shape) and ev.reads.dtype == np.bool_
    want = expected_reads(net, specs, coupling, tr)
    for j in range(len(specs)):
        assert pairs(ev.reads[j]) == want[j], j
    assert pairs(ev.reads_any) == set().union(*want)
    assert np.array_equal(ev.errors, tr.errors)  # tracking does not change the result


def test_track_reads_across_the_word_boundary():
    task = TaskConfig(steps=10, clap_range=(3, 6), start_state="random")
    net = random_network(12, 4, rng=3)
    specs = make_trials(70, task, 12, 1)
    coupling, world = Coupling(), WorldConfig()
    ev = evaluate(kernel_network(net, coupling), batch_of(specs, 10, world, 0.5, 12), coupling, world, track_reads=True)
    tr = run_reference(net, specs, task=task)
    want = expected_reads(net, specs, coupling, tr)
    assert [pairs(ev.reads[j]) for j in range(70)] == want
    assert pairs(ev.reads_any) == set().union(*want)


@pytest.mark.parametrize("seed", range(1, 60, 6))
def test_flipping_an_unread_entry_changes_nothing(seed):
    net, specs, coupling, world, task, batch, kn = prepared(seed)
    ev = evaluate(kn, batch, coupling, world, track_reads=True)
    base = simulate(net, specs, coupling=coupling, world=world, task=task)
    unread = [(i, r) for i in kn.free for r in range(1 << net.in_degrees[i]) if not ev.reads_any[i, r]]
    read = [(i, r) for i in kn.free for r in range(1 << net.in_degrees[i]) if ev.reads_any[i, r]]
    for i, r in unread[:5]:
        assert simulate(net.flipped(int(i), r), specs, coupling=coupling, world=world, task=task).equals(base)
    # flipping a read entry changes the states (its row is read, so the node's value at that step flips)
    i, r = read[0]
    assert not np.array_equal(simulate(net.flipped(int(i), r), specs, coupling=coupling, world=world, task=task).states, base.states)


def test_flipping_an_entry_leaves_the_trials_that_did_not_read_it_unchanged():
    task = TaskConfig(steps=40, clap_range=(10, 30), start_state="random")
    net, coupling, world = random_network(20, 3, rng=13), Coupling(), WorldConfig(actuator_noise=0.1)
    specs = make_trials(12, task, 20, 13)
    batch, kn = batch_of(specs, 40, world, 0.5, 20), kernel_network(net, coupling)
    ev = evaluate(kn, batch, coupling, world, track_reads=True)
    base = simulate(net, specs, coupling=coupling, world=world, task=task)
    per_trial = ev.reads.sum(axis=0)
    mixed = [(int(i), int(r)) for i, r in zip(*np.nonzero((per_trial > 0) & (per_trial < len(specs))))]
    assert mixed
    for i, r in mixed[:6]:
        tr = simulate(net.flipped(i, r), specs, coupling=coupling, world=world, task=task)
        for j in range(len(specs)):
            if not ev.reads[j, i, r]:
                assert np.array_equal(tr.states[j], base.states[j]) and np.array_equal(tr.pose[j], base.pose[j])
                assert tr.errors[j] == base.errors[j]


def test_evaluate_a_subset_of_trials():
    task = TaskConfig(steps=30, clap_range=(10, 20))
    net = random_network(20, 3, rng=8)
    specs = make_trials(70, task, 20, 8)
    coupling, world = Coupling(), WorldConfig(sensor_noise=0.1)
    batch = batch_of(specs, 30, world, 0.5, 20)
    kn = kernel_network(net, coupling)
    full = evaluate(kn, batch, coupling, world, track_reads=True)
    idx = np.array([0, 5, 63, 64, 69])
    sub = evaluate(kn, batch, coupling, world, track_reads=True, trials=idx)
    assert sub.errors is None and not sub.rejected and sub.steps_simulated == idx.size * 30
    assert np.array_equal(sub.sums[idx], full.sums[idx])
    others = np.setdiff1d(np.arange(70), idx)
    assert not sub.sums[others].any() and not sub.reads[others].any()
    assert np.array_equal(sub.reads[idx], full.reads[idx])
    # with the others' error sum passed as known_lb, the bound covers the whole batch
    known = float(full.errors[others].sum())
    m = full.mean_error
    for b in (m - 0.1, m - 0.01, m, m + 0.01):
        ev = evaluate(kn, batch, coupling, world, bound=b, trials=idx, known_lb=known)
        if ev.rejected:
            assert m > b
        if m <= b:
            assert not ev.rejected and np.array_equal(ev.sums[idx], full.sums[idx])
        if m > b + 2 * BOUND_MARGIN:
            assert ev.rejected


def test_evaluate_sees_tables_modified_in_place():
    net, specs, coupling, world, task, batch, kn = prepared(10)
    i = int(kn.free[0])
    kn.tables[i, 0] ^= 1
    flipped = net.flipped(i, 0)
    assert np.array_equal(evaluate(kn, batch, coupling, world).errors, simulate(flipped, specs, coupling=coupling, world=world, task=task).errors)
    kn.tables[i, 0] ^= 1
    assert np.array_equal(evaluate(kn, batch, coupling, world).errors, simulate(net, specs, coupling=coupling, world=world, task=task).errors)


def test_evaluate_keeps_its_calls_apart():
    """The cached compiled entry (per network, batch, world and coupling objects) never mixes calls up:
    batches, networks and worlds alternated, a strided trial selection, new objects in place of old ones."""
    task = TaskConfig(steps=40, clap_range=(10, 30))
    coupling = Coupling()
    worlds = (WorldConfig(), WorldConfig(sensor_noise=0.1))
    nets = [random_network(20, 3, rng=s) for s in (1, 2)]
    specs = [make_trials(n, task, 20, n) for n in (30, 12)]
    fresh = {(a, b, c): simulate(nets[a], specs[b], coupling=coupling, world=worlds[c], task=task).errors
             for a in range(2) for b in range(2) for c in range(2)}
    for round_ in range(3):
        for (a, b, c), want in fresh.items():
            kn = kernel_network(nets[a], coupling)  # a new object every time: ids may be reused
            batch = batch_of(specs[b], 40, worlds[c], 0.5, 20)
            assert np.array_equal(evaluate(kn, batch, coupling, worlds[c]).errors, want), (round_, a, b, c)
            idx = np.arange(specs[b].__len__())[::3]  # a strided view
            sub = evaluate(kn, batch, coupling, worlds[c], trials=idx)
            assert np.array_equal(1.0 - (sub.sums[idx] * batch.coef[idx]).sum(axis=1), want[idx])


def test_evaluate_keeps_no_batch_alive():
    """The cached entries hold the network and the batch weakly: when a batch goes, its entry (and arrays) go."""
    import gc
    import weakref

    from sim import kernel

    task = TaskConfig(steps=20, clap_range=(5, 10))
    coupling, world = Coupling(), WorldConfig()
    kn = kernel_network(random_network(20, 3, rng=3), coupling)
    batch = batch_of(make_trials(10, task, 20, 3), 20, world, 0.5, 20)
    evaluate(kn, batch, coupling, world)
    kept = kernel.paper_task(coupling, world).__dict__["_kept"]
    assert any(e[1]() is batch for e in kept.values())
    gone = weakref.ref(batch.x)
    del batch
    gc.collect()
    assert gone() is None  # the batch's arrays were not kept by the cache
    assert all(e[1]() is not None for e in kept.values())


def test_evaluate_sees_tables_edited_in_place_between_calls():
    """A whole-batch evaluation keeps its arguments with its cached entry: the network's arrays are the same objects,
    so an entry flipped in place between two calls is seen by the second (as the design loop relies on)."""
    task = TaskConfig(steps=60, clap_range=(20, 40))
    coupling, world = Coupling(), WorldConfig()
    net = random_network(20, 3, rng=4)
    batch = batch_of(make_trials(12, task, 20, 4), 60, world, 0.5, 20)
    kn = kernel_network(net, coupling)
    before = evaluate(kn, batch, coupling, world).errors
    changed = 0
    for i, r in [(int(i), r) for i in kn.free[:5] for r in (0, 3, 6)]:
        kn.tables[i, r] ^= 1
        got = evaluate(kn, batch, coupling, world).errors
        copy = type(kn)(kn.regs.copy(), kn.k.copy(), kn.tables.copy(), kn.free.copy())  # a new object: a new entry
        assert np.array_equal(got, evaluate(copy, batch, coupling, world).errors), (i, r)
        kn.tables[i, r] ^= 1
        changed += not np.array_equal(got, before)
    assert changed > 0
    assert np.array_equal(evaluate(kn, batch, coupling, world).errors, before)


def test_the_cache_callbacks_survive_the_module_globals(monkeypatch):
    """At interpreter exit a module's globals may be gone (None) before the last batches die: the weak references'
    callbacks hold the cache's dict itself, so no 'Exception ignored' is printed then."""
    import gc
    import sys

    from sim import kernel
    from sim.tasks import composed

    task = TaskConfig(steps=20, clap_range=(5, 10))
    coupling, world = Coupling(), WorldConfig()
    kn = kernel_network(random_network(20, 3, rng=5), coupling)
    batch = batch_of(make_trials(4, task, 20, 5), 20, world, 0.5, 20)
    evaluate(kn, batch, coupling, world)
    entries = kernel.paper_task(coupling, world).__dict__["_kept"]
    assert any(e[1]() is batch for e in entries.values())
    raised = []
    monkeypatch.setattr(sys, "unraisablehook", raised.append)
    monkeypatch.setattr(composed, "_dropper", None)  # as at interpreter exit
    del batch
    gc.collect()
    assert raised == []
    assert all(e[1]() is not None for e in entries.values())  # and the batch's entry went from the dict


@pytest.mark.parametrize("seed", range(0, 60, 5))
def test_bound_rejects_only_when_the_mean_error_exceeds_it(seed):
    net, specs, coupling, world, task, batch, kn = prepared(seed)
    full = evaluate(kn, batch, coupling, world)
    m = full.mean_error
    n_steps = len(specs) * task.steps
    for b in (0.0, m - 0.3, m - 0.05, m - 0.01, m - 1e-6, m - 1e-12, m, m + 1e-12, m + 0.01, 1.0):
        ev = evaluate(kn, batch, coupling, world, bound=b)
        if ev.rejected:
            assert m > b
            assert ev.errors is None and ev.mean_error == math.inf and ev.steps_simulated <= n_steps
        if m <= b:
            assert not ev.rejected
            assert np.array_equal(ev.errors, full.errors) and ev.steps_simulated == n_steps
        if m > b + BOUND_MARGIN + 1e-9:
            assert ev.rejected  # at the latest at the end, when the lower bound is the exact error
    for b in (m, m + 0.1):  # read tracking under a bound that passes is complete
        ev = evaluate(kn, batch, coupling, world, bound=b, track_reads=True)
        assert not ev.rejected and np.array_equal(ev.reads, evaluate(kn, batch, coupling, world, track_reads=True).reads)


def test_bound_stops_early():
    task = TaskConfig(steps=200, clap_range=(80, 120))
    net = BooleanNetwork([()] * 7, [[0]] * 7)  # never moves: every score 0, E = 1
    specs = make_trials(70, task, 7, 0)
    coupling, world = Coupling(), WorldConfig()
    batch = batch_of(specs, 200, world, 0.5, 7)
    kn = kernel_network(net, coupling)
    assert evaluate(kn, batch, coupling, world).mean_error == 1.0
    ev = evaluate(kn, batch, coupling, world, bound=0.1)
    assert ev.rejected and ev.steps_simulated < 64 * 200  # stopped within the first word
    assert evaluate(kn, batch, coupling, world, bound=1.0).errors.tolist() == [1.0] * 70


# ----------------------------------------------------------------------------- the model behaves as docs/architecture.md says
def hand_controller():
    """Phototaxis / antiphototaxis by the light sector, the clap latched in nodes 7 and 8 (docs/architecture.md)."""
    code = Coupling().code_table
    by_bits = {tuple(int(b) for b in code[s]): s for s in range(1, 9)}
    photo = {1: (1, 1), 2: (1, 0), 3: (1, 0), 4: (1, 0), 5: (1, 0), 6: (0, 1), 7: (0, 1), 8: (0, 1)}
    anti = {1: (1, 0), 2: (0, 1), 3: (0, 1), 4: (0, 1), 5: (1, 1), 6: (1, 0), 7: (1, 0), 8: (1, 0)}
    regs = [()] * 5 + [(7, 1, 2, 3, 4)] * 2 + [(0, 8), (7, 0)]
    tabs = [[0]] * 5
    for wheel in (0, 1):
        t = []
        for row in range(32):
            s = by_bits.get(tuple((row >> (3 - b)) & 1 for b in range(4)))
            t.append(0 if s is None else (anti if row >> 4 else photo)[s][wheel])
        tabs.append(t)
    tabs += [[0, 1, 1, 1], [0, 1, 1, 1]]
    return BooleanNetwork(regs, tabs)


def test_hand_controller_reaches_the_papers_error_only_with_the_design_defaults():
    net = hand_controller()
    task = TaskConfig()
    specs = make_trials(30, task, 9, 1)
    e = simulate(net, specs, task=task).errors
    assert np.median(e) < 0.11  # the paper's best networks: median below 0.11
    assert np.median(simulate(net, specs, world=WorldConfig(speed=0.05), task=task).errors) > 0.25
    rnd = TaskConfig(start_state="random")
    assert np.median(simulate(net, make_trials(30, rnd, 9, 1), task=rnd).errors) > 0.25
    assert_same(*run_both(net, specs[:3], Coupling(), WorldConfig(), task))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_reference_equals_kernel_paper_size(seed):
    """Full paper setting: N = 20, K = 3, T = 1000, 30 trials, with noise on for odd seeds."""
    task = TaskConfig(start_state="random" if seed % 3 == 2 else "zeros")
    world = WorldConfig(sensor_noise=0.05, actuator_noise=0.05) if seed % 2 else WorldConfig()
    net = random_network(20, 3, rng=1000 + seed)
    specs = make_trials(30, task, 20, seed)
    assert_same(*run_both(net, specs, Coupling(), world, task))
