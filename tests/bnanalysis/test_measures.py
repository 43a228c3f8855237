"""Sensitivity, Derrida curve, robustness and basin entropy against direct computations."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.network import random_network
from bnanalysis.attractors import synchronous_landscape
from bnanalysis.measures import (
    attractor_robustness,
    average_sensitivity,
    basin_entropy,
    derrida_curve,
    measures_table,
    sensitivities,
)



def to_int(bits) -> int:
    """State int of a bit array (bit i = node i)."""
    return int(sum(1 << i for i, b in enumerate(bits) if b))


def test_figure1_measures(fig1):
    assert sensitivities(fig1).tolist() == [1.0, 1.0, 1.0]
    dc = derrida_curve(fig1)
    assert dc["exact"].all() and dc["h_next"].tolist() == [1.0, 1.5, 1.5]
    land = synchronous_landscape(fig1)
    p = np.array([1, 2, 5]) / 8
    assert basin_entropy(land.autonomous) == pytest.approx(-(p * np.log(p)).sum())
    assert basin_entropy(land.autonomous, base=2) == pytest.approx(-(p * np.log2(p)).sum())
    rob = attractor_robustness(land)
    # 000: flips 100, 010, 001 -> basins 111, cycle, cycle: 0/3; cycle {010, 001}: flips 110,000,011,101,011,000 -> 0/6 ...
    assert rob["robustness"].tolist() == [0.0, 0.0, 1.0]


def _direct_sensitivity(ref, net, clamped):
    out = []
    for i in range(net.n):
        if i in clamped:
            continue
        tot = 0
        states = list(ref.free_states(net, clamped))
        for s in states:
            for j in range(net.n):
                if j in clamped:
                    continue
                t = s.copy()
                t[j] = not t[j]
                tot += net.step(s, clamped)[i] != net.step(t, clamped)[i]
        out.append(tot / len(states))
    return out


@pytest.mark.parametrize("seed", range(6))
def test_sensitivity_equals_direct_count(seed, ref):
    net = random_network(7, 1 + seed % 4, rng=seed)
    s = sensitivities(net)
    assert s == pytest.approx(_direct_sensitivity(ref, net, {}))
    c = Coupling(sound=0, light=(1, 2, 3, 4), left=5, right=6)
    w = (0, 1, 1, 0, 1)
    s = sensitivities(net, c, word=w)
    assert np.isnan(s[:5]).all()
    assert s[5:] == pytest.approx(_direct_sensitivity(ref, net, dict(zip(c.input_nodes, w))))


@pytest.mark.parametrize("seed", range(4))
def test_exact_derrida_equals_brute_force_and_d1_equals_sensitivity(seed):
    net = random_network(6, 3, rng=seed)
    dc = derrida_curve(net, exact=True)
    states = [np.array([(x >> i) & 1 for i in range(6)], bool) for x in range(64)]
    nxt = [to_int(net.step(s)) for s in states]
    for d, h in zip(dc["d"], dc["h_next"]):
        tot = cnt = 0
        for x in range(64):
            for comb in itertools.combinations(range(6), d):
                y = x ^ sum(1 << j for j in comb)
                tot += bin(nxt[x] ^ nxt[y]).count("1")
                cnt += 1
        assert h == pytest.approx(tot / cnt)
    assert dc["h_next"].iloc[0] == pytest.approx(average_sensitivity(net))


def test_sampled_derrida_is_close_and_seeded():
    net = random_network(14, 3, rng=9)
    ex = derrida_curve(net, distances=[1, 3], exact=True)
    a = derrida_curve(net, distances=[1, 3], exact=False, n_samples=20000, rng=5)
    b = derrida_curve(net, distances=[1, 3], exact=False, n_samples=20000, rng=5)
    assert a.equals(b) and not a["exact"].any()
    assert np.all(np.abs(a["h_next"] - ex["h_next"]) < 5 * a["sem"] + 1e-9)
    w = derrida_curve(net, Coupling(), word="10110", distances=[1], exact=True)
    assert w["h_next"].iloc[0] == pytest.approx(average_sensitivity(net, Coupling(), word="10110"))


def test_robustness_equals_direct_flips():
    net = random_network(9, 2, rng=3)
    land = synchronous_landscape(net, Coupling(), words=["01100"], autonomous=True)
    rob = attractor_robustness(land)
    for wl in land:
        clamped = {} if wl.word is None else dict(zip(Coupling().input_nodes, wl.word))
        free = [i for i in range(9) if i not in clamped]
        for a in wl:
            back = 0
            cyc = set(a.states)
            for s in a.states:
                for j in free:
                    x = np.array([(s >> i) & 1 for i in range(9)], bool)
                    x[j] = not x[j]
                    seen = set()
                    while to_int(x) not in seen:  # iterate until the trajectory repeats: then it is on its attractor
                        seen.add(to_int(x))
                        x = net.step(x, clamped)
                    back += to_int(x) in cyc
            r = rob[(rob.word == wl.word_string) & (rob.attractor == a.id)]["robustness"].item()
            assert r == pytest.approx(back / (len(free) * a.period))


def test_measures_table_and_errors():
    land = synchronous_landscape(random_network(10, 3, rng=0), Coupling())
    t = measures_table(land, rng=0)
    assert len(t) == 33 and t["word"].iloc[-1] == ""
    assert (t["n_attractors"] == [len(wl) for wl in land]).all()
    assert t["basin_entropy"].ge(0).all()
    ent = basin_entropy(land)
    assert ent[""] == pytest.approx(t["basin_entropy"].iloc[-1])
    with pytest.raises(ParameterError, match=r"The 'distances' parameter must hold distances in \[1, 10\] \(free nodes\); got \[0, 11\]."):
        derrida_curve(land.network, distances=[0, 1, 11])
    with pytest.raises(ParameterError, match=r"The 'exact' parameter must be 'auto', True or False; got 'yes'."):
        derrida_curve(land.network, exact="yes")
    with pytest.raises(ParameterError, match=r"An input word must be 5 bits of 0 and 1; got '0101'."):
        sensitivities(land.network, Coupling(), word="0101")
    assert math.isnan(attractor_robustness(synchronous_landscape(random_network(3, 1, rng=0), inputs=(0, 1, 2), words="all",
                                                                 autonomous=False))["robustness"].iloc[0])
