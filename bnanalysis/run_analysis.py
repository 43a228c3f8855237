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
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from bnanalysis.attractors import synchronous_landscape
from bnanalysis.landscape import Landscape, write_attractors_csv, write_landscape_json
from bnanalysis.measures import derrida_curve, measures_table
from logs.atomic import atomic_write
from logs.errors import ParameterError, RecordingError
from sim.coupling import Coupling
from sim.network import BooleanNetwork
from sim.network_io import load_network, network_from_dict

if TYPE_CHECKING:  # networkx-based modules are imported where a graph is built (not for an autonomous network)
    from bnanalysis.reconstruction import Reconstruction

__all__ = ["Analysis", "analyze", "complete_trials", "is_mcap", "load_subject", "recording_arrays", "MCAP_MAGIC"]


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
    autonomous: bool = False
    """Whether the network was analysed with no input clamped."""
    roleless: bool = False
    """Whether the network declares no sensor/motor roles and came with no coupling (so it was analysed autonomously)."""


def _csv(df: pd.DataFrame, path: Path, files: list[Path]) -> None:
    with atomic_write(path, "w") as f:
        df.to_csv(f, index=False)
    files.append(path)


def complete_trials(run) -> tuple[np.ndarray, int, int]:
    """(ids of the trials recorded in full, steps per trial T, trials the recording was meant to hold).

    An interrupted or truncated recording holds fewer trials than its ``/meta`` announces, and its last
    trial may be cut; only the complete ones are analysed.
    """
    trial = run.table["trial"]
    ids, counts = np.unique(trial, return_counts=True)
    T = int(run.meta.get("steps") or (counts.max() if counts.size else 0))
    announced = int(run.meta.get("n_trials") or len(ids))
    return ids[counts == T], T, announced


def recording_arrays(run, coupling: Coupling) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(states (n, T, N), words (n, T, m), initial states (n, N)) of the complete trials of a recording read by ``logs.read_run``."""
    ids, T, _ = complete_trials(run)
    if ids.size == 0:
        raise RecordingError(f"The recording '{run.path}' holds no complete trial; nothing to analyse.")
    states = run.states()
    if ids.size * T != len(states):
        states = states[np.isin(run.table["trial"], ids)]
    states = states.reshape(ids.size, T, run.n_nodes)
    words = states[:, :, list(coupling.input_nodes)]
    specs = run.meta.get("specs")
    init = np.array([specs[int(i)]["state0"] for i in ids], dtype=np.uint8) if specs else None
    return states, words, init


MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The first bytes of every MCAP file: a recording is recognised by its content, whatever its name."""


def is_mcap(path: str | os.PathLike) -> bool:
    """Whether the file at ``path`` starts like an MCAP file (False for a directory or a missing file)."""
    try:
        with open(path, "rb") as f:
            return f.read(len(MCAP_MAGIC)) == MCAP_MAGIC
    except (IsADirectoryError, FileNotFoundError, NotADirectoryError):
        return False


def load_subject(path: str | os.PathLike, network: str | os.PathLike | None = None):
    """(network, coupling, run or None) from a network file or a recording (+ an optional network to check)."""
    p = Path(path)
    if is_mcap(p) or (p.suffix.lower() == ".mcap" and not p.exists()):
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
    autonomous: bool | None = None,
    asynchronous: bool = False,
    method: str = "auto",
    seed: int = 0,
) -> Analysis:
    """Compute the landscape, transitions, measures (and reconstruction of ``run``) and write them to ``out``.

    ``autonomous=None`` (the default) clamps the sensor nodes when there is a coupling (from a recording)
    or the network declares roles, and analyses a network with neither (a BoolNet model, say) autonomously;
    ``True`` never clamps; ``False`` clamps, which needs roles or a coupling.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    roleless = coupling is None and not net.inputs and not net.outputs
    if autonomous is None:
        autonomous = roleless
    elif not autonomous and roleless:
        raise ParameterError("Clamping the sensor nodes needs roles: the network declares no inputs/outputs and came "
                             "with no coupling; give it roles (BooleanNetwork.with_roles) or analyse it autonomously.")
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
    res = Analysis(net, coupling, land, files=files, autonomous=autonomous, roleless=roleless)
    if not autonomous:
        from bnanalysis.transitions import clap_transitions, transition_graph, write_transition_graphml, write_transition_json

        res.graph = transition_graph(land)
        write_transition_graphml(res.graph, out / "transitions.graphml")
        write_transition_json(res.graph, out / "transitions.json")
        files += [out / "transitions.graphml", out / "transitions.json"]
        if coupling is not None:
            res.clap = clap_transitions(land)
            _csv(res.clap, out / "clap_transitions.csv", files)
    res.measures = measures_table(land, rng=seed)
    _csv(res.measures, out / "measures.csv", files)
    _csv(derrida_curve(net, None, inputs=(), word=None, rng=seed), out / "derrida.csv", files)  # autonomous network
    if asynchronous:
        from bnanalysis.asynchronous import asynchronous_landscape

        aland = asynchronous_landscape(net, coupling) if not autonomous else asynchronous_landscape(net, None, inputs=(), words=None)
        _csv(aland.table(), out / "async_attractors.csv", files)
    if run is not None and coupling is not None and not autonomous:
        from bnanalysis.reconstruction import reconstruct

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
