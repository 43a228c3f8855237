"""bnanalysis.run_analysis under update schemes: the synchronous assumption is stated, the asynchronous
landscape is used for networks designed asynchronously."""

from __future__ import annotations

import json

import numpy as np

from bnanalysis.asynchronous import asynchronous_landscape
from bnanalysis.landscape import read_landscape_json
from bnanalysis.run_analysis import analyze, design_update
from sim.coupling import Coupling
from sim.network import random_network
from sim.update import UpdateScheme


def net_with(update: UpdateScheme | None, n=12, seed=3):
    c = Coupling()
    net = random_network(n, 2, rng=seed, inputs=c.input_nodes, outputs=c.output_nodes)
    if update is not None:
        net.metadata["update"] = update.to_dict()
    return net, c


def test_synchronous_design_says_the_landscape_assumes_it(tmp_path):
    net, c = net_with(None)
    res = analyze(net, c, tmp_path)
    d = json.loads((tmp_path / "analysis.json").read_text())
    assert d["update"] == UpdateScheme().to_dict() and d["landscape_update"] == "synchronous"
    assert "landscape.json" in d["assumes_synchronous"] and "transitions.json" in d["assumes_synchronous"]
    assert d["asynchronous_landscape"] is None and not (tmp_path / "async_landscape.json").exists()
    assert res.update_note == "update: the landscape assumes the synchronous update (the network's design scheme)"
    assert read_landscape_json(tmp_path / "landscape.json").update == "synchronous"


def test_asynchronous_design_gets_the_asynchronous_landscape(tmp_path):
    scheme = UpdateScheme(mode="random_order")
    net, c = net_with(scheme)
    assert design_update(net) == scheme
    res = analyze(net, c, tmp_path)
    d = json.loads((tmp_path / "analysis.json").read_text())
    assert d["update_text"] == "random-order" and d["asynchronous_landscape"] == "async_landscape.json"
    assert "designed under the 'random-order' scheme" in res.update_note and "async_landscape.json" in res.update_note
    aland = read_landscape_json(tmp_path / "async_landscape.json")
    ref = asynchronous_landscape(net, c, autonomous=False, words="possible")
    assert aland.update == "asynchronous" and len(aland.words) == 16
    for w, wl in ref.words.items():
        got = aland.words[w]
        assert [a.states for a in got.attractors] == [a.states for a in wl.attractors]
        assert [a.basin_size for a in got.attractors] == [a.basin_size for a in wl.attractors]
    assert (tmp_path / "async_attractors.csv").is_file() and res.async_landscape is not None


def test_noisy_design_and_explicit_scheme(tmp_path):
    net, c = net_with(UpdateScheme(flip=0.01))
    res = analyze(net, c, tmp_path / "a")
    assert "noise-free synchronous update" in res.update_note and res.async_landscape is None
    # an explicit scheme wins over the metadata
    res = analyze(net, c, tmp_path / "b", update=UpdateScheme(mode="random_node"))
    assert res.update.mode == "random_node" and (tmp_path / "b" / "async_landscape.json").is_file()
    assert np.isfinite(res.async_landscape.table()["basin_size"].astype(float)).all()
