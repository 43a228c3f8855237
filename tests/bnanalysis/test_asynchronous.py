"""Asynchronous landscapes against networkx on the explicit asynchronous state graph."""

from __future__ import annotations

import numpy as np
import pytest

from sim.coupling import Coupling
from sim.network import random_network
from bnanalysis.asynchronous import asynchronous_landscape
from bnanalysis.errors import LandscapeTooLargeError



def test_figure1_asynchronous(fig1):
    wl = asynchronous_landscape(fig1).autonomous
    # the synchronous cycle {001, 010} is not an asynchronous attractor
    assert [(a.state_strings(3), a.basin_size, a.weak_basin_size) for a in wl] == [(["000"], 1, 6), (["111"], 2, 7)]
    assert wl.attractor_of.tolist() == [0, -1, -1, -1, -1, -1, 1, 1]  # local = full here; 011 -> 111 only


def _cases():
    rng = np.random.default_rng(777)
    out = []
    for i in range(40):
        n = int(rng.integers(3, 11))
        k = int(rng.integers(1, min(4, n - 1) + 1))
        m = int(rng.integers(0, min(3, n - 1) + 1))
        out.append((n, k, m, 500 + i))
    return out


@pytest.mark.parametrize("n,k,m,seed", _cases())
def test_asynchronous_equals_networkx_brute_force(n, k, m, seed, ref):
    rng = np.random.default_rng(seed)
    net = random_network(n, k, rng=seed, self_loops=bool(seed % 5 == 0))
    inputs = tuple(int(j) for j in rng.choice(n, size=m, replace=False))
    land = asynchronous_landscape(net, inputs=inputs, outputs=())
    for wl in land:
        clamped = {} if wl.word is None else dict(zip(inputs, wl.word))
        atts, reach, _ = ref.brute_async(net, clamped)
        assert sorted(map(sorted, atts)) == [list(a.states) for a in wl.attractors]
        idx = {min(c): i for i, c in enumerate(atts)}
        for a in wl.attractors:
            i = idx[min(a.states)]
            assert a.weak_basin_size == sum(i in r for r in reach.values())
            assert a.basin_size == sum(r == {i} for r in reach.values())
        states = np.array(sorted(reach), np.int64)
        lab, _ = wl.locate(states)
        for s, la in zip(states, lab):
            r = reach[int(s)]
            if len(r) == 1:
                assert min(wl.attractors[la].states) == min(atts[next(iter(r))])
            else:
                assert la == -1


def test_asynchronous_robot_words_and_too_large_error():
    net = random_network(12, 3, rng=3)
    land = asynchronous_landscape(net, Coupling(), words="possible")
    assert len(land.words) == 16 and all(wl.update == "asynchronous" for wl in land)
    with pytest.raises(LandscapeTooLargeError) as e:
        asynchronous_landscape(random_network(20, 3, rng=0), Coupling())
    assert str(e.value) == (
        "The asynchronous state graph of the autonomous network has 2**20 = 1048576 states (20 free nodes), "
        "more than the limit of 2**16 ('max_nodes'); use the synchronous landscape with method='sample' to "
        "estimate basins from random initial states, or autonomous=False."
    )
