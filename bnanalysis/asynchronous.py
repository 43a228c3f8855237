"""Asynchronous attractors and basins: terminal strongly connected components of the state graph.

Under the *general asynchronous* update one free node, any one, is updated at a time.  The
asynchronous state graph has an edge ``s -> s'`` for every free node ``i`` whose update changes
it (``s'`` = ``s`` with bit ``i`` set to ``f_i(s)``); a node whose update leaves ``s`` unchanged
adds no edge.  Its attractors are the *terminal* strongly connected components (no edge leaves
them): a fixed point, or a set of states the dynamics wanders in forever.  A state may reach
several attractors, so there are two basins:

* the **strong basin** of A: the states that can reach A and no other attractor;
* the **weak basin** of A: every state that can reach A (weak basins overlap).

The state graph is built by a compiled kernel as a sparse matrix; its strongly connected
components come from :func:`scipy.sparse.csgraph.connected_components`, and the basins from
one compiled reverse breadth-first search per attractor.  Tests check every result against
:func:`networkx.attracting_components` and :func:`networkx.ancestors` on the explicit graph.
State spaces above ``2**16`` states are refused (:class:`LandscapeTooLargeError`).

Examples
--------
>>> from sim.network import BooleanNetwork
>>> net = BooleanNetwork([(1, 2), (0, 2), (0, 1)], [[0, 0, 0, 1], [0, 1, 1, 1], [0, 1, 1, 1]])
>>> land = asynchronous_landscape(net)
>>> [(a.state_strings(3), a.basin_size, a.weak_basin_size) for a in land.autonomous]
[(['000'], 1, 6), (['111'], 2, 7)]
"""

from __future__ import annotations

from collections.abc import Sequence

import numba as nb
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.network import BooleanNetwork
from bnanalysis.behaviour import behaviour_name
from bnanalysis.dynamics import Clamping
from bnanalysis.errors import LandscapeTooLargeError
from bnanalysis.landscape import Attractor, Landscape, WordLandscape
from bnanalysis.roles import Roles, resolve_roles, select_words
from bnanalysis.state_space import StateSpace, word_string

__all__ = ["asynchronous_landscape", "asynchronous_state_graph", "MAX_ASYNC_NODES"]

#: Free nodes up to which the asynchronous state graph is built (2**16 states).
MAX_ASYNC_NODES = 16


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


def asynchronous_state_graph(cl: Clamping, base: np.ndarray) -> csr_matrix:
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
    return csr_matrix((np.ones(idx.size, np.int8), idx, indptr), shape=(S, S))


def _word_async(cl: Clamping, base: np.ndarray, space: StateSpace, word, roles: Roles) -> WordLandscape:
    S = space.n_states
    g = asynchronous_state_graph(cl, base)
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
    order = np.argsort(first)
    comp_ids = uniq[order]
    rank = np.empty(comp.max() + 1, np.int64)
    rank[comp_ids] = np.arange(comp_ids.size)
    att_of_state = rank[cs]
    srt = np.argsort(att_of_state, kind="stable")
    att_states = states[srt]
    att_off = np.zeros(comp_ids.size + 1, np.int64)
    att_off[1:] = np.cumsum(np.bincount(att_of_state, minlength=comp_ids.size))
    gt = g.T.tocsr()
    weak, strong = _reverse_bfs(gt.indptr.astype(np.int64), gt.indices.astype(np.int64), att_states, att_off, np.int64(S))
    strong_size = np.bincount(strong[strong >= 0], minlength=comp_ids.size)
    ws = word_string(word)
    atts = []
    for i in range(comp_ids.size):
        full = space.to_full(att_states[att_off[i] : att_off[i + 1]])
        o = tuple(tuple(int((s >> j) & 1) for j in roles.outputs) for s in full)
        atts.append(
            Attractor(
                word=ws,
                id=i,
                states=tuple(int(s) for s in full),
                outputs=o,
                behaviour=behaviour_name(sorted(set(o), key=o.index)),
                basin_size=int(strong_size[i]),
                basin_fraction=float(strong_size[i]) / S,
                weak_basin_size=int(weak[i]),
                weak_basin_fraction=float(weak[i]) / S,
            )
        )
    return WordLandscape(
        word=word,
        possible=True if word is None else roles.is_possible(word),
        space=space,
        clamping=cl,
        base=base,
        attractors=atts,
        update="asynchronous",
        method="exhaustive",
        attractor_of=strong,
    )


