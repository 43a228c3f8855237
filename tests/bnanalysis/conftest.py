"""Fixtures and brute-force references of the analysis tests (the ``ref`` fixture).

The references build the explicit state graph state by state with
:meth:`sim.network.BooleanNetwork.step` (or single-node updates for the asynchronous graph) and
use networkx: they share no code with the compiled kernels.
"""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from types import SimpleNamespace

from sim.network import BooleanNetwork


def figure1() -> BooleanNetwork:
    """The paper's Figure 1: x1 = x2 AND x3, x2 = x1 OR x3, x3 = x1 OR x2."""
    return BooleanNetwork([(1, 2), (0, 2), (0, 1)], [[0, 0, 0, 1], [0, 1, 1, 1], [0, 1, 1, 1]])


def to_int(bits) -> int:
    return int(sum(1 << i for i, b in enumerate(bits) if b))


def free_states(net: BooleanNetwork, clamped: dict[int, int]):
    """Every full state with the clamped nodes at their values, as bool arrays."""
    free = [i for i in range(net.n) if i not in clamped]
    for vals in itertools.product((0, 1), repeat=len(free)):
        s = np.zeros(net.n, bool)
        for j, v in clamped.items():
            s[j] = v
        for i, v in zip(free, vals):
            s[i] = v
        yield s


def brute_sync(net: BooleanNetwork, clamped: dict[int, int]):
    """(attractors as sets of full-state ints, {state: attractor index}, {state: distance}, graph)."""
    g = nx.DiGraph()
    for s in free_states(net, clamped):
        g.add_edge(to_int(s), to_int(net.step(s, clamped)))
    atts = [set(c) for c in nx.attracting_components(g)]
    on = {s: i for i, c in enumerate(atts) for s in c}
    label, dist = {}, {}
    for s in g:
        d, x = 0, s
        while x not in on:
            x = next(iter(g.successors(x)))
            d += 1
        label[s], dist[s] = on[x], d
    return atts, label, dist, g


def async_successors(net: BooleanNetwork, s: np.ndarray, clamped: dict[int, int]) -> list[int]:
    out = []
    for i in range(net.n):
        if i in clamped:
            continue
        v = bool(net.tables[i][net.row(i, s)])
        if v != bool(s[i]):
            t = s.copy()
            t[i] = v
            out.append(to_int(t))
    return out


def brute_async(net: BooleanNetwork, clamped: dict[int, int]):
    """(attractors as sets, {state: set of attractor indices reachable}, graph)."""
    g = nx.DiGraph()
    for s in free_states(net, clamped):
        g.add_node(to_int(s))
        for t in async_successors(net, s, clamped):
            g.add_edge(to_int(s), t)
    atts = [set(c) for c in nx.attracting_components(g)]
    reach = {s: set() for s in g}
    for i, c in enumerate(atts):
        a0 = next(iter(c))
        for s in nx.ancestors(g, a0) | {a0}:
            reach[s].add(i)
    return atts, reach, g


@pytest.fixture
def fig1() -> BooleanNetwork:
    """The paper's Figure 1 network."""
    return figure1()


@pytest.fixture(scope="session")
def ref() -> SimpleNamespace:
    """The brute-force references: ``to_int``, ``free_states``, ``brute_sync``, ``brute_async``, ``figure1``."""
    return SimpleNamespace(
        to_int=to_int, free_states=free_states, brute_sync=brute_sync, brute_async=brute_async,
        async_successors=async_successors, figure1=figure1,
    )
