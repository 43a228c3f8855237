"""Standard graph and table files: networkx node-link JSON, GraphML with label/weight, CSV bit strings as text, scipy intervals."""

from __future__ import annotations

import json
import shutil
import subprocess

import networkx as nx
import pandas as pd
import pytest
from scipy import stats

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.network import random_network
from bnanalysis.attractors import synchronous_landscape
from bnanalysis.landscape import read_attractors_csv, write_attractors_csv
from bnanalysis.measures import attractor_robustness
from bnanalysis.run_analysis import analyze
from bnanalysis.sampling import clopper_pearson_interval, proportion_interval, wilson_interval
from bnanalysis.tables import read_table_csv, write_table_csv
from bnanalysis.transitions import perturbation_graph, read_transition_json, transition_graph, write_transition_graphml, write_transition_json


@pytest.fixture(scope="module")
def land():
    return synchronous_landscape(random_network(11, 3, rng=21), Coupling(), words="possible", autonomous=True)


def test_node_link_json_reads_back_in_plain_networkx_as_a_directed_multigraph(land, tmp_path):
    g = transition_graph(land)
    write_transition_json(g, tmp_path / "t.json")
    d = json.loads((tmp_path / "t.json").read_text())
    assert d["format"] == "bnrobotics.transitions" and d["directed"] is True and d["multigraph"] is True
    h = nx.node_link_graph(d)  # networkx defaults, nothing of ours
    assert isinstance(h, nx.MultiDiGraph) and h.is_directed()
    assert set(h.nodes) == {f"{w}:{a}" for w, a in g.nodes}
    assert h.number_of_edges() == g.number_of_edges()
    for (w, a), (v, b), k, attrs in g.edges(keys=True, data=True):
        assert h.edges[f"{w}:{a}", f"{v}:{b}", k] == attrs
    for (w, a), attrs in g.nodes(data=True):
        assert h.nodes[f"{w}:{a}"] == attrs
    assert h.graph == g.graph
    # and our reader gives back the very graph
    r = read_transition_json(tmp_path / "t.json")
    assert nx.utils.graphs_equal(g, r) and all(r.edges[e] == g.edges[e] for e in g.edges(keys=True))


def test_graphml_has_label_on_nodes_and_weight_on_edges(land, tmp_path):
    g = transition_graph(land)
    write_transition_graphml(g, tmp_path / "t.graphml")
    # GraphML has no multigraph flag: networkx returns a multigraph when asked (edge ids are the keys)
    h = nx.read_graphml(tmp_path / "t.graphml", force_multigraph=True)
    assert h.is_directed() and h.is_multigraph()
    for (w, a), attrs in g.nodes(data=True):
        label = h.nodes[f"{w}:{a}"]["label"]
        assert label == f"{w}:{a} {attrs['behaviour']}"
    for (w, a), (v, b), k, attrs in g.edges(keys=True, data=True):
        e = h.edges[f"{w}:{a}", f"{v}:{b}", k]
        assert e["weight"] == attrs["fraction"] == attrs["weight"]
    # the weights out of one attractor for one input change sum to 1
    sums = {}
    for u, _, attrs in h.edges(data=True):
        sums[u, attrs["u_prime"]] = sums.get((u, attrs["u_prime"]), 0.0) + attrs["weight"]
    assert sums and all(s == pytest.approx(1.0) for s in sums.values())
    bad = '{"format": "bnrobotics.transitions", "version": 2, "directed": false, "multigraph": false, "graph": {}, "nodes": [], "edges": []}'
    (tmp_path / "u.json").write_text(bad)
    with pytest.raises(ParameterError, match="must be a directed multigraph"):
        read_transition_json(tmp_path / "u.json")


def test_perturbation_graph_of_figure1(fig1):
    # attractors #0 = 000, #1 = (010 001), #2 = 111; flipping x1 of 000 gives 100 -> 011 -> 111,
    # flipping x2 or x3 lands on the 2-cycle itself
    g = perturbation_graph(synchronous_landscape(fig1))
    w = {(a[1], b[1]): d["weight"] for a, b, d in g.edges(data=True)}
    assert w[0, 1] == pytest.approx(2 / 3) and w[0, 2] == pytest.approx(1 / 3) and (0, 0) not in w
    assert g.nodes["", 0]["label"] == "#0" and g.graph["kind"] == "perturbations"
    # the self-loops are the robustness of measures.attractor_robustness
    rob = attractor_robustness(synchronous_landscape(fig1)).set_index("attractor")["robustness"]
    for a in (0, 1, 2):
        assert w.get((a, a), 0.0) == pytest.approx(rob[a])
    for a in (0, 1, 2):
        assert sum(v for (x, _), v in w.items() if x == a) == pytest.approx(1.0)


