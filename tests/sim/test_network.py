"""sim.network: the Figure 1 network, clamped and asynchronous updates, random networks, bad input."""

from itertools import product

import numpy as np
import pytest

from logs.errors import BNRoboticsError, NetworkFormatError, ParameterError
from sim.network import BooleanNetwork, random_network

# The seed's Figure 1: x1 = x2 AND x3, x2 = x1 OR x3, x3 = x1 OR x2 (0-based: nodes 0, 1, 2)
AND = [0, 0, 0, 1]
OR = [0, 1, 1, 1]


@pytest.fixture
def fig1():
    return BooleanNetwork([(1, 2), (0, 2), (0, 1)], [AND, OR, OR])


def s(text):
    return [int(c) for c in text]


@pytest.mark.parametrize("before, after", [("001", "010"), ("010", "001"), ("000", "000"), ("111", "111")])
def test_figure1_steps(fig1, before, after):
    out = fig1.step(s(before))
    assert out.dtype == bool and out.shape == (3,)
    assert out.astype(int).tolist() == s(after)


def test_figure1_all_states_against_the_formulas(fig1):
    for x1, x2, x3 in product((0, 1), repeat=3):
        assert fig1.step([x1, x2, x3]).astype(int).tolist() == [x2 & x3, x1 | x3, x1 | x2]


def test_figure1_trajectory_cycles(fig1):
    traj = fig1.simulate([0, 0, 1], 4).astype(int).tolist()
    assert traj == [[0, 0, 1], [0, 1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]]


def test_row_convention_first_regulator_is_most_significant():
    # node 0 reads (2, 1); its only 1 is at row 2 = 0b10: x[2] = 1, x[1] = 0
    net = BooleanNetwork([(2, 1), (), ()], [[0, 0, 1, 0], [0], [1]])
    assert net.row(0, [0, 0, 1]) == 2 and net.row(0, [0, 1, 0]) == 1
    assert net.step([0, 0, 1]).astype(int).tolist() == [1, 0, 1]
    assert net.step([0, 1, 0]).astype(int).tolist() == [0, 0, 1]
    assert net.step([0, 1, 1]).astype(int).tolist() == [0, 0, 1]


def test_clamped_update_reads_the_clamped_state(fig1):
    # 000 with x3 clamped to 1: read from 001 -> x1 = 0 & 1 = 0, x2 = 0 | 1 = 1; x3 stays 1
    assert fig1.step([0, 0, 0], clamped={2: 1}).astype(int).tolist() == [0, 1, 1]
    # 111 with x1 clamped to 0: read from 011 -> x2 = 0 | 1 = 1, x3 = 0 | 1 = 1
    assert fig1.step([1, 1, 1], clamped={0: 0}).astype(int).tolist() == [0, 1, 1]
    # a clamped trajectory keeps the clamp in every row
    traj = fig1.simulate([1, 0, 0], 3, clamped={1: 0}).astype(int)
    assert (traj[:, 1] == 0).all()
    assert traj.tolist() == [[1, 0, 0], [0, 0, 1], [0, 0, 0], [0, 0, 0]]


def test_in_degree_zero_nodes_are_constants():
    net = BooleanNetwork([(), (), (0, 1)], [[1], [0], [0, 1, 1, 0]])
    assert net.in_degrees.tolist() == [0, 0, 2]
    assert net.step([0, 1, 0]).astype(int).tolist() == [1, 0, 1]
    assert net.step([1, 0, 1]).astype(int).tolist() == [1, 0, 1]


# ----------------------------------------------------------------------------- asynchronous updates
def sequential(net, state, order, clamped=None):
    x = np.array(state, dtype=bool)
    for j, v in (clamped or {}).items():
        x[j] = bool(v)
    for i in order:
        x[i] = bool(net.tables[i][net.row(int(i), x)])
    return x


