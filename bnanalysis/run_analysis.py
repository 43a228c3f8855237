"""Analyse a network or a recorded run and write the results to a directory (``bnrobot analyze``).

For a network: the synchronous landscape (``landscape.json``, ``attractors.csv``), the input-driven
transition graph (``transitions.graphml``, ``transitions.json``), the clap transitions
(``clap_transitions.csv``) and the dynamical measures (``measures.csv``, ``derrida.csv``); with
``asynchronous=True`` also ``async_attractors.csv``.  For a recording, in addition, the per-step
reconstruction (``reconstruction.parquet``), the attractor changes (``attractor_changes.csv``) and
the empirical state graph of the visited states (``visited.graphml``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from bnanalysis.asynchronous import asynchronous_landscape
from bnanalysis.attractors import synchronous_landscape
from bnanalysis.landscape import Landscape, write_attractors_csv, write_landscape_json
from bnanalysis.measures import derrida_curve, measures_table
from bnanalysis.reconstruction import Reconstruction, reconstruct
from bnanalysis.transitions import clap_transitions, transition_graph, write_transition_graphml, write_transition_json
from logs.atomic import atomic_write
from logs.errors import ParameterError, RecordingError
from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.network_io import load_network, network_from_dict

__all__ = ["Analysis", "analyze", "load_subject", "recording_arrays"]


@dataclass
class Analysis:
    """What :func:`analyze` computed (also written to ``out``)."""

    network: BooleanNetwork
    coupling: Coupling | None
    landscape: Landscape
    graph: object | None = None
    clap: pd.DataFrame | None = None
    measures: pd.DataFrame | None = None
    reconstruction: Reconstruction | None = None
    files: list[Path] = field(default_factory=list)


def _csv(df: pd.DataFrame, path: Path, files: list[Path]) -> None:
    with atomic_write(path, "w") as f:
        df.to_csv(f, index=False)
    files.append(path)


def recording_arrays(run, coupling: Coupling) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(states (n, T, N), words (n, T, m), initial states (n, N)) of a recording read by ``logs.read_run``."""
    steps = run.steps
    n = int(steps["trial"].nunique())
    T = len(steps) // max(n, 1)
    if n * T != len(steps):
        raise RecordingError(f"The recording '{run.path}' has trials of unequal length; cannot analyse it.")
    states = run.states().reshape(n, T, run.n_nodes)
    words = states[:, :, list(coupling.input_nodes)]
    specs = run.meta.get("specs")
    init = np.array([s["state0"] for s in specs], dtype=np.uint8) if specs else None
    return states, words, init


def load_subject(path: str | os.PathLike, network: str | os.PathLike | None = None):
    """(network, coupling, run or None) from a network file or a recording (+ an optional network to check)."""
    p = Path(path)
    if p.suffix.lower() == ".mcap":
        from logs.run import read_run

        run = read_run(p)
        net = network_from_dict(run.network)
        coupling = Coupling.from_dict(run.meta["coupling"]) if "coupling" in run.meta else None
        if network is not None:
            given = load_network(network)
            if given.regulators != net.regulators or any(not np.array_equal(a, b) for a, b in zip(given.tables, net.tables)):
                raise ParameterError(f"The network '{network}' does not match the network recorded in '{p}'.")
        return net, coupling, run
    return load_network(p), None, None


def analyze(
    net: BooleanNetwork,
    coupling: Coupling | None,
    out: str | os.PathLike,
    *,
    run=None,
    autonomous: bool = False,
    asynchronous: bool = False,
    method: str = "auto",
    seed: int = 0,
) -> Analysis:
    """Compute the landscape, transitions, measures (and reconstruction of ``run``) and write them to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    if autonomous:
        land = synchronous_landscape(net, None, inputs=(), outputs=coupling.output_nodes if coupling else net.outputs, words=None, method=method, rng=seed)
    else:
        if coupling is None:
            coupling = Coupling()
            if net.inputs and tuple(net.inputs) != coupling.input_nodes:
                coupling = None
        land = synchronous_landscape(net, coupling, method=method, rng=seed) if coupling else synchronous_landscape(net, None, method=method, rng=seed)
    write_landscape_json(land, out / "landscape.json")
    write_attractors_csv(land, out / "attractors.csv")
    files += [out / "landscape.json", out / "attractors.csv"]
    res = Analysis(net, coupling, land, files=files)
    if not autonomous:
        res.graph = transition_graph(land)
        write_transition_graphml(res.graph, out / "transitions.graphml")
        write_transition_json(res.graph, out / "transitions.json")
        files += [out / "transitions.graphml", out / "transitions.json"]
        if coupling is not None and "sound" in coupling.role_nodes():  # only a task with a clap
            res.clap = clap_transitions(land)
            _csv(res.clap, out / "clap_transitions.csv", files)
    res.measures = measures_table(land, rng=seed)
    _csv(res.measures, out / "measures.csv", files)
    _csv(derrida_curve(net, None, inputs=(), word=None, rng=seed), out / "derrida.csv", files)  # autonomous network
    if asynchronous:
        aland = asynchronous_landscape(net, coupling) if not autonomous else asynchronous_landscape(net, None, inputs=(), words=None)
        _csv(aland.table(), out / "async_attractors.csv", files)
    if run is not None and coupling is not None and not autonomous:
        states, words, init = recording_arrays(run, coupling)
        rec = reconstruct(net, coupling, states, words, landscape=land, initial_state=init)
        res.reconstruction = rec
        with atomic_write(out / "reconstruction.parquet", "wb") as f:
            rec.steps.to_parquet(f, index=False)
        files.append(out / "reconstruction.parquet")
        _csv(rec.changes, out / "attractor_changes.csv", files)
        import networkx as nx

        g = rec.graph.copy()
        nx.relabel_nodes(g, {v: str(v) for v in g.nodes}, copy=False)
        for _, _, d in g.edges(data=True):
            for k, v in list(d.items()):
                if not isinstance(v, (str, int, float, bool)):
                    d[k] = str(v)
        with atomic_write(out / "visited.graphml", "wb") as f:
            nx.write_graphml(g, f)
        files.append(out / "visited.graphml")
    return res
