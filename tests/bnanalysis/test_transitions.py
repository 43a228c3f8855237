"""Input-driven transitions: fractions, re-simulation with BooleanNetwork.step, clap, files."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.network import random_network
from bnanalysis.asynchronous import asynchronous_landscape
from bnanalysis.attractors import synchronous_landscape
from bnanalysis.sampling import SamplingOptions
from bnanalysis.state_space import int_to_state, parse_word
from bnanalysis.transitions import (
    clap_transitions,
    read_transition_graphml,
    read_transition_json,
    transition_graph,
    transition_table,
    write_transition_graphml,
    write_transition_json,
)



def to_int(bits) -> int:
    """State int of a bit array (bit i = node i)."""
    return int(sum(1 << i for i, b in enumerate(bits) if b))

C = Coupling()


def _settle(net, state, word, cycles):
    """Iterate under word until a state of a known cycle; return (cycle index, steps)."""
    clamped = dict(zip(C.input_nodes, word))
    s = np.array(state, bool)
    for k, _ in enumerate(s):
        s[k] = clamped.get(k, s[k])
    steps = 0
    while True:
        x = to_int(s)
        for i, cyc in enumerate(cycles):
            if x in cyc:
                return i, steps
        s = net.step(s, clamped)
        steps += 1


@pytest.fixture(scope="module")
def land():
    return synchronous_landscape(random_network(11, 3, rng=21), C, autonomous=False)


def test_fractions_sum_to_one_per_attractor_and_input_change(land):
    for changes in ("possible", "all"):
        g = transition_graph(land, changes=changes)
        sums = {}
        for a, b, d in g.edges(data=True):
            assert d["u"] == a[0] and d["u_prime"] == b[0] and d["u"] != d["u_prime"]
            sums[a, d["u_prime"]] = sums.get((a, d["u_prime"]), 0.0) + d["fraction"]
        words = [w for w, wl in land.words.items() if wl.possible or changes == "all"]
        n_att = {w: len(land[w]) for w in words}
        assert len(sums) == sum(n_att[w] * (len(words) - 1) for w in words)
        assert all(abs(s - 1) < 1e-12 for s in sums.values())


def test_transitions_agree_with_resimulation(land):
    g = transition_graph(land)
    rng = np.random.default_rng(0)
    edges = list(g.edges(data=True))
    for i in rng.choice(len(edges), size=40, replace=False):
        (u, a), (v, b), d = edges[i]
        A = land[u][a]
        cycles = [set(x.states) for x in land[v]]
        phases = [int(p) for p in d["phases"].split()]
        ts = []
        for p in phases:
            got, steps = _settle(land.network, int_to_state(A.states[p], 11), parse_word(v, 5), cycles)
            assert got == b
            ts.append(steps)
        assert d["transient_min"] == min(ts) and d["transient_max"] == max(ts)
        assert d["transient_mean"] == pytest.approx(np.mean(ts))
        assert d["fraction"] == pytest.approx(len(phases) / A.period)


def test_node_attributes(land):
    g = transition_graph(land)
    for (w, i), d in g.nodes(data=True):
        a = land[w][i]
        assert d["period"] == a.period and d["basin_size"] == a.basin_size and d["behaviour"] == a.behaviour
        assert d["states"] == " ".join(a.state_strings(11)) and d["possible"]


def test_clap_transitions_agree_with_resimulation(land):
    df = clap_transitions(land)
    assert set(df["word"]) == {w for w, wl in land.words.items() if wl.possible and w[0] == "0"}
    assert (df["clap_word"] == "1" + df["word"].str[1:]).all()
    sums = df.groupby(["word", "attractor"])["fraction"].sum()
    assert np.allclose(sums, 1.0)
    net = land.network
    for _, row in df.iterrows():
        A = land[row["word"]][row["attractor"]]
        u, u1 = parse_word(row["word"], 5), parse_word(row["clap_word"], 5)
        cycles = [set(x.states) for x in land[row["word"]]]
        for p in (int(x) for x in row["phases"].split()):
            s = net.step(int_to_state(A.states[p], 11), dict(zip(C.input_nodes, u1)))  # the clap step
            got, steps = _settle(net, s, u, cycles)
            assert got == row["attractor_after"]
            assert row["transient_min"] <= steps <= row["transient_max"]
        assert row["switched"] == (row["attractor_after"] != row["attractor"])


def test_longer_clap_and_errors(land):
    assert len(clap_transitions(land, duration=3)) > 0
    with pytest.raises(ParameterError, match=r"The 'duration' parameter must be a positive int; got 0."):
        clap_transitions(land, duration=0)
    with pytest.raises(ParameterError, match=r"The 'sound' parameter must be a position in the word, in \[0, 4\]; got 5."):
        clap_transitions(land, sound=5)
    with pytest.raises(ParameterError, match=r"needs a synchronous landscape; got update='asynchronous'"):
        transition_graph(asynchronous_landscape(random_network(8, 2, rng=0), C))
    with pytest.raises(ParameterError, match=r"needs input nodes; the landscape has none"):
        transition_graph(synchronous_landscape(random_network(5, 2, rng=0)))
    with pytest.raises(ParameterError, match=r"The 'changes' parameter must be 'possible' or 'all'; got 'some'."):
        transition_graph(land, changes="some")


def test_sampled_landscape_transitions_sum_to_one():
    net = random_network(12, 3, rng=2)
    land = synchronous_landscape(net, C, words="possible", autonomous=False, method="sample", rng=0,
                                 sampling=SamplingOptions(n_samples=300))
    g = transition_graph(land)
    sums = {}
    for a, _, d in g.edges(data=True):
        sums[a, d["u_prime"]] = sums.get((a, d["u_prime"]), 0.0) + d["fraction"]
    assert np.allclose(list(sums.values()), 1.0)


def test_graphml_and_json_round_trips(land, tmp_path):
    g = transition_graph(land)
    write_transition_graphml(g, tmp_path / "t.graphml")
    write_transition_json(g, tmp_path / "t.json")
    for h in (read_transition_graphml(tmp_path / "t.graphml"), read_transition_json(tmp_path / "t.json")):
        assert isinstance(h, nx.MultiDiGraph)
        assert nx.utils.graphs_equal(g, h)
        assert all(g.edges[e] == h.edges[e] for e in g.edges(keys=True))
        assert all(g.nodes[v] == h.nodes[v] for v in g)
    t = transition_table(g)
    assert len(t) == g.number_of_edges() and t["fraction"].between(0, 1).all()
