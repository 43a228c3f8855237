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

import csv
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

from logs.atomic import atomic_write

if TYPE_CHECKING:  # pandas (half a second to import) only where a DataFrame is made or read
    import pandas as pd

__all__ = ["BITS_PREFIX", "BIT_COLUMNS", "mark_bits", "unmark_bits", "write_table_csv", "write_rows_csv", "read_table_csv", "text_table"]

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
    import pandas as pd

    cols = [c for c in df.columns if c in (BIT_COLUMNS if columns is None else set(columns))]
    out = df.copy()
    for c in cols:
        if out[c].dtype == object or pd.api.types.is_string_dtype(out[c]):
            out[c] = out[c].map(_mark)
    return out


def unmark_bits(df: pd.DataFrame, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """Inverse of :func:`mark_bits` (cells that are not prefixed bit strings are left alone)."""
    import pandas as pd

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
    import pandas as pd

    df = pd.read_csv(path, **kwargs)
    for c in df.columns:
        if c in BIT_COLUMNS:
            df[c] = df[c].map(lambda v: "" if isinstance(v, float) and v != v else v)  # empty cell -> ''
    return unmark_bits(df)


# ----------------------------------------------------------------------------- rows, without pandas
def _kind(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "na"
    if isinstance(v, bool) or (hasattr(v, "dtype") and v.dtype.kind == "b"):
        return "bool"
    if isinstance(v, int) or (hasattr(v, "dtype") and v.dtype.kind in "iu"):
        return "int"
    if isinstance(v, float) or (hasattr(v, "dtype") and v.dtype.kind == "f"):
        return "float" if not math.isnan(float(v)) else "na"
    if isinstance(v, str):
        return "str"
    raise TypeError(f"write_rows_csv writes str, bool, int, float and None cells; got {type(v).__name__}")


def _column_kind(values: Sequence) -> str:
    """How ``pandas.DataFrame(rows).to_csv`` writes a column: 'float' (int with NaN too), 'int', 'bool' or 'object'."""
    kinds = {_kind(v) for v in values}
    has_na = "na" in kinds
    kinds.discard("na")
    if kinds <= {"int", "float"} and kinds and (has_na or "float" in kinds):
        return "float"
    if kinds == {"int"}:
        return "int"
    if kinds == {"bool"} and not has_na:
        return "bool"
    return "object"


def _cell(v, kind: str, bits: bool) -> str:
    if _kind(v) == "na":
        return ""
    if kind == "float":
        return repr(float(v))
    if kind == "object" and isinstance(v, str) and bits:
        return _mark(v)
    return str(v)


def write_rows_csv(rows: Sequence[Mapping], columns: Sequence[str], path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
    """Write rows (dicts) as :func:`write_table_csv` writes ``pandas.DataFrame(rows, columns=columns)``, byte for byte, without pandas.

    Columns are typed as pandas types them (ints with a missing value become floats, written ``3.0``;
    missing cells are empty; floats as ``repr``), bit strings prefixed.  Cells are str, bool, int,
    float (numpy scalars too) or None.
    """
    cols = list(columns)
    kinds = [_column_kind([r.get(c) for r in rows]) for c in cols]
    bits = [c in BIT_COLUMNS for c in cols]
    with atomic_write(path, "w", overwrite=overwrite, newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(r.get(c), k, b) for c, k, b in zip(cols, kinds, bits)])


def text_table(rows: Sequence[Mapping], columns: Sequence[str]) -> str:
    """A plain text table of rows for the console: a header, right-aligned columns, floats to 6 significant digits."""
    def fmt(v) -> str:
        kind = _kind(v)
        return "NaN" if kind == "na" else (f"{float(v):.6g}" if kind == "float" else str(v))

    body = [[fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(line[i]) for line in body]) for i, c in enumerate(columns)]
    lines = [" ".join(c.rjust(wd) for c, wd in zip(columns, widths))]
    lines += [" ".join(x.rjust(wd) for x, wd in zip(line, widths)) for line in body]
    return "\n".join(lines)
