"""Read a converted ``.rrd`` file back with rerun's own reader (``rerun.chunk.RrdReader``).

For tests, documentation pictures and anyone who wants the numbers behind a view: per entity, the
static data and the temporal data on one timeline as Arrow tables (row ids dropped, sorted by the
timeline), the views of the default blueprint, and a fingerprint of all data that is the same
whenever the data is (row ids, which rerun stamps from the clock, are left out).

Examples
--------
>>> rrd = read_rrd("run.rrd")                                     # doctest: +SKIP
>>> rrd.column("/trial/0/sensors/sector", "Scalars:scalars")[:5]  # doctest: +SKIP
array([7., 7., 7., 6., 6.])
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from logs.errors import RecordingError

__all__ = ["RrdContents", "read_rrd", "ROW_ID"]

ROW_ID = "rerun.controls.RowId"
_PROPERTIES = "/__properties"


def _concat(tables: list[Any]) -> Any:
    import pyarrow as pa

    if len(tables) == 1:
        return tables[0]
    return pa.concat_tables(tables, promote_options="default")


def _flat(arr: Any) -> np.ndarray | list[Any]:
    """An Arrow (list of (fixed size list of)) values as numpy: scalars -> (n,), vectors -> (n, k), strings -> list."""
    import pyarrow as pa

    a = arr.combine_chunks() if isinstance(arr, pa.ChunkedArray) else arr
    while pa.types.is_list(a.type) or pa.types.is_large_list(a.type):
        a = a.flatten()
    shape: list[int] = []
    while pa.types.is_fixed_size_list(a.type):
        shape.append(a.type.list_size)
        a = a.flatten()
    if pa.types.is_string(a.type) or pa.types.is_large_string(a.type) or pa.types.is_struct(a.type):
        return a.to_pylist()
    out = a.to_numpy(zero_copy_only=False)
    return out.reshape(-1, *shape) if shape else out


@dataclass
class RrdContents:
    """The recording store (and the default blueprint) of an ``.rrd`` file.

    Attributes
    ----------
    path : Path
    application_id, recording_id : str
    tables : dict
        ``(entity, "static")`` or ``(entity, timeline)`` -> ``pyarrow.Table`` (row ids and the
        chunk-level schema metadata, which holds clock-based chunk ids, dropped; temporal tables
        sorted by the timeline, file order kept for equal times).
    views : list of dict
        The default blueprint's views: ``class_identifier``, ``origin``, ``name``, ``contents``
        (the query expressions), sorted by (class, origin, name).
    blueprint_columns : set of str
        Every column name of the blueprint store (e.g. to check it has no ``log_time``).
    """

    path: Path
    application_id: str
    recording_id: str
    tables: dict[tuple[str, str], Any]
    views: list[dict[str, Any]] = field(default_factory=list)
    blueprint_columns: set[str] = field(default_factory=set)

    @property
    def entities(self) -> list[str]:
        """Entity paths with data (the recording-properties entity left out), sorted."""
        return sorted({e for e, _ in self.tables if e != _PROPERTIES})

    @property
    def timelines(self) -> list[str]:
        """Timeline names used by any entity."""
        return sorted({k for _, k in self.tables if k != "static"})

    def static(self, entity: str) -> Any | None:
        """The entity's static data (a one-row table per component set), or None."""
        return self.tables.get((entity, "static"))

    def temporal(self, entity: str, timeline: str = "step") -> Any | None:
        """The entity's rows on ``timeline`` (a table with the timeline column first), or None."""
        return self.tables.get((entity, timeline))

    def n_rows(self, entity: str, timeline: str = "step") -> int:
        """Number of rows of ``entity`` on ``timeline`` (0 if none)."""
        t = self.temporal(entity, timeline)
        return 0 if t is None else t.num_rows

    def times(self, entity: str, timeline: str = "step") -> np.ndarray:
        """The index values of the entity's rows on ``timeline`` (int64; durations in nanoseconds)."""
        t = self.temporal(entity, timeline)
        if t is None:
            return np.zeros(0, np.int64)
        return np.asarray(t.column(timeline).cast("int64").to_numpy())

    def column(self, entity: str, component: str, timeline: str | None = "step") -> np.ndarray | list[Any]:
        """A component's values flattened to numpy (``"Scalars:scalars"`` -> shape (n,),
        ``"Points2D:positions"`` -> (n, 2)); ``timeline=None`` reads the static data.

        Raises
        ------
        KeyError
            If the entity or component is missing.
        """
        t = self.static(entity) if timeline is None else self.temporal(entity, timeline)
        if t is None:
            raise KeyError(f"no {'static' if timeline is None else timeline} data for entity {entity!r}")
        if component not in t.column_names:
            raise KeyError(f"entity {entity!r} has no component {component!r}; it has {t.column_names}")
        return _flat(t.column(component))

    def fingerprint(self) -> str:
        """SHA-256 of all recording data (entity, timeline, schema and values), row ids excluded."""
        import pyarrow as pa

        h = hashlib.sha256()
        for key in sorted(self.tables):
            t = self.tables[key].combine_chunks()
            h.update(repr(key).encode())
            for f in t.schema:  # rerun writes field metadata in no fixed order: hash it sorted
                h.update(f"{f.name}|{f.type}|{sorted((f.metadata or {}).items())}".encode())
            t = t.cast(pa.schema([f.remove_metadata() for f in t.schema]))
            sink = pa.BufferOutputStream()
            with pa.ipc.new_stream(sink, t.schema) as w:
                w.write_table(t)
            h.update(sink.getvalue().to_pybytes())
        return h.hexdigest()


