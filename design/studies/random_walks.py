"""Random walks over the one-flip error landscape: autocorrelation, correlation length, neutral walks.

A *random walk* applies one-flip moves drawn like the descent's (a free node uniformly, then a row
of its truth table uniformly) and accepts every one; the series of errors ``E_0, E_1, ...`` along it
measures how rugged the landscape is.  Its autocorrelation at lag ``s`` (Weinberger 1990) is
estimated by

    r(s) = sum_{t < n - s} (E_t - m)(E_{t+s} - m) / sum_t (E_t - m)^2,   m = mean(E),

and the *correlation length* is ``l = -1 / ln r(1)``: the number of random flips after which the
error has "forgotten" where the walk started.  On an *additive* landscape (each entry contributes
independently; :class:`AdditiveFlipLandscape`) of ``M`` entries ``r(s) = (1 - 2/M)**s`` exactly, so
``l = -1 / ln(1 - 2/M) ≈ M / 2``: a smooth landscape; a rugged one has a much shorter ``l``.

A *neutral walk* only moves to neighbours of the same error (within a tolerance) and counts how
big the plateau is (distinct networks visited, the largest Hamming distance reached from the
start), how often a proposal is neutral (the *neutral degree*), and how often it would escape
downwards (an improving neighbour: the *escape rate*).  The paper's "phototaxis only" networks
(E ≈ 0.5) sit on such plateaus.

The walks run on any :class:`FlipLandscape`: the robot's error (:class:`NetworkFlipLandscape`,
exact and incremental through :class:`design.evaluator.FlipEvaluator`) or a synthetic landscape
whose answer is known.  Many walks on Dask: :mod:`design.studies.walk_study`.

Examples
--------
>>> import numpy as np
>>> phi = 0.8; rng = np.random.default_rng(0); x = np.zeros(20000)
>>> for t in range(1, x.size): x[t] = phi * x[t - 1] + rng.standard_normal()
>>> bool(abs(autocorrelation(x, 3)[1] - phi) < 0.02)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from design.config import DesignConfig
from design.evaluator import NEUTRAL_UNSIMULATED, FlipEvaluator
from logs.errors import ParameterError
from sim.network import BooleanNetwork
from sim.rng import as_generator
from sim.trials import TrialBatch
from design.studies.neighbourhood import NEUTRAL_TOLERANCE
from design.studies.trialsets import fit_config, study_sets

__all__ = [
    "FlipLandscape",
    "NetworkFlipLandscape",
    "AdditiveFlipLandscape",
    "RandomWalk",
    "NeutralWalk",
    "random_walk",
    "neutral_walk",
    "autocorrelation",
    "correlation_length",
]


@runtime_checkable
class FlipLandscape(Protocol):
    """A landscape of bit tables under one-entry flips, walked by :func:`random_walk` and :func:`neutral_walk`.

    Attributes
    ----------
    free : ndarray of int
        The nodes whose entries may flip (drawn uniformly).
    sizes : ndarray of int
        ``sizes[node]``: the number of rows of ``node`` (drawn uniformly).
    error : float
        The error of the current point.
    """

    free: np.ndarray
    sizes: np.ndarray
    error: float

    def propose(self, node: int, row: int) -> tuple[float, bool]:
        """Flip entry (node, row); return (the candidate's error, whether any trial reads the entry)."""

    def accept(self) -> None:
        """Keep the proposed flip."""

    def reject(self) -> None:
        """Undo the proposed flip."""

    def bits(self) -> np.ndarray:
        """The current tables (a copy), to tell points apart and measure Hamming distances."""


class NetworkFlipLandscape:
    """The robot's training error as a flip landscape (exact; incremental re-simulation).

    Parameters
    ----------
    net : BooleanNetwork
        The starting network.
    config : DesignConfig, optional
        Coupling, world and training set (default: the paper's).
    batch : TrialBatch, optional
        Evaluate on this batch instead of ``config``'s last-phase training set.
    """

    def __init__(self, net: BooleanNetwork, config: DesignConfig | None = None, *, batch: TrialBatch | None = None) -> None:
        if not isinstance(net, BooleanNetwork):
            raise ParameterError(f"The 'net' parameter must be a BooleanNetwork; got {type(net).__name__}.")
        config = fit_config(net, config if config is not None else DesignConfig())
        if batch is None:
            batch = study_sets(config, test=False).train
        self.network = net
        self.config = config
        tdef = config.task_def()
        self._ev = FlipEvaluator(tdef.kernel_network(net), config.coupling, config.world, shortcuts=True,
                                 task=tdef)
        self._ev.set_batch(batch)
        self.free = np.asarray(self._ev.kn.free, dtype=np.int64)
        self.sizes = (1 << self._ev.kn.k).astype(np.int64)

    @property
    def error(self) -> float:
        """Mean training error of the current network."""
        return self._ev.error

    def propose(self, node: int, row: int) -> tuple[float, bool]:
        status, e = self._ev.propose_flip(int(node), int(row), np.inf)
        return float(e), status not in NEUTRAL_UNSIMULATED

    def accept(self) -> None:
        self._ev.accept()

    def reject(self) -> None:
        self._ev.reject()

    def bits(self) -> np.ndarray:
        return self._ev.kn.tables.copy()

    def current_network(self) -> BooleanNetwork:
        """The current network (the start with the accepted flips)."""
        kn = self._ev.kn
        return self.network.with_tables([kn.tables[i, : t.size] for i, t in enumerate(self.network.tables)])


class AdditiveFlipLandscape:
    """A synthetic landscape with a known answer: ``E(x) = offset + sum_{i,r} weights[i, r] * x[i, r]``.

    Every entry contributes independently (an NK landscape with K = 0), so a random walk's
    autocorrelation is ``(1 - 2/M)**s`` for ``M = weights.size`` entries.  Entries with weight 0 are
    neutral and reported as unread.

    Parameters
    ----------
    weights : array_like of shape (F, R), float
        ``F`` "nodes" of ``R`` rows each.
    bits : array_like of shape (F, R) of {0, 1}, optional
        The starting point (default: uniform random bits from ``rng``).
    offset : float, default=0.0
    rng : Generator, int or None
    """

    def __init__(self, weights, bits=None, *, offset: float = 0.0, rng=None) -> None:
        w = np.asarray(weights, dtype=np.float64)
        if w.ndim != 2 or w.size == 0:
            raise ParameterError(f"The 'weights' parameter must be a non-empty 2-d array; got shape {w.shape}.")
        if bits is None:
            bits = as_generator(rng).integers(0, 2, size=w.shape)
        b = np.asarray(bits, dtype=np.int64)
        if b.shape != w.shape or not np.isin(b, (0, 1)).all():
            raise ParameterError(f"The 'bits' parameter must be 0/1 of shape {w.shape}; got shape {b.shape}.")
        self.weights = w
        self._bits = b.copy()
        self.offset = float(offset)
        self.free = np.arange(w.shape[0], dtype=np.int64)
        self.sizes = np.full(w.shape[0], w.shape[1], dtype=np.int64)
        self.error = float(offset + (w * b).sum())
        self._pending: tuple[int, int, float] | None = None

    def propose(self, node: int, row: int) -> tuple[float, bool]:
        d = self.weights[node, row] * (1 - 2 * self._bits[node, row])
        self._pending = (node, row, self.error + d)
        return self.error + d, bool(self.weights[node, row] != 0)

    def accept(self) -> None:
        node, row, e = self._pending
        self._bits[node, row] ^= 1
        self.error = e
        self._pending = None

    def reject(self) -> None:
        self._pending = None

    def bits(self) -> np.ndarray:
        return self._bits.copy()


def _check_landscape(landscape) -> None:
    if not isinstance(landscape, FlipLandscape):
        raise ParameterError(f"The 'landscape' parameter must be a FlipLandscape; got {type(landscape).__name__}.")


def _check_steps(steps, name: str = "steps") -> int:
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ParameterError(f"The '{name}' parameter must be a positive int; got {steps!r}.")
    return int(steps)


def _draw(landscape, g: np.random.Generator) -> tuple[int, int]:
    node = int(landscape.free[g.integers(landscape.free.size)])
    return node, int(g.integers(landscape.sizes[node]))


@dataclass(frozen=True)
class RandomWalk:
    """A random walk of accepted one-flip moves.

    Attributes
    ----------
    errors : ndarray of shape (steps + 1,), float64
        ``errors[0]`` is the start's error, ``errors[t]`` the error after ``t`` flips.
    moves : ndarray of shape (steps, 2), int64
        The (node, row) flipped at each step.
    read : ndarray of shape (steps,), bool
        Whether some trial read the flipped entry (False: the move was neutral for free).
    """

    errors: np.ndarray
    moves: np.ndarray
    read: np.ndarray

    @property
    def steps(self) -> int:
        """Number of moves."""
        return self.moves.shape[0]

    def autocorrelation(self, max_lag: int = 50, *, burn_in: int = 0) -> np.ndarray:
        """:func:`autocorrelation` of ``errors[burn_in:]``."""
        return autocorrelation(self.errors[burn_in:], max_lag)


def random_walk(landscape: FlipLandscape, steps: int, rng=None) -> RandomWalk:
    """Walk ``steps`` random one-flip moves (every move accepted) from the landscape's current point.

    Moves are drawn like the descent's: a free node uniformly, then one of its rows uniformly.
    The landscape is left at the walk's end point.

    Parameters
    ----------
    landscape : FlipLandscape
    steps : int
    rng : Generator, int or None

    Returns
    -------
    RandomWalk
    """
    _check_landscape(landscape)
    steps = _check_steps(steps)
    g = as_generator(rng)
    errors = np.empty(steps + 1)
    moves = np.empty((steps, 2), dtype=np.int64)
    read = np.empty(steps, dtype=bool)
    errors[0] = landscape.error
    for t in range(steps):
        node, row = _draw(landscape, g)
        e, read[t] = landscape.propose(node, row)
        landscape.accept()
        errors[t + 1] = e
        moves[t] = node, row
    return RandomWalk(errors, moves, read)


def autocorrelation(series, max_lag: int | None = None) -> np.ndarray:
    """Autocorrelation ``r(0..max_lag)`` of a series (the standard biased estimator, ``r(0) = 1``).

    Parameters
    ----------
    series : array_like of shape (n,) or (w, n)
        One series, or ``w`` series of equal length whose autocorrelations are averaged.
    max_lag : int, optional
        Largest lag (default ``n // 4``; at most ``n - 1``).

    Returns
    -------
    ndarray of shape (max_lag + 1,), float64
        NaN for a constant series (no variance).

    Raises
    ------
    ParameterError
        If the series has fewer than 2 values or ``max_lag`` is negative or ``>= n``.
    """
    x = np.asarray(series, dtype=np.float64)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] < 2:
        raise ParameterError(f"The 'series' parameter must hold at least 2 values per series; got shape {np.shape(series)}.")
    n = x.shape[1]
    if max_lag is None:
        max_lag = max(1, n // 4)
    if isinstance(max_lag, bool) or not isinstance(max_lag, (int, np.integer)) or not 0 <= max_lag < n:
        raise ParameterError(f"The 'max_lag' parameter must be an int in [0, {n - 1}]; got {max_lag!r}.")
    d = x - x.mean(axis=1, keepdims=True)
    var = (d * d).sum(axis=1)
    out = np.full((x.shape[0], max_lag + 1), np.nan)
    ok = var > 0
    for s in range(max_lag + 1):
        out[ok, s] = (d[ok, : n - s] * d[ok, s:]).sum(axis=1) / var[ok]
    return np.nanmean(out, axis=0) if ok.any() else out[0]


def correlation_length(acf, *, method: str = "lag1") -> float:
    """Correlation length of a landscape from a walk's autocorrelation.

    Parameters
    ----------
    acf : array_like of shape (L + 1,)
        From :func:`autocorrelation` (``acf[0] = 1``).
    method : {"lag1", "efold"}, default="lag1"
        ``"lag1"``: ``-1 / ln r(1)`` (Weinberger; exact for an AR(1) series and an additive
        landscape).  ``"efold"``: the first lag at which ``r`` falls below ``1/e``, linearly
        interpolated (NaN if it never does within the lags given).

    Returns
    -------
    float
        ``inf`` when ``r(1) >= 1``, 0 when ``r(1) <= 0``, NaN when undefined.
    """
    a = np.asarray(acf, dtype=np.float64)
    if a.ndim != 1 or a.size < 2:
        raise ParameterError(f"The 'acf' parameter must have at least lags 0 and 1; got shape {a.shape}.")
    if method == "lag1":
        r1 = a[1]
        if math.isnan(r1):
            return float("nan")
        if r1 >= 1.0:
            return float("inf")
        if r1 <= 0.0:
            return 0.0
        return -1.0 / math.log(r1)
    if method == "efold":
        target = math.exp(-1.0)
        below = np.flatnonzero(a < target)
        if below.size == 0:
            return float("nan")
        s = int(below[0])
        if s == 0:
            return 0.0
        return float(s - 1 + (a[s - 1] - target) / (a[s - 1] - a[s]))
    raise ParameterError(f"The 'method' parameter must be 'lag1' or 'efold'; got {method!r}.")


@dataclass(frozen=True)
class NeutralWalk:
    """Statistics of a neutral walk (moves only to neighbours of equal error).

    Attributes
    ----------
    error : float
        The plateau's error (the start's).
    proposals : int
        Neighbours proposed (the walk's length).
    neutral : int
        Proposals that were neutral (and so taken); ``unread`` of them flipped an entry no trial reads.
    unread : int
    improving, worsening : int
        Proposals that would leave the plateau downwards / upwards (rejected).
    distinct : int
        Distinct networks visited, the start included: a lower bound of the plateau's size.
    max_distance : int
        Largest Hamming distance (truth-table entries) from the start reached.
    final_distance : int
        Hamming distance from the start at the end.
    first_escape : int
        1-based index of the first improving proposal (-1: none found).
    """

    error: float
    proposals: int
    neutral: int
    unread: int
    improving: int
    worsening: int
    distinct: int
    max_distance: int
    final_distance: int
    first_escape: int

    @property
    def neutral_degree(self) -> float:
        """Fraction of proposals that were neutral (an estimate of the plateau's neutral degree)."""
        return self.neutral / self.proposals

    @property
    def escape_rate(self) -> float:
        """Fraction of proposals that were improving: how easily the plateau is left downwards."""
        return self.improving / self.proposals

    def to_dict(self) -> dict:
        """The fields and the two rates, as plain values."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d.update(neutral_degree=self.neutral_degree, escape_rate=self.escape_rate)
        return d


def neutral_walk(landscape: FlipLandscape, steps: int, rng=None, *, tolerance: float = NEUTRAL_TOLERANCE) -> NeutralWalk:
    """Walk the plateau the landscape's current point sits on: ``steps`` proposals, neutral ones taken.

    Parameters
    ----------
    landscape : FlipLandscape
    steps : int
        Number of proposals.
    rng : Generator, int or None
    tolerance : float, default=NEUTRAL_TOLERANCE
        A neighbour is neutral when its error is within this of the plateau's.

    Returns
    -------
    NeutralWalk
    """
    _check_landscape(landscape)
    steps = _check_steps(steps)
    g = as_generator(rng)
    e0 = landscape.error
    start = landscape.bits()
    seen = {start.tobytes()}
    dist = max_d = 0
    neutral = unread = improving = worsening = 0
    first = -1
    for t in range(steps):
        node, row = _draw(landscape, g)
        e, was_read = landscape.propose(node, row)
        if abs(e - e0) <= tolerance:
            landscape.accept()
            neutral += 1
            unread += not was_read
            cur = landscape.bits()
            seen.add(cur.tobytes())
            dist += 1 if cur[node, row] != start[node, row] else -1
            max_d = max(max_d, dist)
        else:
            landscape.reject()
            if e < e0:
                improving += 1
                if first < 0:
                    first = t + 1
            else:
                worsening += 1
    return NeutralWalk(float(e0), steps, neutral, unread, improving, worsening, len(seen), max_d, dist, first)
