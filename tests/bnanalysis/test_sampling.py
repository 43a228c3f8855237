"""Sampled landscapes: estimates labelled as such, intervals that contain the exact fractions, seeds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from logs.errors import ParameterError
from sim.coupling import Coupling
from sim.network import random_network
from bnanalysis.attractors import synchronous_landscape
from bnanalysis.sampling import SamplingOptions, clopper_pearson_interval, wilson_interval


def test_figure1_estimates_are_labelled_and_contain_the_exact_fractions(fig1):
    land = synchronous_landscape(fig1, method="sample", rng=3, sampling=SamplingOptions(n_samples=4000))
    wl = land.autonomous
    assert wl.method == "sampled" and wl.estimated and wl.n_samples == 4000 and wl.n_unresolved == 0
    assert [a.state_strings(3) for a in wl] == [["000"], ["010", "001"], ["111"]]
    for a, exact in zip(wl, (1 / 8, 2 / 8, 5 / 8)):
        assert a.estimated and a.ci[0] <= exact <= a.ci[1]
        assert a.basin_size == pytest.approx(a.basin_fraction * 8)
    assert "ESTIMATED from 4000 random initial states" in wl.summary()


@pytest.mark.parametrize("interval", ["wilson", "clopper-pearson"])
def test_intervals_contain_exact_fractions_on_random_networks(interval):
    opts = SamplingOptions(n_samples=3000, confidence=0.999, interval=interval)
    covered = total = 0
    for seed in range(12):
        net = random_network(12, 2 + seed % 2, rng=seed)
        exact = synchronous_landscape(net, Coupling(), words=["00000", "10110"], autonomous=True)
        est = synchronous_landscape(net, Coupling(), words=["00000", "10110"], method="sample", sampling=opts, rng=seed)
        for we, ws in zip(exact, est):
            ex = {a.states: a.basin_fraction for a in we}
            for a in ws:
                assert a.states in ex  # every sampled attractor is a real one, same cycle order
                total += 1
                covered += a.ci[0] <= ex[a.states] <= a.ci[1]
            # an attractor missed by sampling must have a tiny basin
            missed = set(ex) - {a.states for a in ws}
            assert all(ex[s] < 0.005 for s in missed)
    assert covered == total


def test_95_percent_intervals_cover_about_95_percent():
    opts = SamplingOptions(n_samples=500)
    covered = total = 0
    for seed in range(40):
        net = random_network(10, 3, rng=seed)
        wl_e = synchronous_landscape(net, words=None).autonomous
        wl_s = synchronous_landscape(net, words=None, method="sample", sampling=opts, rng=seed).autonomous
        ex = {a.states: a.basin_fraction for a in wl_e}
        for a in wl_s:
            total += 1
            covered += a.ci[0] <= ex[a.states] <= a.ci[1]
    assert covered / total >= 0.88


def test_same_seed_same_estimates_different_seed_different():
    net = random_network(14, 3, rng=5)
    opts = SamplingOptions(n_samples=2000)
    a = synchronous_landscape(net, Coupling(), method="sample", sampling=opts, rng=42)
    b = synchronous_landscape(net, Coupling(), method="sample", sampling=opts, rng=42)
    c = synchronous_landscape(net, Coupling(), method="sample", sampling=opts, rng=43)
    assert a.table().equals(b.table())
    assert not a.table()["basin_fraction"].equals(c.table()["basin_fraction"])
    # a word's estimate does not depend on which other words were asked for
    d = synchronous_landscape(net, Coupling(), words=["10110"], autonomous=False, method="sample", sampling=opts, rng=42)
    assert d["10110"].table().equals(a["10110"].table())


def test_sampled_locate_finds_known_attractors():
    net = random_network(12, 3, rng=1)
    ex = synchronous_landscape(net, words=None).autonomous
    sm = synchronous_landscape(net, words=None, method="sample", rng=0, sampling=SamplingOptions(n_samples=5000)).autonomous
    states = np.arange(0, 4096, 7)
    lab_e, d_e = ex.locate(states)
    lab_s, d_s = sm.locate(states)
    ids = {a.states: a.id for a in sm}
    mapped = np.array([ids.get(ex.attractors[i].states, -1) for i in lab_e])
    assert (lab_s == mapped).all()
    assert (d_s[lab_s >= 0] == d_e[lab_s >= 0]).all()


def test_interval_formulas():
    lo, hi = wilson_interval(30, 100, 0.95)
    assert lo == pytest.approx(0.218949, abs=1e-6) and hi == pytest.approx(0.395848, abs=1e-6)
    lo, hi = clopper_pearson_interval(30, 100, 0.95)
    assert lo == pytest.approx(stats.beta.ppf(0.025, 30, 71)) and hi == pytest.approx(stats.beta.ppf(0.975, 31, 70))
    assert clopper_pearson_interval(0, 10)[0] == 0.0 and clopper_pearson_interval(10, 10)[1] == 1.0
    assert wilson_interval(0, 10)[0] == 0.0


def test_sampling_options_errors():
    with pytest.raises(ParameterError, match=r"The 'n_samples' parameter must be a positive int; got 0."):
        SamplingOptions(n_samples=0)
    with pytest.raises(ParameterError, match=r"The 'confidence' parameter must be in \(0, 1\); got 1.5."):
        SamplingOptions(confidence=1.5)
    with pytest.raises(ParameterError, match=r"The 'interval' parameter must be one of \['wilson', 'clopper-pearson'\]; got 'exact'."):
        SamplingOptions(interval="exact")
    with pytest.raises(ParameterError, match=r"The 'rng' parameter must be a numpy Generator"):
        synchronous_landscape(random_network(5, 2, rng=0), method="sample", rng=-1)
