"""Block tables: numpy structured arrays stored as MCAP messages, one message per block of rows.

A *table channel* has

* message encoding ``"bnrobotics.npblock"``: each message is the raw little-endian bytes of a
  C-contiguous structured array (``array.tobytes()``), any number of rows;
* schema encoding ``"bnrobotics.dtype"``: the schema data is UTF-8 JSON describing the dtype,
  enough to rebuild it exactly with :func:`dtype_from_json`::

      {"itemsize": 40,
       "fields": [{"name": "trial", "type": "<u4", "shape": [], "offset": 0},
                  ...,
                  {"name": "state", "type": "|u1", "shape": [3], "offset": 37}]}

Reading a table concatenates its blocks in file order into one structured array.  With plain
``mcap`` and numpy, a block decodes as ``np.frombuffer(message.data, dtype_from_json(...))``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from logs.errors import ParameterError, RecordingError

__all__ = [
    "BLOCK_ENCODING",
    "DTYPE_SCHEMA_ENCODING",
    "dtype_to_json",
    "dtype_from_json",
    "little_endian",
    "encode_block",
    "decode_blocks",
]

BLOCK_ENCODING = "bnrobotics.npblock"
"""MCAP message encoding of a table block: raw little-endian structured-array bytes."""

DTYPE_SCHEMA_ENCODING = "bnrobotics.dtype"
"""MCAP schema encoding of a table channel: JSON description of the numpy dtype."""

_ALLOWED_KINDS = frozenset("biufcSUV")


def little_endian(dtype: np.dtype | Any, *, name: str = "dtype") -> np.dtype:
    """The structured ``dtype`` with every field in little-endian byte order (offsets kept).

    Parameters
    ----------
    dtype : numpy dtype or anything :class:`numpy.dtype` accepts
        A structured dtype whose fields are plain numeric, bool or fixed-size string types,
        optionally with a subarray shape (no nested structures, no objects).
    name : str, default="dtype"
        The parameter name used in error messages.

    Returns
    -------
    numpy.dtype

    Raises
    ------
    ParameterError
        If ``dtype`` is not structured or has a field of an unsupported type.
    """
    try:
        dt = np.dtype(dtype)
    except TypeError as exc:
        raise ParameterError(f"The '{name}' parameter must be a numpy structured dtype; got {dtype!r} ({exc}).") from None
    if dt.names is None:
        raise ParameterError(f"The '{name}' parameter must be a numpy structured dtype with named fields; got {dt}.")
    formats = []
    for field in dt.names:
        ft = dt.fields[field][0]
        base, shape = ft.base, ft.shape
        if base.names is not None or base.kind not in _ALLOWED_KINDS or base.hasobject:
            raise ParameterError(
                f"The '{name}' parameter must have plain numeric, bool or string fields; field '{field}' is {ft}."
            )
        le = base.newbyteorder("<") if base.byteorder == ">" else base
        formats.append((le, shape) if shape else le)
    return np.dtype(
        {
            "names": list(dt.names),
            "formats": formats,
            "offsets": [dt.fields[f][1] for f in dt.names],
            "itemsize": dt.itemsize,
        }
    )


def dtype_to_json(dtype: np.dtype | Any) -> dict[str, Any]:
    """Describe a structured dtype as a JSON-serialisable dict (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> dtype_to_json(np.dtype([("a", "<u4"), ("b", "u1", (3,))]))
    {'itemsize': 7, 'fields': [{'name': 'a', 'type': '<u4', 'shape': [], 'offset': 0}, {'name': 'b', 'type': '|u1', 'shape': [3], 'offset': 4}]}
    """
    dt = little_endian(dtype)
    fields = []
    for field in dt.names:
        ft, offset = dt.fields[field][:2]
        fields.append({"name": field, "type": ft.base.str, "shape": list(ft.shape), "offset": int(offset)})
    return {"itemsize": int(dt.itemsize), "fields": fields}


def dtype_from_json(desc: dict[str, Any] | str | bytes) -> np.dtype:
    """Rebuild the dtype described by :func:`dtype_to_json` (a dict, or its JSON text/bytes).

    Raises
    ------
    RecordingError
        If ``desc`` is not a valid description.

    Examples
    --------
    >>> import numpy as np
    >>> dt = np.dtype([("a", "<u4"), ("b", "<f8", (2, 2))])
    >>> dtype_from_json(dtype_to_json(dt)) == dt
    True
    """
    try:
        if isinstance(desc, (str, bytes, bytearray, memoryview)):
            desc = json.loads(bytes(desc) if not isinstance(desc, str) else desc)
        fields = desc["fields"]
        return np.dtype(
            {
                "names": [f["name"] for f in fields],
                "formats": [(np.dtype(f["type"]), tuple(f["shape"])) if f["shape"] else np.dtype(f["type"]) for f in fields],
                "offsets": [int(f["offset"]) for f in fields],
                "itemsize": int(desc["itemsize"]),
            }
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise RecordingError(f"A table schema is not a valid dtype description: {exc!r}.") from None


def encode_block(block: np.ndarray, dtype: np.dtype, *, name: str = "block") -> bytes:
    """The raw bytes of ``block`` as rows of ``dtype`` (C order, little-endian).

    Parameters
    ----------
    block : ndarray of shape (n,), structured
        Rows to store; a block whose dtype has the same field names and order is converted.
    dtype : numpy.dtype
        The channel's dtype, as returned by :func:`little_endian`.
    name : str, default="block"
        The parameter name used in error messages.

    Raises
    ------
    ParameterError
        If ``block`` is not one-dimensional or its fields differ from ``dtype``'s.
    """
    if not isinstance(block, np.ndarray) or block.ndim != 1:
        shape = getattr(block, "shape", None)
        raise ParameterError(f"The '{name}' parameter must be a one-dimensional structured array; got shape {shape}.")
    if block.dtype != dtype:
        if block.dtype.names != dtype.names:
            raise ParameterError(
                f"The '{name}' parameter must have the fields {list(dtype.names)}; got {list(block.dtype.names or [])}."
            )
        block = block.astype(dtype)
    return block.tobytes()


def decode_blocks(datas: Sequence[bytes], dtype: np.dtype, *, what: str = "table") -> np.ndarray:
    """Concatenate raw blocks of ``dtype`` rows into one writable structured array.

    Parameters
    ----------
    datas : sequence of bytes-like
        Message payloads, each a whole number of rows.
    dtype : numpy.dtype
        Row dtype.
    what : str, default="table"
        Used in the error message.

    Returns
    -------
    ndarray of shape (total rows,), dtype=dtype

    Raises
    ------
    RecordingError
        If a payload is not a whole number of rows.
    """
    size = dtype.itemsize
    parts = []
    for i, d in enumerate(datas):
        if len(d) % size:
            raise RecordingError(f"Block {i} of the {what} has {len(d)} bytes, not a multiple of the row size {size}.")
        parts.append(np.frombuffer(d, dtype=dtype))
    if not parts:
        return np.zeros(0, dtype)
    if len(parts) == 1:
        return parts[0].copy()
    return np.concatenate(parts)
