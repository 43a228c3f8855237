"""The exact one-flip neighbourhood of a network: the error change of every single truth-table flip.

The paper's descent moves by flipping one entry of the truth table of a non-input node, so a
network's *neighbourhood* is the set of networks one flip away: ``sum(2**k_i)`` of them over the
free nodes (120 for N = 20, K = 3 and 5 inputs).  :func:`one_flip_neighbourhood` evaluates every one
on the training set, exactly, with :class:`design.evaluator.FlipEvaluator`:

* an entry that no trial reads cannot change any trajectory, so its flip is *neutral* and costs
  nothing (``status = "unread"``; ``read_by_trials = 0``);
* nor can an entry of a node with no path to an output node (:func:`sim.incremental.relevant_nodes`),
  whether trials read it or not (``status = "unreachable"``);
* a flip of an entry some trials read re-simulates those trials only from a step that reads it
  until the trajectory merges back into the stored one (:mod:`sim.incremental`).

:func:`reference_neighbourhood` is the readable reference: each flipped network evaluated from
scratch by :func:`sim.kernel.evaluate`; the tests check both agree.

A flip is *improving* when it lowers the mean training error by more than ``tolerance``,
*worsening* when it raises it by more, *neutral* otherwise (the descent accepts improving and
neutral flips).

Examples
--------
>>> from design.config import DesignConfig, paper_schedule
>>> from design.descent import initial_network
>>> cfg = DesignConfig(schedule=paper_schedule((1, 1), (100, 200)), n_train=4)
>>> nb = one_flip_neighbourhood(initial_network(cfg, 1), cfg)
>>> len(nb.table), sorted(nb.fractions)
(120, ['improving', 'neutral', 'unread', 'worsening'])
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from design.config import DesignConfig
from design.evaluator import UNREACHABLE, UNREAD, FlipEvaluator
from logs.atomic import atomic_write, atomic_write_text
from logs.errors import ParameterError
from logs.jsonable import json_dumps
from sim.network import BooleanNetwork
from sim.trials import TrialBatch
from design.studies.trialsets import fit_config, study_sets

__all__ = [
    "NEUTRAL_TOLERANCE",
    "NEIGHBOURHOOD_COLUMNS",
    "Neighbourhood",
    "one_flip_neighbourhood",
    "reference_neighbourhood",
    "flip_entries",
    "write_neighbourhood",
]

NEUTRAL_TOLERANCE = 1e-12
"""Error changes within this of 0 count as neutral (float rounding of a mean of ≤ 10^4 rationals is ~1e-16)."""

#: Columns of :attr:`Neighbourhood.table`, in order.
NEIGHBOURHOOD_COLUMNS = ("node", "name", "row", "row_bits", "error", "delta_error", "effect", "read_by_trials", "status")


@dataclass(frozen=True, eq=False)
class Neighbourhood:
    """The one-flip neighbourhood of a network on a training batch.

    Attributes
    ----------
    network : BooleanNetwork
    error : float
        The network's own mean training error.
    table : pandas.DataFrame
        One row per flipped entry, columns :data:`NEIGHBOURHOOD_COLUMNS`: ``node`` (0-based),
        ``name``, ``row`` (truth-table row; first regulator = most significant bit), ``row_bits``
        (the regulators' values that select it), ``error`` (the flipped network's mean training
        error), ``delta_error`` (``error`` minus the network's), ``effect`` (improving / neutral /
        worsening), ``read_by_trials`` (training trials whose trajectory reads the entry),
        ``status`` (``"evaluated"``, or known without simulating: ``"unreachable"``, the node has no path
        to an output node, or else ``"unread"``).
    n_trials, steps : int
        The training batch's size and trial length.
    seconds : float
        Wall-clock time of the evaluation (read tracking included); ``info["cpu_seconds"]`` is the
        process's CPU time over the same span (the fairer figure on a busy machine).
    tolerance : float
    info : dict
        Free-form provenance (configuration, shortcut savings).
    """

    network: BooleanNetwork
    error: float
    table: pd.DataFrame
    n_trials: int
    steps: int
    seconds: float
    tolerance: float = NEUTRAL_TOLERANCE
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def fractions(self) -> dict[str, float]:
        """Fractions of the entries whose flip is improving, neutral, worsening, and that no trial reads."""
        n = len(self.table)
        if n == 0:
            return {"improving": 0.0, "neutral": 0.0, "worsening": 0.0, "unread": 0.0}
        eff = self.table["effect"]
        return {
            "improving": float((eff == "improving").mean()),
            "neutral": float((eff == "neutral").mean()),
            "worsening": float((eff == "worsening").mean()),
            "unread": float((self.table["read_by_trials"] == 0).mean()),
        }

    @property
    def unread(self) -> pd.DataFrame:
        """The rows of the entries that no training trial reads."""
        return self.table[self.table["read_by_trials"] == 0].reset_index(drop=True)

    @property
    def best(self) -> pd.Series | None:
        """The row of the most improving flip (None when none improves)."""
        imp = self.table[self.table["effect"] == "improving"]
        return None if imp.empty else imp.loc[imp["delta_error"].idxmin()]

    def matrix(self) -> tuple[np.ndarray, list[str], np.ndarray]:
        """The error changes as a (free node x row) matrix for a heatmap.

        Returns
        -------
        delta : ndarray of shape (F, 2**Kmax), float64
            NaN where a node has fewer rows (or an entry was not evaluated).
        names : list of str
            The F node names, in node order.
        unread : ndarray of shape (F, 2**Kmax), bool
        """
        nodes = sorted(self.table["node"].unique())
        width = int(self.table["row"].max()) + 1 if len(self.table) else 0
        delta = np.full((len(nodes), width), np.nan)
        unread = np.zeros((len(nodes), width), bool)
        pos = {v: i for i, v in enumerate(nodes)}
        for node, row, d, r in self.table[["node", "row", "delta_error", "read_by_trials"]].itertuples(index=False):
            delta[pos[node], row] = d
            unread[pos[node], row] = r == 0
        return delta, [self.network.names[i] for i in nodes], unread

    def summary(self) -> str:
        """A few readable lines."""
        f = self.fractions
        n = len(self.table)
        lines = [
            f"one-flip neighbourhood: {n} entries of {self.table['node'].nunique()} free nodes, "
            f"{self.n_trials} training trials x {self.steps} steps, error E = {self.error:.4f} ({self.seconds:.3f} s)",
            f"  improving {f['improving']:.1%}   neutral {f['neutral']:.1%}   worsening {f['worsening']:.1%}   "
            f"(unread by every trial: {int(round(f['unread'] * n))} entries, {f['unread']:.1%})",
        ]
        b = self.best
        if b is not None:
            lines.append(f"  best flip: {b['name']} row {b['row']} ({b['row_bits']}): E {self.error:.4f} -> {b['error']:.4f}")
        else:
            lines.append("  no flip improves: the network is a local minimum of the one-flip landscape")
        return "\n".join(lines)


def flip_entries(net: BooleanNetwork, free: Sequence[int]) -> np.ndarray:
    """Every (node, row) entry of the free nodes' truth tables, int64 array of shape (M, 2)."""
    rows = [(i, r) for i in free for r in range(net.tables[i].size)]
    return np.array(rows, dtype=np.int64).reshape(-1, 2)