def test_random_order_is_a_sequential_update_in_a_seeded_permutation():
    net = random_network(12, 3, rng=4)
    g = np.random.default_rng(1)
    for seed in range(30):
        state = g.integers(0, 2, 12)
        perm = np.random.default_rng(seed).permutation(np.arange(12))
        got = net.async_step(state, seed, mode="random_order")
        assert got.tolist() == sequential(net, state, perm).tolist()
        assert net.async_step(state, np.random.default_rng(seed)).tolist() == got.tolist()  # default mode


def test_random_order_with_clamps_never_updates_clamped_nodes():
    net = random_network(10, 2, rng=2)
    clamped = {0: 1, 3: 0}
    free = np.array([i for i in range(10) if i not in clamped])
    for seed in range(20):
        state = np.random.default_rng(100 + seed).integers(0, 2, 10)
        perm = np.random.default_rng(seed).permutation(free)
        got = net.async_step(state, seed, clamped=clamped)
        assert got[0] and not got[3]
        assert got.tolist() == sequential(net, state, perm, clamped).tolist()


def test_figure1_sequential_order_by_hand(fig1):
    # order (0, 1, 2) from 001: x1 = 0&1 = 0 -> 001; x2 = 0|1 = 1 -> 011; x3 = 0|1 = 1 -> 011
    assert sequential(fig1, [0, 0, 1], [0, 1, 2]).astype(int).tolist() == [0, 1, 1]
    # order (2, 1, 0) from 001: x3 = 0|0 = 0 -> 000; x2 = 0 -> 000; x1 = 0 -> 000
    assert sequential(fig1, [0, 0, 1], [2, 1, 0]).astype(int).tolist() == [0, 0, 0]
    seen = {tuple(fig1.async_step([0, 0, 1], seed).astype(int)) for seed in range(40)}
    # the six orders from 001 give 011 (0,1,2), 000 (2,..), (0,2,1) and 111 (1,0,2), (1,2,0)
    assert seen == {(0, 1, 1), (0, 0, 0), (1, 1, 1)}


def test_random_node_changes_at_most_one_node_and_is_the_drawn_one():
    net = random_network(15, 3, rng=7)
    g = np.random.default_rng(3)
    changed_any = 0
    for seed in range(200):
        state = g.integers(0, 2, 15).astype(bool)
        got = net.async_step(state, seed, mode="random_node")
        diff = np.flatnonzero(got != state)
        assert diff.size <= 1
        node = int(np.random.default_rng(seed).integers(15, size=1)[0])
        expect = state.copy()
        expect[node] = bool(net.tables[node][net.row(node, state)])
        assert got.tolist() == expect.tolist()
        changed_any += diff.size
    assert changed_any > 0


def test_async_determinism_and_variety():
    net = random_network(20, 3, rng=0)
    state = np.random.default_rng(0).integers(0, 2, 20)
    for mode in ("random_order", "random_node"):
        a = [net.async_step(state, 11, mode=mode).tolist() for _ in range(3)]
        assert a[0] == a[1] == a[2]
        outs = {tuple(net.async_step(state, seed, mode=mode)) for seed in range(50)}
        assert len(outs) > 1
    # a Generator is consumed: successive calls with the same generator continue the stream
    g = np.random.default_rng(5)
    p1 = np.random.default_rng(5).permutation(np.arange(20))
    p2 = np.random.default_rng(5)
    p2.permutation(np.arange(20))
    p2 = p2.permutation(np.arange(20))
    assert net.async_step(state, g).tolist() == sequential(net, state, p1).tolist()
    assert net.async_step(state, g).tolist() == sequential(net, state, p2).tolist()


def test_async_all_clamped_returns_the_clamped_state(fig1):
    assert fig1.async_step([0, 0, 0], 0, clamped={0: 1, 1: 1, 2: 0}).astype(int).tolist() == [1, 1, 0]