def test_analyze_autonomous_writes_graphml(tmp_path):
    net = random_network(9, 2, rng=4)
    res = analyze(net, None, tmp_path, autonomous=True)
    h = nx.read_graphml(tmp_path / "perturbations.graphml")
    assert h.number_of_nodes() == len(res.landscape.autonomous.attractors)
    assert all("label" in d for _, d in h.nodes(data=True)) and all("weight" in d for *_, d in h.edges(data=True))
    assert nx.node_link_graph(json.loads((tmp_path / "perturbations.json").read_text())).is_multigraph()


def test_attractor_csv_bit_strings_read_back_as_strings_with_pandas_defaults(land, tmp_path):
    write_attractors_csv(land, tmp_path / "attractors.csv")
    df = pd.read_csv(tmp_path / "attractors.csv")  # pandas defaults
    t = land.table()
    words = df["word"].fillna("")
    assert words.map(type).eq(str).all() and df["states"].map(type).eq(str).all() and df["outputs"].map(type).eq(str).all()
    assert list(words) == ["b" + w if w else "" for w in t["word"]]
    assert df.loc[0, "states"].split(" ")[0] == "b" + t.loc[0, "states"].split(" ")[0]
    # our reader strips the marker; the landscape accepts both spellings
    back = read_attractors_csv(tmp_path / "attractors.csv")
    assert list(back["word"]) == list(t["word"]) and list(back["states"]) == list(t["states"]) and list(back["outputs"]) == list(t["outputs"])
    assert land[df.loc[0, "word"]] is land[t.loc[0, "word"]]
    pd.testing.assert_frame_equal(back.drop(columns=["ci_low", "ci_high", "weak_basin_size", "weak_basin_fraction"]),
                                  t.drop(columns=["ci_low", "ci_high", "weak_basin_size", "weak_basin_fraction"]), check_dtype=False)


def test_table_csv_round_trip_keeps_other_columns(tmp_path):
    df = pd.DataFrame({"word": ["00001", "10110", ""], "clap_word": ["10001", "10110", "00000"], "phases": ["0 1", "2", "0"],
                       "behaviour": ["forward", "still", "pivot left"], "n": [1, 2, 3]})
    write_table_csv(df, tmp_path / "x.csv")
    raw = pd.read_csv(tmp_path / "x.csv")
    assert list(raw["clap_word"]) == ["b10001", "b10110", "b00000"] and list(raw["n"]) == [1, 2, 3]
    pd.testing.assert_frame_equal(read_table_csv(tmp_path / "x.csv", dtype={"phases": str}), df)


@pytest.mark.skipif(shutil.which("Rscript") is None, reason="R (Rscript) is not installed")
def test_r_reads_bit_strings_as_character(land, tmp_path):
    write_attractors_csv(land, tmp_path / "attractors.csv")
    code = (f'd <- read.csv("{tmp_path / "attractors.csv"}"); '
            'cat(class(d$word), class(d$states), class(d$outputs), d$word[1], sep="\\n")')
    out = subprocess.run(["Rscript", "-e", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["character", "character", "character", "b" + land.table().loc[0, "word"]]


def test_proportion_intervals_are_scipys():
    for k, n in ((0, 10), (3, 30), (30, 100), (10, 10)):
        r = stats.binomtest(k, n)
        assert wilson_interval(k, n) == pytest.approx(tuple(r.proportion_ci(0.95, method="wilson")))
        assert clopper_pearson_interval(k, n, 0.9) == pytest.approx(tuple(r.proportion_ci(0.9, method="exact")))
    assert proportion_interval(3, 30, interval="clopper-pearson") == clopper_pearson_interval(3, 30)
    with pytest.raises(ParameterError, match=r"The 'k' parameter must be an int in \[0, 10\]; got 11."):
        proportion_interval(11, 10)
    with pytest.raises(ParameterError, match=r"The 'interval' parameter must be one of \['wilson', 'clopper-pearson'\]; got 'exact'."):
        proportion_interval(1, 10, interval="exact")
