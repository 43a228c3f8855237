"""Basin kernels: attractors and basins of the free nodes' dynamics, as plain arrays.

This module sits *below* the result objects of :mod:`bnanalysis.landscape`: it knows nothing of
:class:`~bnanalysis.landscape.Attractor` or :class:`~bnanalysis.landscape.WordLandscape`, only of
a :class:`~bnanalysis.dynamics.Clamping` and the constant row parts of input words (its
:meth:`~bnanalysis.dynamics.Clamping.bases`).  The producers (:mod:`bnanalysis.attractors`,
:mod:`bnanalysis.asynchronous`) call it to build landscapes, and a landscape read back from JSON
calls it to recompute its per-state maps.  Like the kernels of :mod:`bnanalysis.dynamics` these
functions trust their arguments (a valid clamping and bases); the public entries validate.

Synchronous, exhaustive (:func:`exhaustive_basins`, :func:`exhaustive_maps`)
    Under a fixed word the dynamics is a function of the ``2**f`` local states onto themselves:
    a *functional graph*, each component holding exactly one cycle.  A compiled walk visits each
    state once, closing a new cycle when it meets its own path and joining a known basin
    otherwise; attractors are then numbered by their smallest state and each cycle is listed
    from it in the order of the dynamics.
Synchronous, sampled (:func:`sampled_basins`)
    Random initial states iterated to their cycle (Brent's algorithm); counts per cycle.
Asynchronous (:func:`asynchronous_state_graph`, :func:`asynchronous_basins`)
    The general asynchronous state graph (one free node updated at a time); its terminal
    strongly connected components are the attractors; one reverse breadth-first search per
    attractor gives the weak basins and the strong-basin map.

Examples
--------
>>> from sim.network import BooleanNetwork
>>> from bnanalysis.dynamics import Clamping
>>> net = BooleanNetwork([(1, 2), (0, 2), (0, 1)], [[0, 0, 0, 1], [0, 1, 1, 1], [0, 1, 1, 1]])
>>> cl = Clamping.of(net)
>>> succ, label, dist, cycles = exhaustive_basins(cl, cl.bases(np.zeros((1, 0))))
>>> cyc, off, basin = cycles[0]
>>> cyc.tolist(), off.tolist(), basin.tolist()
([0, 2, 4, 7], [0, 1, 3, 4], [1, 2, 5])
"""

from __future__ import annotations

import numba as nb
import numpy as np

from bnanalysis.dynamics import Clamping, find_cycles, orbit, successor_maps

__all__ = [
    "exhaustive_basins",
    "exhaustive_maps",
    "sampled_basins",
    "asynchronous_state_graph",
    "asynchronous_basins",
    "strong_basin_map",
]


# ---------------------------------------------------------------------------- synchronous, exhaustive
@nb.njit(cache=True)
def _decompose(succ, label, dist, path):
    """Fill ``label`` (attractor id in order of discovery) and ``dist``; return the number of attractors."""
    S = succ.shape[0]
    for s in range(S):
        label[s] = -1
    n_att = 0
    for s0 in range(S):
        if label[s0] != -1:
            continue
        L = 0
        s = s0
        while label[s] == -1:  # -2 marks the current path
            label[s] = -2
            path[L] = s
            L += 1
            s = succ[s]
        if label[s] == -2:  # closed a new cycle at s
            a = n_att
            n_att += 1
            p = L - 1
            while path[p] != s:
                p -= 1
            for q in range(p, L):
                label[path[q]] = a
                dist[path[q]] = 0
            L = p
            d = 0
        else:  # joined a known basin
            a = label[s]
            d = dist[s]
        for q in range(L - 1, -1, -1):
            d += 1
            label[path[q]] = a
            dist[path[q]] = d
    return n_att


@nb.njit(cache=True, parallel=True)
def _decompose_all(succ):
    W, S = succ.shape
    label = np.empty((W, S), np.int32)
    dist = np.empty((W, S), np.int32)
    n_att = np.empty(W, np.int64)
    for w in nb.prange(W):
        path = np.empty(S, np.int32)
        n_att[w] = _decompose(succ[w], label[w], dist[w], path)
    return label, dist, n_att


