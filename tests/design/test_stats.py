"""Exact statistics: Clopper-Pearson, Fisher, exact McNemar, seeded bootstrap of medians."""

from __future__ import annotations

import numpy as np
import pytest

from design.stats import count_ci, fisher, fmt_count, fmt_median, mcnemar, median_ci, runs_needed
from logs.errors import ParameterError


def test_clopper_pearson_against_beta_quantiles():
    from scipy.stats import beta

    for k, n in ((0, 30), (3, 30), (30, 30), (1, 1), (7, 19)):
        lo, hi = count_ci(k, n)
        assert lo == pytest.approx(beta.ppf(0.025, k, n - k + 1) if k else 0.0, abs=1e-9)
        assert hi == pytest.approx(beta.ppf(0.975, k + 1, n - k) if k < n else 1.0, abs=1e-9)
    assert fmt_count(3, 30) == "3/30 [0.021, 0.265]"
    assert all(np.isnan(count_ci(0, 0)))
    with pytest.raises(ParameterError, match=r"The 'k' parameter \(a count\) must be an int in \[0, n = 30\]; got 31"):
        count_ci(31, 30)


def test_fisher_and_mcnemar_by_hand():
    from math import comb

    # 1/30 against 3/30: two-sided Fisher sums the tables no more likely than the observed one
    def p_table(a):
        return comb(30, a) * comb(30, 4 - a) / comb(60, 4)
    obs = p_table(1)
    assert fisher(1, 30, 3, 30) == pytest.approx(sum(p_table(a) for a in range(5) if p_table(a) <= obs * (1 + 1e-7)))
    assert fisher(3, 30, 3, 30) == pytest.approx(1.0)
    # McNemar: 16 vs 1 discordant pairs = a binomial test of 16 of 17
    assert mcnemar(16, 1) == pytest.approx(2 * sum(comb(17, i) for i in (0, 1)) / 2 ** 17)
    assert mcnemar(0, 0) == 1.0 and mcnemar(3, 3) == 1.0
    with pytest.raises(ParameterError, match="'only_first' parameter"):
        mcnemar(-1, 2)


def test_bootstrap_median_is_seeded_and_sane():
    x = np.random.default_rng(3).random(30)
    a, b = median_ci(x, seed=1), median_ci(x, seed=1)
    assert a == b  # same data and seed, same interval
    assert a[0] <= np.median(x) <= a[1] and x.min() <= a[0] and a[1] <= x.max()
    assert median_ci([0.5, 0.5, np.nan]) == (0.5, 0.5)
    assert all(np.isnan(median_ci([])))
    assert fmt_median([0.2, 0.2]) == "0.200 [0.200, 0.200]"


def test_runs_needed_for_1_in_30_against_3_in_30():
    n = runs_needed(1 / 30, 3 / 30)
    assert 250 <= n <= 320  # "≈ 300 runs per side for 90 % power"
    with pytest.raises(ParameterError, match="must differ"):
        runs_needed(0.1, 0.1)
