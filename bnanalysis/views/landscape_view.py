"""The attractor landscape beside a run: the transition graph with the current attractor highlighted.

Entities, per trial ``/trial/<i>``:

* ``landscape/graph`` (GraphNodes, GraphEdges) -- static: one node per attractor ``(word, id)`` of
  the words the run visits, placed by the word's light sector (x) and sound (y); a directed edge
  A -> B for every input-driven transition whose input change u -> u' occurs in the run (all
  16 x 15 changes make an unreadable tangle).  Over time (``step``), one row at the first step and
  at every step where the network's attractor changes: the node colours (by behaviour) and sizes,
  the current attractor in red and larger.
* ``landscape/status/on_attractor`` (Scalars) -- 1 on the attractor, 0 in a transient (one row per step).
* ``landscape/status/distance`` (Scalars) -- steps to the attractor (-1 unknown).
* ``landscape/attractor`` (Scalars) -- index of the current attractor's node (-1 unknown; not in
  the default layout).
* ``events/attractor`` (TextLog) -- every attractor change, with the input change that caused it.

Node ids in the graph are ``"<word>#<id>"`` (``#-1`` is an unknown attractor of a sampled landscape).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bnanalysis.views import palette
from bnanalysis.views.stream import step_indexes

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx
    import rerun as rr

    from sim.coupling import Coupling

__all__ = ["GraphArrays", "graph_arrays", "observed", "node_id", "log_trial_landscape", "NODE_RADIUS", "CURRENT_RADIUS"]

NODE_RADIUS = 6.0
CURRENT_RADIUS = 12.0
_DX, _DY = 230.0, 55.0


def node_id(word: str, attractor: int) -> str:
    """The rerun node id of an attractor: ``"<word>#<id>"``.

    Examples
    --------
    >>> node_id("00011", 2)
    '00011#2'
    """
    return f"{word}#{int(attractor)}"


@dataclass(frozen=True, eq=False)
class GraphArrays:
    """A transition graph laid out for rerun.

    Attributes
    ----------
    nodes : list of tuple
        ``(word, attractor)`` in display order.
    ids, labels : list of str
    positions : ndarray of shape (n, 2), float32
    colors : ndarray of shape (n, 3), uint8
        Base colours (by behaviour).
    edges : list of tuple of str
        Distinct directed (source id, target id) pairs.
    index : dict
        ``(word, attractor)`` -> position in ``nodes``.
    """

    nodes: list[tuple[str, int]]
    ids: list[str]
    labels: list[str]
    positions: np.ndarray
    colors: np.ndarray
    edges: list[tuple[str, str]]
    index: dict[tuple[str, int], int]

    @cached_property
    def archetypes(self) -> tuple[Any, Any]:
        """The static ``GraphNodes`` and ``GraphEdges`` (built once, logged for every trial).

        Colours and radii are not static: static data would hide the per-step highlight.
        """
        import rerun as rr

        return (
            rr.GraphNodes(self.ids, labels=self.labels, positions=self.positions),
            rr.GraphEdges(self.edges, graph_type="directed"),
        )


def _word_place(words: list[str], coupling: Coupling | None) -> dict[str, tuple[float, float]]:
    """Grid cell of each word: column = light sector - 1, row block = sound (robot words); others below."""
    place: dict[str, tuple[float, float]] = {}
    if coupling is not None and getattr(coupling, "KIND", "light") == "light":
        for s in (0, 1):
            for k in range(1, 9):
                w = "".join(str(b) for b in coupling.word(s, k))
                place.setdefault(w, (float(k - 1), float(s)))
    extra = sorted(w for w in words if w not in place)
    for i, w in enumerate(extra):
        place[w] = (float(i % 8), 2.0 + i // 8)
    return place


def observed(part: pd.DataFrame, trials: np.ndarray | None = None) -> tuple[set[str], set[tuple[str, str]]]:
    """The words a run visits and the input changes ``(u, u')`` between consecutive steps of a trial."""
    w = part["word"].astype(str).to_numpy()
    if len(w) < 2:
        return set(w.tolist()), set()
    same_trial = np.ones(len(w) - 1, bool) if trials is None else (trials[1:] == trials[:-1])
    ch = (w[1:] != w[:-1]) & same_trial
    return set(w.tolist()), set(zip(w[:-1][ch].tolist(), w[1:][ch].tolist()))


def _short(text: str, n: int = 18) -> str:
    return text if len(text) <= n else text[: n - 1] + "\u2026"


def graph_arrays(
    graph: nx.MultiDiGraph,
    coupling: Coupling | None = None,
    *,
    words: set[str] | None = None,
    changes: set[tuple[str, str]] | None = None,
) -> GraphArrays:
    """Lay a transition graph out: words on a grid (light sector across, sound down), attractors stacked.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
        From :func:`bnanalysis.transitions.transition_graph` (nodes ``(word, attractor)``).
    coupling : Coupling, optional
        Places the robot's words by sensor reading; without it words are placed in sorted order.
    words : set of str, optional
        Keep only the attractors of these words (default all).
    changes : set of (str, str), optional
        Keep only the edges of these input changes ``(u, u')`` (default all).
    """
    nodes = [n for n in graph.nodes if words is None or str(n[0]) in words]
    nodes = sorted(nodes, key=lambda n: (str(n[0]), int(n[1]) if int(n[1]) >= 0 else 1 << 30))
    words = sorted({str(w) for w, _ in nodes})
    place = _word_place(words, coupling)
    per_word: dict[str, int] = {}
    for w, _ in nodes:
        per_word[str(w)] = per_word.get(str(w), 0) + 1
    rows = max(per_word.values(), default=1)
    seen: dict[str, int] = {}
    ids, labels, pos, cols = [], [], [], []
    for w, a in nodes:
        w = str(w)
        j = seen.get(w, 0)
        seen[w] = j + 1
        cx, block = place[w]
        pos.append([cx * _DX, (block * (rows + 1.5) + j) * _DY])
        d: Mapping[str, Any] = graph.nodes[(w, a)]
        beh = str(d.get("behaviour", "") or "")
        ids.append(node_id(w, int(a)))
        labels.append(f"{w}#{int(a)} {_short(beh or 'unknown')}" if int(a) >= 0 else f"{w}#? unknown")
        cols.append(palette.behaviour_color(beh if int(a) >= 0 else None))
    index = {(str(w), int(a)): i for i, (w, a) in enumerate(nodes)}
    pairs = sorted({
        (node_id(str(u[0]), int(u[1])), node_id(str(v[0]), int(v[1])))
        for u, v, d in graph.edges(data=True)
        if u != v and (str(u[0]), int(u[1])) in index and (str(v[0]), int(v[1])) in index
        and (changes is None or (str(d.get("u", u[0])), str(d.get("u_prime", v[0]))) in changes)
    })
    return GraphArrays(
        nodes=[(str(w), int(a)) for w, a in nodes],
        ids=ids,
        labels=labels,
        positions=np.asarray(pos, dtype=np.float32).reshape(-1, 2),
        colors=np.asarray(cols, dtype=np.uint8).reshape(-1, 3),
        edges=pairs,
        index=index,
    )


def _keys(part: pd.DataFrame, g: GraphArrays) -> tuple[np.ndarray, np.ndarray]:
    """Per row: the node index (-1 if not in the graph) and an integer code of (word, attractor)."""
    wcode, uniq = pd.factorize(part["word"].astype(str), sort=False)
    a = part["attractor"].to_numpy(dtype=np.int64)
    span = int(a.max()) + 2 if len(a) else 1
    pair = wcode.astype(np.int64) * span + (a + 1)
    upair, inv = np.unique(pair, return_inverse=True)
    lut = np.array([g.index.get((str(uniq[p // span]), int(p % span) - 1), -1) for p in upair], dtype=np.int64)
    return (lut[inv] if len(pair) else np.zeros(0, np.int64)), pair


def _change_rows(pair: np.ndarray) -> np.ndarray:
    """Rows where (word, attractor) differs from the previous row (row 0 excluded)."""
    return np.flatnonzero(pair[1:] != pair[:-1]) + 1


def log_trial_landscape(
    rec: rr.RecordingStream, prefix: str, steps: np.ndarray, dt: float, part: pd.DataFrame, g: GraphArrays
) -> None:
    """Log one trial's landscape entities under ``prefix`` (see the module docstring).

    Parameters
    ----------
    rec : rerun.RecordingStream
    prefix : str
        The trial's subtree, ``/trial/<i>``.
    steps : ndarray of shape (T,), integer
    dt : float
    part : pandas.DataFrame
        The trial's rows of :attr:`RunLandscape.steps` (T rows, same order as ``steps``).
    g : GraphArrays
    """
    import rerun as rr

    ent = f"{prefix}/landscape/graph"
    n = len(g.ids)
    rec.log(ent, *g.archetypes, static=True)
    steps = np.asarray(steps, dtype=np.int64)
    T = len(steps)
    if T == 0:
        return
    idx, pair = _keys(part, g)
    changes = _change_rows(pair)
    rows = np.r_[0, changes].astype(np.int64)
    colors = np.broadcast_to(g.colors, (rows.size, n, 3)).copy()
    radii = np.full((rows.size, n), NODE_RADIUS, np.float32)
    cur = idx[rows]
    ok = cur >= 0
    colors[np.flatnonzero(ok), cur[ok]] = palette.HIGHLIGHT
    radii[np.flatnonzero(ok), cur[ok]] = CURRENT_RADIUS
    rec.send_columns(
        ent,
        indexes=step_indexes(steps[rows], dt),
        columns=rr.GraphNodes.columns(colors=colors.reshape(-1, 3), radii=radii.reshape(-1)).partition(np.full(rows.size, n)),
    )
    sidx = step_indexes(steps, dt)
    on = part["on_attractor"].to_numpy(dtype=bool)
    dist = part["distance"].to_numpy(dtype=np.int64)
    for name, label, key, values in (
        ("on_attractor", "on the attractor (1) / transient (0)", "on_attractor", on.astype(np.float64)),
        ("distance", "steps to the attractor", "distance", dist.astype(np.float64)),
        ("attractor", "attractor node index", "attractor", idx.astype(np.float64)),
    ):
        e = f"{prefix}/landscape/{'attractor' if name == 'attractor' else 'status/' + name}"
        rec.log(e, rr.SeriesLines(names=label, colors=[palette.SERIES[key]], widths=[1.5]), static=True)
        rec.send_columns(e, indexes=sidx, columns=rr.Scalars.columns(scalars=values))
    if changes.size:
        w = part["word"].astype(str).to_numpy()
        a = part["attractor"].to_numpy(dtype=np.int64)
        beh = part["behaviour"].astype(str).to_numpy() if "behaviour" in part.columns else np.full(T, "")
        texts = []
        for i in changes:
            u, v = w[i - 1], w[i]
            cause = f"input {u} -> {v}" if u != v else "state perturbation (same input word)"
            settled = "on" if bool(on[i - 1]) else "still in the transient to"
            texts.append(
                f"attractor change at step {int(steps[i])}: {node_id(u, a[i - 1])} ({beh[i - 1]}) -> {node_id(v, a[i])} ({beh[i]}); "
                f"{cause}; the network was {settled} the old attractor"
            )
        rec.send_columns(
            f"{prefix}/events/attractor",
            indexes=step_indexes(steps[changes], dt),
            columns=rr.TextLog.columns(text=texts, level=["TRACE"] * len(texts)),
        )
