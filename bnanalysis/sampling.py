"""Synchronous attractors and *estimated* basins, by sampling random initial states.

For state spaces too large to enumerate, ``n_samples`` initial states of the free nodes are drawn
uniformly at random (from a seeded generator) and iterated until they cycle (Brent's cycle
detection, compiled, in parallel).  Each sample lands in one attractor, so the fraction of
samples reaching attractor A estimates the fraction of the state space in A's basin; its
confidence interval is the Wilson score interval (default) or the exact Clopper--Pearson
interval.  Only attractors that some sample reached are found.  Everything produced here is
labelled as an estimate (``method="sampled"``, ``Attractor.estimated``, ``Attractor.ci``).

Examples
--------
>>> tuple(round(x, 4) for x in wilson_interval(30, 100, 0.95))
(0.2189, 0.3958)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

from logs.errors import ParameterError
from sim.network import BooleanNetwork
from bnanalysis.behaviour import behaviour_name
from bnanalysis.dynamics import Clamping, find_cycles, orbit
from bnanalysis.landscape import Attractor, WordLandscape
from bnanalysis.roles import Roles
from bnanalysis.state_space import StateSpace, word_string

__all__ = [
    "SamplingOptions",
    "wilson_interval",
    "clopper_pearson_interval",
    "proportion_interval",
    "sampled_word_landscapes",
    "root_seed_sequence",
    "child_generator",
]

INTERVALS = ("wilson", "clopper-pearson")


@dataclass(frozen=True, kw_only=True)
class SamplingOptions:
    """How basins are estimated from random initial states."""

    n_samples: int = 10_000
    """Random initial states per word (default 10,000: a fraction's 95% CI is then at most about +-0.01)."""
    max_steps: int = 1_000_000
    """Steps after which a sample that has not closed a cycle is counted as unresolved."""
    confidence: float = 0.95
    """Confidence level of the basin-fraction intervals."""
    interval: str = "wilson"
    """'wilson' (score interval) or 'clopper-pearson' (exact, conservative)."""

    def __post_init__(self) -> None:
        if not isinstance(self.n_samples, (int, np.integer)) or self.n_samples < 1:
            raise ParameterError(f"The 'n_samples' parameter must be a positive int; got {self.n_samples!r}.")
        if not isinstance(self.max_steps, (int, np.integer)) or self.max_steps < 1:
            raise ParameterError(f"The 'max_steps' parameter must be a positive int; got {self.max_steps!r}.")
        if not 0.0 < float(self.confidence) < 1.0:
            raise ParameterError(f"The 'confidence' parameter must be in (0, 1); got {self.confidence!r}.")
        if self.interval not in INTERVALS:
            raise ParameterError(f"The 'interval' parameter must be one of {list(INTERVALS)}; got {self.interval!r}.")

    def to_dict(self) -> dict:
        """JSON-serialisable form."""
        return asdict(self)


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n``.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Trials, ``n >= 1``.
    confidence : float, default=0.95

    Returns
    -------
    (float, float)
        Lower and upper bound, within [0, 1].
    """
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def clopper_pearson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper--Pearson) interval of a binomial proportion ``k / n`` (see :func:`wilson_interval`)."""
    a = 1 - confidence
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def proportion_interval(k: int, n: int, confidence: float = 0.95, interval: str = "wilson") -> tuple[float, float]:
    """The interval named by ``interval`` ('wilson' or 'clopper-pearson')."""
    if interval == "wilson":
        return wilson_interval(k, n, confidence)
    return clopper_pearson_interval(k, n, confidence)


def root_seed_sequence(rng: np.random.Generator | int | None) -> np.random.SeedSequence:
    """The seed sequence all sampling streams derive from (an int seed is used as is).

    Raises
    ------
    ParameterError
        If ``rng`` is neither a Generator, a non-negative int nor None.
    """
    if isinstance(rng, np.random.Generator):
        return np.random.SeedSequence(int(rng.integers(0, 2**63)))
    if rng is None or (isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0):
        return np.random.SeedSequence(None if rng is None else int(rng))
    raise ParameterError(f"The 'rng' parameter must be a numpy Generator, a non-negative int seed or None; got {rng!r}.")


def child_generator(root: np.random.SeedSequence, index: int) -> np.random.Generator:
    """The generator of child ``index`` of ``root`` (the same as ``root.spawn(index + 1)[index]``)."""
    return np.random.default_rng(np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, int(index))))


def sampled_word_landscapes(
    net: BooleanNetwork,
    roles: Roles,
    words: Sequence[tuple[int, ...]] | None,
    options: SamplingOptions,
    generators: Sequence[np.random.Generator],
) -> list[WordLandscape]:
    """Sampled synchronous landscapes of validated words (``None``: the autonomous network).

    Trusts its arguments (see :func:`bnanalysis.attractors.synchronous_landscape`).

    Parameters
    ----------
    net : BooleanNetwork
    roles : Roles
    words : sequence of tuple of int, or None
    options : SamplingOptions
    generators : sequence of Generator
        One per word (one for the autonomous network).

    Returns
    -------
    list of WordLandscape
        With ``method="sampled"``, estimated basins and confidence intervals.
    """
    if words is None:
        cl = Clamping.of(net, ())
        items: list = [(None, StateSpace(net.n))]
        bases = np.zeros((1, net.n), np.int64)
    else:
        cl = Clamping.of(net, roles.inputs)
        items = [(w, StateSpace(net.n, roles.inputs, w)) for w in words]
        bases = cl.bases(np.array(words, np.int64).reshape(len(words), roles.m))
    n = int(options.n_samples)
    out = []
    for (word, space), base, g in zip(items, bases, generators):
        f = space.n_free
        x0 = g.integers(0, 1 << f, size=n, dtype=np.int64) if f else np.zeros(n, np.int64)
        rep, period, _ = find_cycles(cl, base, x0, int(options.max_steps))
        ok = rep >= 0
        reps, first, counts = np.unique(rep[ok], return_index=True, return_counts=True)
        periods = period[ok][first]
        ws = word_string(word)
        atts = []
        for i, (r, p, c) in enumerate(zip(reps, periods, counts)):
            full = space.to_full(orbit(cl, base, int(r), int(p)))
            o = tuple(tuple(int((s >> j) & 1) for j in roles.outputs) for s in full)
            frac = int(c) / n
            atts.append(
                Attractor(
                    word=ws,
                    id=i,
                    states=tuple(int(s) for s in full),
                    outputs=o,
                    behaviour=behaviour_name(o),
                    basin_size=frac * space.n_states,
                    basin_fraction=frac,
                    estimated=True,
                    ci=proportion_interval(int(c), n, float(options.confidence), options.interval),
                )
            )
        out.append(
            WordLandscape(
                word=word,
                possible=True if word is None else roles.is_possible(word),
                space=space,
                clamping=cl,
                base=base,
                attractors=atts,
                update="synchronous",
                method="sampled",
                n_samples=n,
                n_unresolved=int((~ok).sum()),
                options=options.to_dict(),
            )
        )
    return out