# ----------------------------------------------------------------------------- random networks
@pytest.mark.parametrize("n, k", [(20, 3), (7, 1), (12, 2), (33, 4), (5, 4), (3, 0)])
def test_random_network_structure(n, k):
    net = random_network(n, k, rng=n * 10 + k)
    assert net.n == n
    assert net.in_degrees.tolist() == [k] * n
    for i, regs in enumerate(net.regulators):
        assert len(set(regs)) == k and i not in regs
        assert all(0 <= j < n for j in regs)
        assert net.tables[i].size == 2**k and net.tables[i].dtype == np.uint8
        assert set(net.tables[i].tolist()) <= {0, 1}
    assert net.names == tuple(f"x{i + 1}" for i in range(n))


def test_random_network_defaults_are_the_papers():
    net = random_network(rng=0)
    assert net.n == 20 and net.in_degrees.tolist() == [3] * 20
    assert all(i not in r for i, r in enumerate(net.regulators))


def test_random_network_bias():
    assert all(t.sum() == 0 for t in random_network(20, 3, bias=0.0, rng=1).tables)
    assert all(t.sum() == 8 for t in random_network(20, 3, bias=1.0, rng=1).tables)
    big = random_network(200, 4, rng=2)
    frac = np.mean(np.concatenate(big.tables))
    assert 0.45 < frac < 0.55
    skew = random_network(200, 4, bias=0.2, rng=2)
    assert 0.15 < np.mean(np.concatenate(skew.tables)) < 0.25


def test_random_network_self_loops_allowed_when_asked():
    nets = [random_network(4, 4, self_loops=True, rng=s) for s in range(3)]
    for net in nets:
        assert all(sorted(r) == [0, 1, 2, 3] for r in net.regulators)  # k = n: every node, itself included


def test_random_network_determinism():
    assert random_network(20, 3, rng=42) == random_network(20, 3, rng=42)
    assert random_network(20, 3, rng=42) == random_network(20, 3, rng=np.random.default_rng(42))
    assert random_network(20, 3, rng=42) != random_network(20, 3, rng=43)
    a, b = random_network(20, 3, rng=42), random_network(20, 3, rng=43)
    assert a.regulators != b.regulators


def test_random_network_roles():
    net = random_network(20, 3, rng=0, inputs=(0, 1, 2, 3, 4), outputs=(5, 6))
    assert net.inputs == (0, 1, 2, 3, 4) and net.outputs == (5, 6)


# ----------------------------------------------------------------------------- helpers & copies
def test_copies_and_flips(fig1):
    f = fig1.flipped(0, 3)
    assert f.tables[0].tolist() == [0, 0, 0, 0] and fig1.tables[0].tolist() == AND
    assert f != fig1 and f.flipped(0, 3) == fig1
    r = fig1.with_roles(inputs=[0], outputs=[2])
    assert r.inputs == (0,) and r.outputs == (2,) and r.regulators == fig1.regulators
    t = fig1.with_tables([OR, OR, AND])
    assert t.tables[2].tolist() == AND
    with pytest.raises(ValueError):
        fig1.tables[0][0] = 1  # tables are read-only


def test_padded_arrays():
    net = BooleanNetwork([(1, 2), (), (0,)], [AND, [1], [1, 0]])
    regs, k, tabs = net.padded()
    assert regs.tolist() == [[1, 2], [0, 0], [0, 0]]
    assert k.tolist() == [2, 0, 1]
    assert tabs.tolist() == [AND, [1, 0, 0, 0], [1, 0, 0, 0]]