def _strong_basin_map(wl: WordLandscape) -> np.ndarray:
    """Recompute a word's strong-basin map (after reading a landscape from JSON)."""
    roles = Roles(inputs=wl.space.clamped, outputs=(), possible=None)
    return _word_async(wl.clamping, wl.base, wl.space, wl.word, roles).attractor_of


def asynchronous_landscape(
    net: BooleanNetwork,
    coupling: Coupling | None = None,
    *,
    inputs: Sequence[int] | None = None,
    outputs: Sequence[int] | None = None,
    words: str | Sequence | None = "all",
    autonomous: bool = True,
    max_nodes: int = MAX_ASYNC_NODES,
) -> Landscape:
    """The general-asynchronous attractor landscape of ``net`` under input words and autonomously.

    Parameters
    ----------
    net : BooleanNetwork
    coupling : Coupling, optional
        Robot coupling (inputs, outputs and the words the sensors can produce).
    inputs, outputs : sequence of int, optional
        Explicit roles (override the coupling's).
    words : {"all", "possible"}, sequence of words or None, default="all"
        Which input words to analyse (see :func:`bnanalysis.attractors.synchronous_landscape`).
    autonomous : bool, default=True
        Also analyse the network with nothing clamped.
    max_nodes : int, default=16
        Most free nodes (the state graph has ``2**f`` states and up to ``f * 2**f`` edges); at most 20.

    Returns
    -------
    Landscape
        With ``update="asynchronous"``: each attractor's states sorted, ``basin_size`` the strong
        basin, ``weak_basin_size`` the weak basin; ``attractor_of`` maps states to their strong
        basin (-1 for states that can reach several attractors).  The behaviour of an attractor
        lists the distinct moves of its states.

    Raises
    ------
    LandscapeTooLargeError
        If a part has more than ``max_nodes`` free nodes.
    ParameterError
        On bad roles or words.
    """
    roles = resolve_roles(net, coupling, inputs=inputs, outputs=outputs)
    wlist = select_words(roles, words) if roles.m else []
    if not isinstance(max_nodes, (int, np.integer)) or not 0 <= max_nodes <= 20:
        raise ParameterError(f"The 'max_nodes' parameter must be an int in [0, 20]; got {max_nodes!r}.")
    if not roles.m:
        autonomous = True
    for name, f, on in (("landscape under each input word", net.n - roles.m, bool(wlist)), ("autonomous network", net.n, autonomous)):
        if on and f > max_nodes:
            raise LandscapeTooLargeError(
                f"The asynchronous state graph of the {name} has 2**{f} = {1 << f} states ({f} free nodes), "
                f"more than the limit of 2**{max_nodes} ('max_nodes'); use the synchronous landscape with "
                f"method='sample' to estimate basins from random initial states"
                + (", or autonomous=False" if name.startswith("autonomous") and wlist else "")
                + "."
            )
    word_ls = []
    if wlist:
        cl = Clamping.of(net, roles.inputs)
        bases = cl.bases(np.array(wlist, np.int64).reshape(len(wlist), roles.m))
        for w, b in zip(wlist, bases):
            word_ls.append(_word_async(cl, b, StateSpace(net.n, roles.inputs, w), w, roles))
    auto_l = None
    if autonomous:
        cl = Clamping.of(net, ())
        auto_l = _word_async(cl, np.zeros(net.n, np.int64), StateSpace(net.n), None, roles)
    return Landscape(
        network=net,
        inputs=roles.inputs,
        outputs=roles.outputs,
        coupling=roles.coupling,
        words=word_ls,
        autonomous=auto_l,
        update="asynchronous",
        options={"max_nodes": int(max_nodes)},
    )