def _check_entries(net: BooleanNetwork, free: np.ndarray, entries) -> np.ndarray:
    if entries is None:
        return flip_entries(net, free)
    e = np.asarray(entries, dtype=np.int64)
    if e.ndim != 2 or e.shape[1] != 2:
        raise ParameterError(f"The 'entries' parameter must be (node, row) pairs, shape (M, 2); got shape {e.shape}.")
    fs = set(int(i) for i in free)
    for node, row in e:
        if node not in fs:
            raise ParameterError(f"The 'entries' parameter names node {node}, which is not a free (non-input) node.")
        if not 0 <= row < net.tables[node].size:
            raise ParameterError(f"The 'entries' parameter names row {row} of node {node}, which has {net.tables[node].size} rows.")
    return e


def _row_bits(net: BooleanNetwork, node: int, row: int) -> str:
    k = len(net.regulators[node])
    return format(row, f"0{k}b") if k else ""


def _resolve(net: BooleanNetwork, config: DesignConfig | None, batch: TrialBatch | None) -> tuple[DesignConfig, TrialBatch]:
    if not isinstance(net, BooleanNetwork):
        raise ParameterError(f"The 'net' parameter must be a BooleanNetwork; got {type(net).__name__}.")
    config = fit_config(net, config if config is not None else DesignConfig())
    if batch is None:
        batch = study_sets(config, test=False).train
    elif batch.state0.shape[1] != net.n:
        raise ParameterError(f"The 'batch' was made for {batch.state0.shape[1]}-node networks; the network has {net.n} nodes.")
    return config, batch


