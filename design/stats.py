"""Exact statistics for what a campaign reports: counts out of n runs and medians.

* :func:`count_ci` -- the Clopper–Pearson ("exact") 95 % interval of a proportion k/n
  (``scipy.stats.binomtest(k, n).proportion_ci(method='exact')``).  It never undercovers; with
  n = 30 a count of 3 gives [0.021, 0.265].
* :func:`fisher` -- Fisher's exact test of two independent counts k1/n1 and k2/n2 (two campaigns, a
  campaign and the paper), two-sided.
* :func:`mcnemar` -- the exact (binomial) McNemar test of *paired* successes (the same starting
  networks under two methods or two settings): a two-sided binomial test of the runs only the first
  solved among the runs exactly one of the two solved.
* :func:`median_ci` -- a seeded percentile-bootstrap 95 % interval of a median
  (``scipy.stats.bootstrap``, 9,999 resamples); the same data and seed give the same interval.
* :func:`fmt_count` / :func:`fmt_median` -- how summaries print them: ``3/30 [0.021, 0.265]``.

scipy is imported inside the functions (the CLI's start-up must not pay for it).

Examples
--------
>>> lo, hi = count_ci(3, 30)
>>> round(lo, 3), round(hi, 3)
(0.021, 0.265)
>>> round(fisher(1, 30, 3, 30), 3)
0.612
>>> mcnemar(16, 1) < 0.001
True
"""

from __future__ import annotations

import numpy as np

from logs.errors import ParameterError

__all__ = ["CONFIDENCE", "BOOTSTRAP_RESAMPLES", "count_ci", "fisher", "mcnemar", "median_ci", "fmt_count", "fmt_median", "runs_needed"]

CONFIDENCE = 0.95
"""Confidence level of every interval reported."""
BOOTSTRAP_RESAMPLES = 9999
"""Bootstrap resamples of :func:`median_ci`."""


def _check_count(k, n, what: str = "k") -> tuple[int, int]:
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 0:
        raise ParameterError(f"The 'n' parameter (number of runs) must be a non-negative int; got {n!r}.")
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or not 0 <= k <= n:
        raise ParameterError(f"The '{what}' parameter (a count) must be an int in [0, n = {n}]; got {k!r}.")
    return int(k), int(n)


def count_ci(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Clopper–Pearson interval of the proportion ``k / n``; ``(nan, nan)`` when ``n == 0``.

    Raises
    ------
    ParameterError
        If ``n`` is negative or ``k`` is not in [0, n].
    """
    k, n = _check_count(k, n)
    if n == 0:
        return (float("nan"), float("nan"))
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="exact")
    return (float(ci.low), float(ci.high))


def fisher(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p-value of Fisher's exact test of k1/n1 against k2/n2 (independent samples)."""
    k1, n1 = _check_count(k1, n1, "k1")
    k2, n2 = _check_count(k2, n2, "k2")
    if n1 == 0 or n2 == 0:
        return float("nan")
    from scipy.stats import fisher_exact

    return float(fisher_exact([[k1, n1 - k1], [k2, n2 - k2]]).pvalue)


def mcnemar(only_first: int, only_second: int) -> float:
    """Exact two-sided McNemar p-value from the discordant pairs (1.0 when there are none)."""
    for name, v in (("only_first", only_first), ("only_second", only_second)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
            raise ParameterError(f"The '{name}' parameter (discordant pairs) must be a non-negative int; got {v!r}.")
    if only_first + only_second == 0:
        return 1.0
    from scipy.stats import binomtest

    return float(binomtest(int(only_first), int(only_first + only_second), 0.5).pvalue)


def median_ci(values, *, seed: int = 0, confidence: float = CONFIDENCE, resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float]:
    """Percentile-bootstrap interval of the median of ``values`` (NaNs dropped), seeded.

    Returns ``(nan, nan)`` for no values and ``(v, v)`` when all values are equal.
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return (float("nan"), float("nan"))
    if np.all(x == x[0]):
        return (float(x[0]), float(x[0]))
    from scipy.stats import bootstrap

    res = bootstrap((x,), np.median, n_resamples=resamples, confidence_level=confidence, method="percentile",
                    vectorized=True, rng=np.random.default_rng(seed))
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def fmt_count(k: int, n: int) -> str:
    """``'k/n [lo, hi]'`` with the Clopper–Pearson interval of the proportion."""
    lo, hi = count_ci(k, n)
    return f"{k}/{n} [{lo:.3f}, {hi:.3f}]" if n else f"{k}/{n}"


def fmt_median(values, *, seed: int = 0) -> str:
    """``'m [lo, hi]'``: the median with its bootstrap interval."""
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if not x.size:
        return "nan"
    lo, hi = median_ci(x, seed=seed)
    return f"{np.median(x):.3f} [{lo:.3f}, {hi:.3f}]"


def runs_needed(p1: float, p2: float, *, power: float = 0.9, alpha: float = 0.05) -> int:
    """Runs per side for a two-sided test of p1 against p2 to reach ``power`` (normal approximation).

    A planning figure, not a test: e.g. 1/30 against 3/30 needs about 300 runs per side for 90 % power.
    """
    from scipy.stats import norm

    for name, v in (("p1", p1), ("p2", p2)):
        if not 0.0 < v < 1.0:
            raise ParameterError(f"The '{name}' parameter must be in (0, 1); got {v!r}.")
    if p1 == p2:
        raise ParameterError("The 'p1' and 'p2' parameters must differ.")
    za, zb = norm.ppf(1 - alpha / 2), norm.ppf(power)
    pbar = (p1 + p2) / 2
    n = (za * np.sqrt(2 * pbar * (1 - pbar)) + zb * np.sqrt(p1 * (1 - p1) + p2 * (1 - p2))) ** 2 / (p1 - p2) ** 2
    return int(np.ceil(n))