def _read_views(reader: Any) -> tuple[list[dict[str, Any]], set[str]]:
    bps = reader.blueprints()
    if not bps:
        return [], set()
    views: dict[str, dict[str, Any]] = {}
    cols: set[str] = set()
    for ch in reader.stream(store=bps[0]).collect().stream():
        rb = ch.to_record_batch()
        cols.update(rb.schema.names)
        path = ch.entity_path
        parts = path.strip("/").split("/")
        if len(parts) < 2 or parts[0] != "view":
            continue
        v = views.setdefault(parts[1], {"class_identifier": None, "origin": None, "name": None, "contents": None})
        for name, key in (("ViewBlueprint:class_identifier", "class_identifier"), ("ViewBlueprint:space_origin", "origin"),
                          ("ViewBlueprint:display_name", "name"), ("ViewContents:query", "contents")):
            if name in rb.schema.names:
                vals = rb.column(name).to_pylist()[-1]
                if key == "contents":
                    v[key] = list(vals) if vals is not None else None
                else:
                    v[key] = vals[0] if isinstance(vals, list) and vals else vals
    out = [v for v in views.values() if v["class_identifier"] is not None]
    out.sort(key=lambda v: (str(v["class_identifier"]), str(v["origin"]), str(v["name"])))
    return out, cols


def read_rrd(path: str | os.PathLike[str]) -> RrdContents:
    """Read an ``.rrd`` file's first recording store and its default blueprint.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    RrdContents

    Raises
    ------
    RecordingError
        If the file is missing or not a readable ``.rrd`` file with a recording.
    """
    from rerun.chunk import RrdReader

    p = Path(path)
    if not p.is_file():
        raise RecordingError(f"The rerun file '{p}' does not exist.")
    try:
        reader = RrdReader(p)
        stores = reader.recordings()
        if not stores:
            raise RecordingError(f"The rerun file '{p}' holds no recording.")
        chunks = list(reader.stream(store=stores[0]).collect().stream())
    except RecordingError:
        raise
    except Exception as exc:  # rerun raises its own (ValueError/IOError/...) for bad files
        raise RecordingError(f"The file '{p}' is not a readable rerun file: {exc}.") from None
    groups: dict[tuple[str, str], list[Any]] = {}
    for ch in chunks:
        rb = ch.to_record_batch()
        import pyarrow as pa

        t = pa.Table.from_batches([rb]).replace_schema_metadata(None)  # the chunk id is clock-based
        if ROW_ID in t.column_names:
            t = t.drop_columns([ROW_ID])
        if ch.is_static:
            groups.setdefault((ch.entity_path, "static"), []).append(t)
            continue
        for tl in ch.timeline_names:
            others = [o for o in ch.timeline_names if o != tl]
            tt = t.drop_columns(others) if others else t
            groups.setdefault((ch.entity_path, tl), []).append(tt)
    tables: dict[tuple[str, str], Any] = {}
    for key, parts in groups.items():
        t = _concat(parts)
        if key[1] != "static":
            cols = [key[1], *[c for c in t.column_names if c != key[1]]]
            t = t.select(cols)
            order = np.argsort(t.column(key[1]).cast("int64").to_numpy(), kind="stable")
            t = t.take(order)
        tables[key] = t
    views, bp_cols = _read_views(reader)
    return RrdContents(
        path=p,
        application_id=str(stores[0].application_id),
        recording_id=str(stores[0].recording_id),
        tables=tables,
        views=views,
        blueprint_columns=bp_cols,
    )
