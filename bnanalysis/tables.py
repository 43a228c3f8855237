"""CSV files of the analysis, with bit strings that spreadsheet readers keep as text.

A word ``00001``, a state ``01100...`` or the outputs ``11`` are bit strings, but pandas and R read a
cell of digits as a number (``00001`` -> 1, a 20-bit state -> 1.01e19), whatever the quoting.  So in
the CSV files written here every bit string of a bit-string column (:data:`BIT_COLUMNS`) carries
the prefix ``b`` (:data:`BITS_PREFIX`): ``b00001``, ``b0110 b0101`` for a cycle of states.  Both
``pandas.read_csv`` and R's ``read.csv`` then read the column as text with their defaults;
:func:`read_table_csv` (and :func:`bnanalysis.landscape.read_attractors_csv`) strip the prefix
again.  Strings in memory (tables, graphs, JSON) never carry it; :func:`bnanalysis.state_space.parse_word`
and :func:`~bnanalysis.state_space.parse_state` accept it.

Examples
--------
>>> import pandas as pd
>>> mark_bits(pd.DataFrame({"word": ["00001", ""], "states": ["011 110", "000"], "period": [2, 1]})).to_dict("list")
{'word': ['b00001', ''], 'states': ['b011 b110', 'b000'], 'period': [2, 1]}
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable

import pandas as pd

from logs.atomic import atomic_write

__all__ = ["BITS_PREFIX", "BIT_COLUMNS", "mark_bits", "unmark_bits", "write_table_csv", "read_table_csv"]

#: Prefix of every bit string in a bit-string column of a CSV file.
BITS_PREFIX = "b"
#: Columns of the analysis tables that hold bit strings (one, or several separated by spaces).
BIT_COLUMNS = frozenset({
    "word", "word_after", "word_before", "clap_word", "words", "states", "state", "outputs", "output",
    "initial_word", "input_word",
})

_PLAIN = re.compile(r"^[01]+( [01]+)*$")
_MARKED = re.compile(rf"^{BITS_PREFIX}[01]+( {BITS_PREFIX}[01]+)*$")


def _mark(cell):
    if isinstance(cell, str) and _PLAIN.match(cell):
        return " ".join(BITS_PREFIX + t for t in cell.split(" "))
    return cell


def _unmark(cell):
    if isinstance(cell, str) and _MARKED.match(cell):
        return " ".join(t[len(BITS_PREFIX):] for t in cell.split(" "))
    return cell


def mark_bits(df: pd.DataFrame, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """A copy of ``df`` with the bit strings of its bit-string columns prefixed (see the module docstring)."""
    cols = [c for c in df.columns if c in (BIT_COLUMNS if columns is None else set(columns))]
    out = df.copy()
    for c in cols:
        if out[c].dtype == object or pd.api.types.is_string_dtype(out[c]):
            out[c] = out[c].map(_mark)
    return out


def unmark_bits(df: pd.DataFrame, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """Inverse of :func:`mark_bits` (cells that are not prefixed bit strings are left alone)."""
    cols = [c for c in df.columns if c in (BIT_COLUMNS if columns is None else set(columns))]
    out = df.copy()
    for c in cols:
        if out[c].dtype == object or pd.api.types.is_string_dtype(out[c]):
            out[c] = out[c].map(_unmark)
    return out


def write_table_csv(df: pd.DataFrame, path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
    """Write ``df`` as CSV (atomically, no index), its bit strings prefixed."""
    with atomic_write(path, "w", overwrite=overwrite, newline="") as f:
        mark_bits(df).to_csv(f, index=False)


def read_table_csv(path: str | os.PathLike[str], **kwargs) -> pd.DataFrame:
    """Read a CSV written by :func:`write_table_csv`: bit-string columns as ``str`` without the prefix.

    Extra keyword arguments go to :func:`pandas.read_csv`.
    """
    df = pd.read_csv(path, **kwargs)
    for c in df.columns:
        if c in BIT_COLUMNS:
            df[c] = df[c].map(lambda v: "" if isinstance(v, float) and v != v else v)  # empty cell -> ''
    return unmark_bits(df)
