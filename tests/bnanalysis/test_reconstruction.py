"""Reconstruction of hand-simulated runs (BooleanNetwork.step with clamped inputs)."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.network import random_network
from bnanalysis.attractors import synchronous_landscape
from bnanalysis.reconstruction import reconstruct
from bnanalysis.state_space import state_string, word_string



def to_int(bits) -> int:
    """State int of a bit array (bit i = node i)."""
    return int(sum(1 << i for i, b in enumerate(bits) if b))

C = Coupling()


def _run(net, words, s0=None):
    s = np.zeros(net.n, bool) if s0 is None else np.array(s0, bool)
    out = []
    for w in words:
        s = net.step(s, dict(zip(C.input_nodes, w)))
        out.append(s)
    return np.array(out, np.uint8)


def _words(T, seed, clap=None):
    rng = np.random.default_rng(seed)
    sector = (np.cumsum(rng.integers(-1, 2, size=T)) % 8) + 1
    # hold each sector for a few steps so the run can settle
    sector = np.repeat(sector[: (T + 5) // 6], 6)[:T]
    return np.array([C.word(int(t == clap), int(k)) for t, k in enumerate(sector)], np.uint8)


@pytest.fixture(scope="module")
def net():
    return random_network(12, 3, rng=8)


def test_reconstruction_is_consistent_with_the_landscape(net):
    words = _words(300, 1, clap=150)
    states = _run(net, words)
    rec = reconstruct(net, C, states, words, initial_state=np.zeros(12))
    st = rec.steps
    assert len(st) == 300 and st["consistent"].all()
    land = rec.landscape
    for t in range(300):
        row = st.iloc[t]
        assert row["word"] == word_string(words[t]) and row["state"] == state_string(to_int(states[t]), 12)
        wl = land[row["word"]]
        A = wl[row["attractor"]]
        # follow the dynamics under this step's word: reaches A after 'distance' steps
        s = states[t].astype(bool)
        for _ in range(row["distance"]):
            s = net.step(s, dict(zip(C.input_nodes, words[t])))
        assert to_int(s) in A.states
        assert row["on_attractor"] == (row["distance"] == 0)
        if row["on_attractor"]:
            assert A.states[row["phase"]] == to_int(states[t])
        assert row["move"] == {(1, 1): "forward", (0, 1): "pivot left", (1, 0): "pivot right", (0, 0): "still"}[
            (int(states[t][5]), int(states[t][6]))]
    # distances fall by one per step while the word stays, until the attractor
    same = (st["word"].values[1:] == st["word"].values[:-1]) & (st["distance"].values[:-1] > 0)
    assert (st["distance"].values[1:][same] == st["distance"].values[:-1][same] - 1).all()


def test_attractor_changes_are_caused_by_input_changes(net):
    words = _words(300, 2, clap=100)
    rec = reconstruct(net, C, _run(net, words), words)
    st, ch = rec.steps, rec.changes
    key = list(zip(st["word"], st["attractor"]))
    expected = [t for t in range(1, 300) if key[t] != key[t - 1]]
    assert ch["step"].tolist() == expected
    assert (ch["cause"] == "input change").all()
    assert (ch["input_change"] == ch["word_before"] + "->" + ch["word_after"]).all()
    clap = ch[ch["step"] == 100]
    assert len(clap) == 1 and clap["word_after"].item()[0] == "1"


def test_perturbed_state_is_flagged(net):
    words = _words(60, 3)
    states = _run(net, words)
    states[30, 9] ^= 1  # a free node flipped in the log
    rec = reconstruct(net, C, states, words)
    cons = rec.steps["consistent"]
    assert not cons.iloc[30]  # the flipped state is not the successor of step 29
    assert cons.drop(index=[0, 30, 31]).all()  # step 31 follows the unflipped state, so may or may not match
    ch = rec.changes
    assert set(ch.loc[ch["cause"] == "state perturbation", "step"]) <= {30, 31}
    assert pd_isna(rec.steps["consistent"].iloc[0])


def pd_isna(x):
    import pandas as pd

    return bool(pd.isna(x))


def test_empirical_graph_and_cycles(net):
    words = np.array([C.word(0, 3)] * 80, np.uint8)  # constant word: the run ends on a cycle
    states = _run(net, words)
    rec = reconstruct(net, C, states, words)
    g = rec.graph
    codes = [to_int(s) for s in states]
    assert set(g.nodes) == set(codes)
    for a, b in zip(codes, codes[1:]):
        assert g.has_edge(a, b) and g.edges[a, b]["word"] == word_string(C.word(0, 3))
    assert sum(d["count"] for _, _, d in g.edges(data=True)) == 79
    A = rec.landscape[word_string(C.word(0, 3))][rec.steps["attractor"].iloc[-1]]
    assert [sorted(c) for c in rec.cycles] == [sorted(A.states)]
    assert rec.cycles[0][0] == min(A.states)
    tab = rec.cycles_table()
    assert tab["length"].tolist() == [A.period]
    assert nx.is_directed_acyclic_graph(g) is (A.period == 0)


def test_trials_and_given_landscape(net):
    words = np.stack([_words(50, 4), _words(50, 5)])
    states = np.stack([_run(net, words[0]), _run(net, words[1])])
    land = synchronous_landscape(net, C, autonomous=False)
    rec = reconstruct(net, C, states, words, landscape=land, steps=np.arange(1, 51))
    assert rec.steps["trial"].tolist() == [0] * 50 + [1] * 50
    assert rec.steps["step"].tolist() == list(range(1, 51)) * 2
    one = reconstruct(net, C, states[1], words[1])
    assert rec.steps[rec.steps.trial == 1]["attractor"].tolist() == one.steps["attractor"].tolist()


def test_bad_input_errors(net):
    words = _words(20, 6)
    states = _run(net, words)
    bad = states.copy()
    bad[7, 2] ^= 1
    with pytest.raises(ParameterError) as e:
        reconstruct(net, C, bad, words)
    assert str(e.value) == (
        f"The state at step 7 has input nodes {word_string(bad[7, :5])} but the word clamped at that step is "
        f"{word_string(words[7])}; 'states' must be the network state after each step's update."
    )
    with pytest.raises(ParameterError, match=r"The 'states' parameter must have shape \(n_steps, 12\)"):
        reconstruct(net, C, states[:, :10], words)
    with pytest.raises(ParameterError, match=r"must cover the same steps; got \(1, 20\) and \(1, 19\)"):
        reconstruct(net, C, states, words[:19])
    with pytest.raises(ParameterError, match=r"was computed for a different network than 'net'"):
        reconstruct(net, C, states, words, landscape=synchronous_landscape(random_network(12, 3, rng=9), C))
    with pytest.raises(ParameterError, match=r"lacks the words \['00001'\]"):
        w1 = np.array([C.word(0, 1)] * 5, np.uint8)
        reconstruct(net, C, _run(net, w1), w1, landscape=synchronous_landscape(net, C, words=["00000"]))
    with pytest.raises(ParameterError, match=r"must hold only 0 and 1"):
        reconstruct(net, C, states * 2, words)