def test_repr_and_equality(fig1):
    assert repr(fig1) == "BooleanNetwork(n=3, k=2, inputs=[], outputs=[])"
    assert fig1 == BooleanNetwork([(1, 2), (0, 2), (0, 1)], [AND, OR, OR])
    assert fig1 != BooleanNetwork([(1, 2), (0, 2), (0, 1)], [AND, OR, OR], names=["a", "b", "c"])
    assert fig1 != BooleanNetwork([(2, 1), (0, 2), (0, 1)], [AND, OR, OR])


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "regs, tables, kwargs, pattern",
    [
        ([(1, 2), (0,), ()], [AND, [0, 1, 1], [0]], {}, r"The truth table of node 1 must have 2\*\*k = 2 entries \(k = 1 regulators\); got 3\."),
        ([(1, 2), (0,)], [AND], {}, r"The 'tables' parameter must have one table per node \(2\); got 1\."),
        ([(1, 5), (0,)], [AND, [0, 1]], {}, r"Regulator index of node 0 must be in \[0, 1\]; got 5\."),
        ([(1, 2), (0,)], [AND, [0, 1]], {}, r"Regulator index of node 0 must be in \[0, 1\]; got 2\."),
        ([(1, -1), (0,)], [AND, [0, 1]], {}, r"Regulator index of node 0 must be in \[0, 1\]; got -1\."),
        ([(0, 1), (0,)], [AND, [0, 1]], {"allow_self_loops": False}, r"Node 0 regulates itself, but self-loops are forbidden\."),
        ([(1, 1), (0,)], [AND, [0, 1]], {}, r"The regulators of node 0 must be distinct; got \[1, 1\]\."),
        ([("a",), (0,)], [[0, 1], [0, 1]], {}, r"The regulators of node 0 must be a sequence of ints; got \('a',\)\."),
        ([(1,), (0,)], [[0, 2], [0, 1]], {}, r"The truth table of node 0 must hold only 0 and 1; got \[0, 2\]\."),
        ([(1,), (0,)], [[0, 1], [0, 1]], {"names": ["a"]}, r"The 'names' parameter must have 2 entries; got 1\."),
        ([(1,), (0,)], [[0, 1], [0, 1]], {"names": ["a", "a"]}, r"The 'names' parameter must not repeat a name\."),
        ([(1,), (0,)], [[0, 1], [0, 1]], {"inputs": [2]}, r"The 'inputs' node index must be in \[0, 1\]; got 2\."),
        ([(1,), (0,)], [[0, 1], [0, 1]], {"outputs": [-1]}, r"The 'outputs' node index must be in \[0, 1\]; got -1\."),
    ],
)
def test_bad_networks(regs, tables, kwargs, pattern):
    with pytest.raises(NetworkFormatError, match=pattern) as info:
        BooleanNetwork(regs, tables, **kwargs)
    assert isinstance(info.value, ValueError) and isinstance(info.value, BNRoboticsError)


def test_self_loops_allowed_by_default():
    net = BooleanNetwork([(0,)], [[1, 0]])
    assert net.step([1]).tolist() == [False]


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"bias": 2}, r"The 'bias' parameter must be in \[0, 1\]; got 2\."),
        ({"bias": -0.5}, r"The 'bias' parameter must be in \[0, 1\]; got -0\.5\."),
        ({"n": 0}, r"The 'n' parameter must be a positive int; got 0\."),
        ({"n": 4, "k": 4}, r"The 'k' parameter must be an int in \[0, 3\] for n=4; got 4\."),
        ({"k": -1}, r"The 'k' parameter must be an int in \[0, 16\] for n=20; got -1\."),
        ({"rng": -3}, r"The 'rng' parameter must be a numpy Generator, a non-negative int seed or None; got -3\."),
        ({"rng": "seed"}, r"The 'rng' parameter must be"),
    ],
)
def test_bad_random_network_parameters(kwargs, pattern):
    with pytest.raises(ParameterError, match=pattern) as info:
        random_network(**kwargs)
    assert isinstance(info.value, ValueError) and isinstance(info.value, BNRoboticsError)


def test_bad_state_and_mode(fig1):
    with pytest.raises(ParameterError, match=r"The 'state' parameter must have 3 entries; got 2\."):
        fig1.step([0, 1])
    with pytest.raises(ParameterError, match=r"The 'mode' parameter must be 'random_order' or 'random_node'; got 'all'\."):
        fig1.async_step([0, 0, 0], 0, mode="all")
