"""Explicit randomness: one place that turns ``rng`` arguments into generators.

Everything that samples takes ``rng`` (a :class:`numpy.random.Generator`, an int seed or ``None``)
and converts it once at the public entry with :func:`as_generator`; child streams come from
:func:`spawn_seeds`, or from :func:`seed_sequence` and :func:`child_generator` when child ``i``
must be reachable without spawning the ones before it -- all built on
:class:`numpy.random.SeedSequence`.  This is the only module that turns seeds into streams.
"""

from __future__ import annotations

import numpy as np

from logs.errors import ParameterError

__all__ = ["as_generator", "spawn_seeds", "seed_sequence", "child_generator", "RngLike"]

RngLike = "np.random.Generator | int | None"


def as_generator(rng=None) -> np.random.Generator:
    """Return a Generator for ``rng`` (a Generator is returned as is; an int seeds a new PCG64).

    Raises
    ------
    ParameterError
        If ``rng`` is neither a Generator, a non-negative int nor None.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or (isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0):
        return np.random.default_rng(rng)
    raise ParameterError(f"The 'rng' parameter must be a numpy Generator, a non-negative int seed or None; got {rng!r}.")


def spawn_seeds(seed: int, n: int) -> list[int]:
    """Derive ``n`` independent 63-bit integer seeds from ``seed`` with ``SeedSequence.spawn``.

    Child ``i`` is the same whatever ``n`` is, so that a campaign's run ``i`` has the same seed
    whether 5 or 30 runs are asked for.
    """
    children = np.random.SeedSequence(int(seed)).spawn(int(n))
    return [int(c.generate_state(1, dtype=np.uint64)[0]) >> 1 for c in children]


def seed_sequence(rng=None) -> np.random.SeedSequence:
    """The seed sequence that child streams of ``rng`` derive from (an int seed is used as is).

    A Generator contributes one draw (so the result depends on its state); None gives fresh
    entropy.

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
    """The generator of child ``index`` of ``root``: the same stream as ``root.spawn(index + 1)[index]``.

    >>> root = np.random.SeedSequence(7)
    >>> a = child_generator(root, 3).integers(0, 2**32, 4)
    >>> b = np.random.default_rng(np.random.SeedSequence(7).spawn(4)[3]).integers(0, 2**32, 4)
    >>> bool((a == b).all())
    True
    """
    return np.random.default_rng(np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, int(index))))
