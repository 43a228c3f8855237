"""From per-step scores to a trial's error E.

A trial is split into *phases* by its claps: phase 0 is steps ``1..c_1``, phase ``i`` is
``c_i + 1 .. c_{i+1}``, the last phase ends at T.  Even phases ask for phototaxis (score 1 when a
move brings the robot strictly nearer the light), odd phases for antiphototaxis (strictly farther).

The error is ``E = sum_p w_p (1 - S_p / L_p)`` over the non-empty phases, with ``S_p`` the phase's
score sum and ``L_p`` its length.  Phototaxis phases share the weight ``alpha`` equally,
antiphototaxis phases share ``1 - alpha``; with one clap this is the paper's
``E = alpha (1 - sum_{t<=t_c} s_t / t_c) + (1 - alpha)(1 - sum_{t>t_c} s_t / (T - t_c))``, and
without a clap (or without a non-empty antiphototaxis phase) ``E = 1 - sum s_t / T``.

Since the weights sum to 1, ``E = 1 - sum_p c_p S_p`` with ``c_p = w_p / L_p``; every zero score in
phase p adds ``c_p`` to a lower bound of E, which is what early rejection uses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from logs.errors import ParameterError

__all__ = ["phase_layout", "phase_coefficients", "trial_error", "errors_from_sums", "phase_of_steps"]


def phase_layout(claps: Sequence[int], steps: int, alpha: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Lengths and weights of the phases of a trial.

    Parameters
    ----------
    claps : sequence of int
        Clap steps, strictly increasing, each in 1..T.
    steps : int
        Trial length T.
    alpha : float, default=0.5

    Returns
    -------
    lengths : ndarray of shape (len(claps) + 1,), dtype=int64
    weights : ndarray of shape (len(claps) + 1,), dtype=float64
        Zero for empty phases; the others sum to 1.
    """
    if not 0.0 <= alpha <= 1.0:
        raise ParameterError(f"The 'alpha' parameter must be in [0, 1]; got {alpha!r}.")
    c = [0, *[int(v) for v in claps], int(steps)]
    for a, b in zip(c[1:-1], c[2:-1]):
        if b <= a:
            raise ParameterError(f"The 'claps' parameter must be strictly increasing; got {list(claps)}.")
    for v in c[1:-1]:
        if not 1 <= v <= steps:
            raise ParameterError(f"A clap step must be in 1..T = {steps}; got {v}.")
    lengths = np.diff(np.array(c, dtype=np.int64))
    towards = (np.arange(lengths.size) % 2 == 0) & (lengths > 0)
    away = (np.arange(lengths.size) % 2 == 1) & (lengths > 0)
    weights = np.zeros(lengths.size, dtype=np.float64)
    if away.any():
        weights[towards] = alpha / towards.sum()
        weights[away] = (1.0 - alpha) / away.sum()
    else:
        weights[towards] = 1.0 / towards.sum()
    return lengths, weights


def phase_coefficients(claps: Sequence[int], steps: int, alpha: float = 0.5) -> np.ndarray:
    """``c_p = w_p / L_p`` (0 for empty phases), so that ``E = 1 - sum_p c_p S_p``."""
    lengths, weights = phase_layout(claps, steps, alpha)
    out = np.zeros(lengths.size, dtype=np.float64)
    nz = lengths > 0
    out[nz] = weights[nz] / lengths[nz]
    return out


def errors_from_sums(sums: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Errors of many trials from their phase score sums.

    Parameters
    ----------
    sums : ndarray of shape (n_trials, n_phases), integer
    coef : ndarray of shape (n_trials, n_phases), float64 (zero-padded)

    Returns
    -------
    ndarray of shape (n_trials,), dtype=float64
    """
    return 1.0 - (coef * sums).sum(axis=1)


def phase_of_steps(claps: Sequence[int], steps: int) -> np.ndarray:
    """Phase index of each step 1..T, int64 array of shape (T,)."""
    t = np.arange(1, steps + 1)
    return np.searchsorted(np.asarray(sorted(claps), dtype=np.int64), t, side="left").astype(np.int64)


def trial_error(scores: Sequence[int], claps: Sequence[int], alpha: float = 0.5) -> float:
    """E of one trial from its per-step scores ``s_1..s_T`` (a readable reference).

    Examples
    --------
    >>> trial_error([1, 1, 0, 0], claps=[2])        # perfect before and after the clap? no: after = 0
    0.5
    >>> trial_error([1, 0, 1, 1], claps=[])
    0.25
    """
    s = np.asarray(scores, dtype=np.int64)
    steps = s.size
    lengths, weights = phase_layout(claps, steps, alpha)
    phase = phase_of_steps(claps, steps)
    sums = np.bincount(phase, weights=s, minlength=lengths.size)
    e = 0.0
    for p in range(lengths.size):
        if lengths[p] > 0:
            e += weights[p] * (1.0 - sums[p] / lengths[p])
    return float(e)
