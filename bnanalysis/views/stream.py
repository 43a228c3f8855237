"""A reproducible rerun recording stream: fixed recording id, our own timelines only.

Every output gets its own :class:`rerun.RecordingStream` (never the global ``rr.init`` one). Its
recording id is derived from the bytes of the input files, the automatic ``log_time`` and
``log_tick`` timelines are switched off, and no wall-clock start time is sent, so the same input
gives the same data in the ``.rrd`` file.  (rerun still stamps every row with a time-based row id;
the *data*, not the bytes, is what stays the same.)

Timelines: ``step`` (sequence, the control step 1..T of a trial), ``time`` (duration, ``step * dt``
seconds of simulated time) and ``iteration`` (sequence, a design search's iteration).

rerun is imported inside the functions: it is large and only needed where a view is made.
"""

from __future__ import annotations

import hashlib
import logging
import os
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import rerun.blueprint as rrb

__all__ = [
    "APPLICATION_ID",
    "STEP",
    "TIME",
    "ITERATION",
    "recording_id_for",
    "new_stream",
    "step_indexes",
    "iteration_index",
    "save_stream",
]

log = logging.getLogger(__name__)

APPLICATION_ID = "bnrobotics"
"""The rerun application id of every recording the toolkit writes (blueprints are per application)."""
STEP = "step"
TIME = "time"
ITERATION = "iteration"

_NAMESPACE = uuid.UUID("6f1d3c1e-5b1a-4f39-9d0e-b4a1c0d2e7f5")


def _files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.is_file() and not p.name.startswith("."))
    return [path]


def recording_id_for(*paths: str | os.PathLike[str] | None, salt: str = "") -> str:
    """A recording id determined by the content of files (directories: every file below them).

    Parameters
    ----------
    *paths : path-like or None
        The inputs of a conversion (None entries are skipped).
    salt : str, default=""
        Anything else that changes the output (the kind of view, the package version).

    Returns
    -------
    str
        A UUID (version 5) in canonical form.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> tmp = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(tmp.name) / "a.bin"
    >>> _ = p.write_bytes(b"abc")
    >>> recording_id_for(p) == recording_id_for(p)
    True
    >>> tmp.cleanup()
    """
    h = hashlib.sha256(salt.encode())
    for p in paths:
        if p is None:
            continue
        root = Path(p)
        for f in _files(root):
            h.update(str(f.relative_to(root) if f != root else f.name).encode())
            with open(f, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
    return str(uuid.uuid5(_NAMESPACE, h.hexdigest()))


def new_stream(recording_id: str) -> rr.RecordingStream:
    """A fresh recording stream without the automatic timelines and without wall-clock properties.

    Attach a sink (:func:`save_stream`) before logging; then ``rec.send_recording_name(...)``
    gives it a (deterministic) name.

    Parameters
    ----------
    recording_id : str
        From :func:`recording_id_for`.
    """
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, send_properties=False)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    return rec


def step_indexes(steps: np.ndarray, dt: float) -> list[Any]:
    """The ``step`` and ``time`` index columns of per-step data.

    Parameters
    ----------
    steps : ndarray of shape (n,), integer
        Control steps.
    dt : float
        Control step in seconds; ``time = step * dt`` (exact in nanoseconds).
    """
    import rerun as rr

    s = np.asarray(steps, dtype=np.int64)
    dt_ns = int(round(float(dt) * 1e9))
    return [
        rr.TimeColumn(STEP, sequence=s),
        rr.TimeColumn(TIME, duration=(s * dt_ns).astype("timedelta64[ns]")),
    ]


def iteration_index(iterations: np.ndarray) -> list[Any]:
    """The ``iteration`` index column of a design search."""
    import rerun as rr

    return [rr.TimeColumn(ITERATION, sequence=np.asarray(iterations, dtype=np.int64))]


def _fix_ids(part: Any, seed: str, counter: list[int]) -> None:
    """Give the views and containers of a blueprint ids that depend only on its structure."""
    if hasattr(part, "id") and isinstance(getattr(part, "id"), uuid.UUID):
        part.id = uuid.uuid5(_NAMESPACE, f"{seed}/{counter[0]}")
        counter[0] += 1
    for child in getattr(part, "contents", None) or []:
        if not isinstance(child, str):
            _fix_ids(child, seed, counter)


def _deterministic_blueprint_storage(blueprint: rrb.Blueprint) -> Any:
    """The blueprint as a memory recording without wall-clock times (rerun's own helper, minus ``log_time``)."""
    import rerun as rr
    import rerun_bindings as bindings

    bp = blueprint.to_blueprint()
    _fix_ids(bp.root_container, APPLICATION_ID, [0])
    stream = rr.RecordingStream._from_native(
        bindings.new_blueprint(application_id=APPLICATION_ID, make_default=False, make_thread_default=False, default_enabled=True)
    )
    stream.set_log_time_enabled(False)
    stream.set_time("blueprint", sequence=0)
    bp._log_to_stream(stream)
    return stream.memory_recording().storage


def save_stream(rec: rr.RecordingStream, path: str | os.PathLike[str], blueprint: rrb.Blueprint) -> None:
    """Stream ``rec`` to ``path`` with ``blueprint`` as the default blueprint (call before logging).

    The blueprint's views get ids derived from its layout and carry no wall-clock time, where the
    installed rerun allows it; otherwise rerun's :meth:`~rerun.RecordingStream.save` is used.
    """
    try:
        import rerun_bindings as bindings

        storage = _deterministic_blueprint_storage(blueprint)
        bindings.save(path=str(path), default_blueprint=storage, recording=rec.to_native(), write_footer=True)
    except (ImportError, AttributeError, TypeError) as exc:  # pragma: no cover - another rerun version
        log.debug("deterministic blueprint unavailable (%s); using RecordingStream.save", exc)
        rec.save(path, default_blueprint=blueprint)
