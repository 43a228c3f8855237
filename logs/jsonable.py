"""Conversion of Python/numpy values to strict JSON (as Foxglove and every JSON parser read it)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from logs.errors import ParameterError

__all__ = ["to_jsonable", "json_dumps"]


def to_jsonable(value: Any, *, name: str = "value") -> Any:
    """Return ``value`` with numpy scalars/arrays, tuples and paths turned into plain JSON types.

    Non-finite floats (NaN, ±inf) become ``None`` (JSON ``null``), because strict JSON has no
    spelling for them; a DataFrame built from the rows shows them as NaN again.

    Parameters
    ----------
    value : object
        Nested dicts (string keys), lists, tuples, numbers, strings, booleans, None, numpy
        scalars and arrays, :class:`os.PathLike`.
    name : str, default="value"
        The parameter name used in the error message.

    Returns
    -------
    object
        A value :func:`json.dumps` accepts with ``allow_nan=False``.

    Raises
    ------
    ParameterError
        If something in ``value`` has no JSON form.

    Examples
    --------
    >>> import numpy as np
    >>> to_jsonable({"a": np.int64(3), "b": np.array([True, False]), "c": float("nan")})
    {'a': 3, 'b': [True, False], 'c': None}
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)) and not isinstance(value, np.bool_):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist(), name=name)
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                if isinstance(k, (int, np.integer)):
                    k = str(int(k))
                else:
                    raise ParameterError(f"The '{name}' parameter must have string keys; got the key {k!r}.")
            out[k] = to_jsonable(v, name=name)
        return out
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v, name=name) for v in value]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise ParameterError(
        f"The '{name}' parameter must be JSON-serialisable; got a value of type {type(value).__name__}: {value!r:.80}."
    )


def json_dumps(value: Any, *, name: str = "value", indent: int | None = None) -> str:
    """Strict JSON text of ``value`` after :func:`to_jsonable` (no NaN, UTF-8 kept as is)."""
    return json.dumps(to_jsonable(value, name=name), allow_nan=False, ensure_ascii=False, indent=indent)