def one_flip_neighbourhood(
    net: BooleanNetwork,
    config: DesignConfig | None = None,
    *,
    batch: TrialBatch | None = None,
    entries: Sequence[tuple[int, int]] | np.ndarray | None = None,
    shortcuts: bool = True,
    tolerance: float = NEUTRAL_TOLERANCE,
) -> Neighbourhood:
    """Evaluate every one-flip neighbour of ``net`` exactly on the training set.

    Parameters
    ----------
    net : BooleanNetwork
    config : DesignConfig, optional
        Coupling, world and the training set (the last phase's task, ``n_train``, ``set_seed``);
        default: the paper's.
    batch : TrialBatch, optional
        Evaluate on this batch instead of ``config``'s training set.
    entries : array_like of shape (M, 2), optional
        Only these (node, row) entries (default: every entry of every free node).
    shortcuts : bool, default=True
        Use the evaluator's exact shortcuts (unread entries, incremental re-simulation); False
        re-simulates every neighbour in full (same values, slower).
    tolerance : float, default=NEUTRAL_TOLERANCE

    Returns
    -------
    Neighbourhood

    Raises
    ------
    ParameterError
        If the network does not fit the coupling, or ``entries`` names a non-free node or a missing row.
    """
    config, batch = _resolve(net, config, batch)
    c, w = config.coupling, config.world
    tdef = config.task_def()
    t0, c0 = time.perf_counter(), time.process_time()
    kn = tdef.kernel_network(net)
    e = _check_entries(net, kn.free, entries)
    read_by = tdef.evaluate(kn, batch, track_reads=True).reads.sum(axis=0)
    ev = FlipEvaluator(kn, c, w, shortcuts=shortcuts, task=tdef)
    e0 = ev.set_batch(batch)
    errors = np.empty(len(e))
    status = np.empty(len(e), dtype=np.int64)
    for j, (node, row) in enumerate(e):
        status[j], errors[j] = ev.propose_flip(int(node), int(row), np.inf)
        ev.reject()
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    delta = errors - e0
    effect = np.where(delta < -tolerance, "improving", np.where(delta > tolerance, "worsening", "neutral"))
    table = pd.DataFrame(
        {
            "node": e[:, 0],
            "name": [net.names[i] for i in e[:, 0]],
            "row": e[:, 1],
            "row_bits": [_row_bits(net, int(i), int(r)) for i, r in e],
            "error": errors,
            "delta_error": delta,
            "effect": effect,
            "read_by_trials": read_by[e[:, 0], e[:, 1]].astype(np.int64),
            "status": np.select([status == UNREAD, status == UNREACHABLE], ["unread", "unreachable"], "evaluated"),
        },
        columns=list(NEIGHBOURHOOD_COLUMNS),
    )
    info = {"shortcuts": shortcuts, "cpu_seconds": cpu, "saved_fraction": ev.saved_fraction, "steps_simulated": int(ev.steps_simulated)}
    return Neighbourhood(net, float(e0), table, batch.n, batch.steps, seconds, tolerance, info)


def reference_neighbourhood(
    net: BooleanNetwork,
    config: DesignConfig | None = None,
    *,
    batch: TrialBatch | None = None,
    entries: Sequence[tuple[int, int]] | np.ndarray | None = None,
) -> pd.DataFrame:
    """The readable reference: each flipped network built anew and evaluated from scratch.

    Returns
    -------
    pandas.DataFrame
        Columns ``node``, ``row``, ``error`` (the flipped network's mean error, the task's full kernel evaluation)
        and ``delta_error``.
    """
    config, batch = _resolve(net, config, batch)
    tdef = config.task_def()
    e = _check_entries(net, tdef.kernel_network(net).free, entries)
    e0 = tdef.evaluate(tdef.kernel_network(net), batch).mean_error
    errs = [tdef.evaluate(tdef.kernel_network(net.flipped(int(i), int(r))), batch).mean_error for i, r in e]
    return pd.DataFrame({"node": e[:, 0], "row": e[:, 1], "error": errs, "delta_error": np.asarray(errs) - e0})


def write_neighbourhood(nb: Neighbourhood, out: str | os.PathLike, *, figure: bool = True) -> list[Path]:
    """Write ``neighbourhood.csv``, ``neighbourhood.parquet``, ``neighbourhood.json`` (summary) and ``neighbourhood.png``.

    Returns
    -------
    list of Path
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "neighbourhood.csv", out / "neighbourhood.parquet", out / "neighbourhood.json"]
    with atomic_write(files[0], "w") as f:
        nb.table.to_csv(f, index=False)
    with atomic_write(files[1], "wb") as f:
        nb.table.to_parquet(f, index=False)
    unread = nb.unread
    summary = {
        "error": nb.error,
        "entries": len(nb.table),
        "n_trials": nb.n_trials,
        "steps": nb.steps,
        "seconds": nb.seconds,
        "tolerance": nb.tolerance,
        "fractions": nb.fractions,
        "counts": {k: int((nb.table["effect"] == k).sum()) for k in ("improving", "neutral", "worsening")},
        "unread_entries": [{"node": int(a), "name": b, "row": int(c)} for a, b, c in unread[["node", "name", "row"]].itertuples(index=False)],
        "best_flip": None if nb.best is None else {k: nb.best[k] for k in ("node", "name", "row", "error", "delta_error")},
        **nb.info,
    }
    atomic_write_text(files[2], json_dumps(summary, indent=1))
    if figure:
        from design.studies.figures import neighbourhood_heatmap

        files.append(neighbourhood_heatmap(nb, out / "neighbourhood.png"))
    return files