@nb.njit(cache=True)
def _canonicalize(succ, label, dist, n_att):
    """Renumber attractors by smallest state (in place); return cycles (flat, offsets) and basin sizes."""
    S = succ.shape[0]
    first = np.full(n_att, -1, np.int64)
    period = np.zeros(n_att, np.int64)
    for s in range(S):
        if dist[s] == 0:
            a = label[s]
            period[a] += 1
            if first[a] < 0:
                first[a] = s
    order = np.argsort(first)
    newid = np.empty(n_att, np.int32)
    for i in range(n_att):
        newid[order[i]] = i
    basin = np.zeros(n_att, np.int64)
    for s in range(S):
        a = newid[label[s]]
        label[s] = a
        basin[a] += 1
    off = np.zeros(n_att + 1, np.int64)
    for i in range(n_att):
        off[i + 1] = off[i] + period[order[i]]
    cyc = np.empty(off[n_att], np.int64)
    for i in range(n_att):
        s = first[order[i]]
        for q in range(off[i], off[i + 1]):
            cyc[q] = s
            s = succ[s]
    return cyc, off, basin


def exhaustive_basins(
    cl: Clamping, bases: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """Every synchronous attractor and exact basin, for every word.

    Parameters
    ----------
    cl : Clamping
    bases : ndarray of shape (W, f), dtype=int64
        From :meth:`Clamping.bases` (f <= 31).

    Returns
    -------
    successor, attractor_of, distance : ndarray of shape (W, 2**f), dtype=int32
        Per local state: the successor, the canonical attractor id of its basin (attractors
        numbered by smallest state) and the number of steps to the attractor.
    cycles : list of (cycles, offsets, basin_sizes), one per word
        ``cycles[offsets[i]:offsets[i + 1]]`` (int64 local states) is attractor ``i`` in the
        order of the dynamics from its smallest state; ``basin_sizes[i]`` its basin size.
    """
    succ = successor_maps(cl, bases)
    label, dist, n_att = _decompose_all(succ)
    cycles = [_canonicalize(succ[w], label[w], dist[w], n_att[w]) for w in range(succ.shape[0])]
    return succ, label, dist, cycles


def exhaustive_maps(cl: Clamping, bases: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The per-state maps of :func:`exhaustive_basins` only (successor, attractor id, distance)."""
    succ, label, dist, _ = exhaustive_basins(cl, bases)
    return succ, label, dist


# ---------------------------------------------------------------------------- synchronous, sampled
def sampled_basins(
    cl: Clamping, base: np.ndarray, x0: np.ndarray, max_steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The cycles that random initial states reach under one word, and how many reach each.

    Parameters
    ----------
    cl : Clamping
    base : ndarray of shape (f,), dtype=int64
        One row of :meth:`Clamping.bases`.
    x0 : ndarray of shape (M,), dtype=int64
        Initial local states.
    max_steps : int
        A state that has not closed a cycle after this many steps is unresolved.

    Returns
    -------
    cycles, offsets : ndarray of int64
        As in :func:`exhaustive_basins`, attractors numbered by smallest state.
    counts : ndarray of shape (n_attractors,), dtype=int64
        Initial states that reached each attractor.
    n_unresolved : int
        Initial states that reached none within ``max_steps``.
    """
    rep, period, _ = find_cycles(cl, base, x0, int(max_steps))
    ok = rep >= 0
    reps, first, counts = np.unique(rep[ok], return_index=True, return_counts=True)
    periods = period[ok][first]
    off = np.zeros(reps.size + 1, np.int64)
    off[1:] = np.cumsum(periods)
    cyc = np.empty(int(off[-1]), np.int64)
    for i, (r, p) in enumerate(zip(reps, periods)):
        cyc[off[i] : off[i + 1]] = orbit(cl, base, int(r), int(p))
    return cyc, off, counts.astype(np.int64), int((~ok).sum())


# ---------------------------------------------------------------------------- asynchronous
@nb.njit(cache=True)
def _async_edges(base, nf, pos, sh, tab, f):
    S = np.int64(1) << f
    indptr = np.zeros(S + 1, np.int64)
    buf = np.empty(S * max(f, 1), np.int32)
    e = 0
    for s in range(S):
        for a in range(f):
            r = base[a]
            for j in range(nf[a]):
                r |= ((s >> pos[a, j]) & 1) << sh[a, j]
            if np.int64(tab[a, r]) != ((s >> a) & 1):
                buf[e] = s ^ (np.int64(1) << a)
                e += 1
        indptr[s + 1] = e
    return indptr, buf[:e].copy()


@nb.njit(cache=True)
def _reverse_bfs(rptr, ridx, att_states, att_off, S):
    """Weak basin sizes; per state the number of attractors reachable and the last one."""
    n_att = att_off.shape[0] - 1
    stamp = np.full(S, -1, np.int32)
    nreach = np.zeros(S, np.int32)
    last = np.full(S, -1, np.int32)
    weak = np.zeros(n_att, np.int64)
    queue = np.empty(S, np.int64)
    for a in range(n_att):
        head = 0
        tail = 0
        for q in range(att_off[a], att_off[a + 1]):
            s = att_states[q]
            stamp[s] = a
            queue[tail] = s
            tail += 1
        while head < tail:
            s = queue[head]
            head += 1
            for q in range(rptr[s], rptr[s + 1]):
                t = ridx[q]
                if stamp[t] != a:
                    stamp[t] = a
                    queue[tail] = t
                    tail += 1
        weak[a] = tail
        for q in range(tail):
            s = queue[q]
            nreach[s] += 1
            last[s] = a
    strong = np.where(nreach == 1, last, -1).astype(np.int32)
    return weak, strong


def asynchronous_state_graph(cl: Clamping, base: np.ndarray) -> "csr_matrix":
    """The general asynchronous state graph of the free nodes under one word.

    Parameters
    ----------
    cl : Clamping
    base : ndarray of shape (f,), dtype=int64
        One row of :meth:`Clamping.bases`.

    Returns
    -------
    scipy.sparse.csr_matrix of shape (2**f, 2**f), dtype=int8
        Entry ``(s, t)`` is 1 when updating one free node takes local state ``s`` to ``t != s``.
    """
    f = cl.n_free
    indptr, idx = _async_edges(np.ascontiguousarray(base, np.int64), cl.nf, cl.pos, cl.sh, cl.tab, np.int64(f))
    S = 1 << f
    from scipy.sparse import csr_matrix  # scipy where the asynchronous graph is built, not at import

    return csr_matrix((np.ones(idx.size, np.int8), idx, indptr), shape=(S, S))


def asynchronous_basins(
    cl: Clamping, base: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Asynchronous attractors (terminal SCCs) with strong and weak basins, under one word.

    Returns
    -------
    states, offsets : ndarray of int64
        ``states[offsets[i]:offsets[i + 1]]``: attractor ``i``'s local states, sorted; attractors
        numbered by smallest state.
    strong_sizes, weak_sizes : ndarray of shape (n_attractors,), dtype=int64
        Strong basin (states that can reach only this attractor) and weak basin (states that
        can reach it) sizes.
    strong_map : ndarray of shape (2**f,), dtype=int32
        The attractor whose strong basin each local state is in; -1 if it can reach several.
    """
    S = 1 << cl.n_free
    g = asynchronous_state_graph(cl, base)
    from scipy.sparse.csgraph import connected_components

    _, comp = connected_components(g, directed=True, connection="strong")
    src = np.repeat(np.arange(S, dtype=np.int64), np.diff(g.indptr))
    leaving = comp[src] != comp[g.indices]
    terminal = np.ones(comp.max() + 1 if S else 0, bool)
    terminal[np.unique(comp[src[leaving]])] = False
    in_att = terminal[comp]
    states = np.flatnonzero(in_att)  # ascending
    cs = comp[states]
    # attractors ordered by smallest state: first occurrence of each component in ascending states
    uniq, first = np.unique(cs, return_index=True)
    comp_ids = uniq[np.argsort(first)]
    rank = np.empty(comp.max() + 1, np.int64)
    rank[comp_ids] = np.arange(comp_ids.size)
    att_of_state = rank[cs]
    srt = np.argsort(att_of_state, kind="stable")
    att_states = states[srt].astype(np.int64)
    att_off = np.zeros(comp_ids.size + 1, np.int64)
    att_off[1:] = np.cumsum(np.bincount(att_of_state, minlength=comp_ids.size))
    gt = g.T.tocsr()
    weak, strong = _reverse_bfs(gt.indptr.astype(np.int64), gt.indices.astype(np.int64), att_states, att_off, np.int64(S))
    strong_size = np.bincount(strong[strong >= 0], minlength=comp_ids.size).astype(np.int64)
    return att_states, att_off, strong_size, weak, strong


def strong_basin_map(cl: Clamping, base: np.ndarray) -> np.ndarray:
    """The strong-basin map of :func:`asynchronous_basins` only: ndarray of shape (2**f,), int32."""
    return asynchronous_basins(cl, base)[4]
