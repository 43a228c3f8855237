"""Generic bnrobotics MCAP logs: named channels of block tables, JSON and protobuf messages.

:class:`LogWriter` writes one MCAP file (profile ``"bnrobotics"``) to a temporary name beside the
target and renames it when closed without error.  :func:`read_log` reads any bnrobotics log back
by its channels, including a file whose writer was killed: every complete chunk is read and a
:class:`~logs.errors.TruncatedRecordingWarning` says what was lost.

The run recording (:mod:`logs.run`) and the design layer's search log are built on these two.

File layout
-----------
* Header: profile ``"bnrobotics"``, library ``"bnrobotics <version>"``.
* Metadata record ``"bnrobotics.log"`` (written first): ``kind`` (``"run"``, ``"search"``, ...),
  ``format_version`` and whatever string pairs the writer was given.
* Channels and messages in chunks (lz4-compressed by default, with CRCs).
* Metadata record ``"bnrobotics.end"`` (written last): ``complete`` = ``"true"`` when the writer
  was closed normally, ``"false"`` and ``error`` when it was closed by an exception.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import struct
import warnings
import zlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import metadata as _metadata
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, NamedTuple

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, MessageIndex, Metadata, Schema
from mcap.writer import CompressionType, Writer

from logs.atomic import fsync_dir, check_writable, partial_path
from logs.errors import ParameterError, RecordingError, TruncatedRecordingWarning
from logs.foxglove_encoding import ProtobufSchema
from logs.packed import PackedMessages
from logs.jsonable import json_dumps
from logs.tables import (
    BLOCK_ENCODING,
    DTYPE_SCHEMA_ENCODING,
    decode_blocks,
    dtype_from_json,
    dtype_to_json,
    encode_block,
    little_endian,
)

__all__ = [
    "PROFILE",
    "FORMAT_VERSION",
    "COMPRESSIONS",
    "LogWriter",
    "LogFile",
    "ChannelInfo",
    "RawMessage",
    "PackedMessages",
    "read_log",
    "package_version",
]

log = logging.getLogger(__name__)

PROFILE = "bnrobotics"
"""MCAP header profile of every bnrobotics log."""

FORMAT_VERSION = "1"
"""Version of the channel layout written here; bumped on incompatible changes."""

COMPRESSIONS = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD, "none": CompressionType.NONE}
"""Chunk compressions by name (lz4 is the default: fastest to write at a 4-5× smaller file)."""

_MAGIC = b"\x89MCAP0\r\n"


def package_version() -> str:
    """The installed ``bnrobotics`` version, or ``"unknown"`` when running from an uninstalled tree."""
    try:
        return _metadata.version("bnrobotics")
    except _metadata.PackageNotFoundError:
        return "unknown"


# --------------------------------------------------------------------------------------- writing
_MESSAGE_HEAD = np.dtype(
    [("opcode", "u1"), ("length", "<u8"), ("channel_id", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")]
)  # the fixed part of an MCAP Message record (opcode 0x05), 31 bytes
_MESSAGE_OPCODE = 0x05


class _BulkIndex(MessageIndex):
    """A chunk's message index of one channel whose ``records`` may hold (n, 2) arrays of (log_time, offset)
    besides single tuples; written in one piece (``MessageIndex.write`` costs two calls per message)."""

    def write(self, stream: Any) -> None:
        parts = [np.asarray(r, dtype="<u8").reshape(-1, 2) for r in self.records]
        data = np.concatenate(parts).tobytes() if parts else b""
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write2(self.channel_id)
        stream.write4(len(data))
        stream.write(data)
        stream.finish_record()


class _BulkWriter(Writer):
    """mcap's :class:`~mcap.writer.Writer` with a path that adds many messages of one channel at once.

    ``Writer.add_message`` costs several microseconds of Python per message; the per-step playback
    channels (:mod:`logs.playback`) write millions.  :meth:`add_messages` builds the Message records
    of a whole batch with numpy, appends them to the chunk in progress and updates the chunk's
    message index and the file's statistics exactly as ``add_message`` would.  That needs the
    writer's (name-mangled) chunk state; if a future mcap release renames it, :meth:`add_messages`
    falls back to one ``add_message`` call per message, so the file is the same either way (tests
    compare both paths).
    """

    _STATE = ("_Writer__chunk_builder", "_Writer__statistics", "_Writer__chunk_size")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.bulk = all(hasattr(self, a) for a in self._STATE) and hasattr(self, "_Writer__maybe_finalize_chunk")
        if self.bulk:
            cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
            self.bulk = cb is not None and all(
                hasattr(cb, a) for a in ("record_writer", "message_indices", "num_messages", "message_start_time")
            )

    def add_messages(self, channel_id: int, log_times: np.ndarray, payloads: Payloads, sequence0: int) -> None:
        """Add ``len(log_times)`` messages of one channel (``publish_time = log_time``).

        ``payloads`` is a 2-D uint8 array (one fixed-length payload per row), a
        :class:`PackedMessages` or a list of bytes; sequence numbers are ``sequence0, sequence0 + 1, ...``.
        """
        n = len(log_times)
        if n == 0:
            return
        log_times = np.asarray(log_times, dtype=np.uint64)
        if isinstance(payloads, list):
            payloads = PackedMessages.of(payloads)
        if not self.bulk:
            if isinstance(payloads, PackedMessages):
                starts, flat = payloads.starts.tolist(), payloads.data.tobytes()
                items = [flat[a : a + m] for a, m in zip(starts, payloads.lengths.tolist())]
            else:
                items = [row.tobytes() for row in payloads]
            for i in range(n):
                self.add_message(channel_id, int(log_times[i]), items[i], int(log_times[i]), sequence0 + i)
            return
        size_limit = self._Writer__chunk_size  # type: ignore[attr-defined]
        if isinstance(payloads, PackedMessages):
            lengths = payloads.lengths
        else:
            lengths = np.full(n, payloads.shape[1], np.int64)
        record = lengths + _MESSAGE_HEAD.itemsize
        start = 0
        while start < n:  # fill the chunk in progress up to its size, as add_message would
            cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
            room = size_limit - cb.count
            ends = np.cumsum(record[start:])
            stop = min(n, start + int(np.searchsorted(ends, room, side="right")) + 1)
            self._append(cb, channel_id, log_times[start:stop], _slice(payloads, start, stop), lengths[start:stop], sequence0 + start)
            self._Writer__maybe_finalize_chunk()  # type: ignore[attr-defined]
            start = stop

    def _append(self, cb: Any, channel_id: int, times: np.ndarray, payloads: Any, lengths: np.ndarray, seq0: int) -> None:
        k = len(times)
        w = _MESSAGE_HEAD.itemsize
        head = np.empty(k, _MESSAGE_HEAD)
        head["opcode"] = _MESSAGE_OPCODE
        head["length"] = lengths + (w - 9)
        head["channel_id"] = channel_id
        head["sequence"] = np.arange(seq0, seq0 + k, dtype=np.uint64) & 0xFFFFFFFF
        head["log_time"] = times
        head["publish_time"] = times
        rel = np.zeros(k, np.int64)  # offset of each record from the first
        np.cumsum(lengths[:-1] + w, out=rel[1:])
        if isinstance(payloads, PackedMessages):
            out = np.empty(int(rel[-1] + w + lengths[-1]), np.uint8)
            out[(rel[:, None] + np.arange(w)).ravel()] = head.view(np.uint8)
            # byte b of the packed payloads goes after its message's head
            shift = np.repeat(rel + w - payloads.starts, lengths)
            out[np.arange(payloads.data.size) + shift] = payloads.data
            data = out.tobytes()
        else:
            rec = np.empty((k, w + payloads.shape[1]), np.uint8)
            rec[:, :w] = head.view(np.uint8).reshape(k, -1)
            rec[:, w:] = payloads
            data = rec.tobytes()
        offsets = (cb.count + rel).astype(np.uint64)
        cb.record_writer.write(data)
        t_min, t_max = int(times.min()), int(times.max())
        if cb.num_messages == 0:
            cb.message_start_time = t_min
            cb.message_end_time = t_max
        else:
            cb.message_start_time = min(cb.message_start_time, t_min)
            cb.message_end_time = max(cb.message_end_time, t_max)
        index = cb.message_indices.get(channel_id)
        if not index:
            index = cb.message_indices[channel_id] = _BulkIndex(channel_id=channel_id, records=[])
        elif not isinstance(index, _BulkIndex):  # the channel had single messages in this chunk
            index = cb.message_indices[channel_id] = _BulkIndex(channel_id=channel_id, records=list(index.records))
        index.records.append(np.stack([times, offsets], axis=1))
        cb.num_messages += k
        st = self._Writer__statistics  # type: ignore[attr-defined]
        if st.message_count == 0:
            st.message_start_time = t_min
        else:
            st.message_start_time = min(st.message_start_time, t_min)
        st.message_end_time = max(st.message_end_time, t_max)
        st.channel_message_counts[channel_id] += k
        st.message_count += k


Payloads = "np.ndarray | PackedMessages | list[bytes]"


def _slice(payloads: Any, a: int, b: int) -> Any:
    if isinstance(payloads, PackedMessages):
        lo = int(payloads.lengths[:a].sum())
        hi = lo + int(payloads.lengths[a:b].sum())
        return PackedMessages(payloads.data[lo:hi], payloads.lengths[a:b])
    return payloads[a:b]


@dataclass
class _OpenChannel:
    id: int
    kind: str  # "table", "json" or "raw"
    dtype: np.dtype | None = None
    count: int = 0


class LogWriter:
    """Write a bnrobotics MCAP log atomically: to ``.NAME.partial-XXXXXXXX``, renamed on close.

    Use it as a context manager.  Leaving the ``with`` block normally finishes the file and
    renames it onto ``path``; leaving it by an exception (``KeyboardInterrupt`` included) finishes
    the partial file with an ``"bnrobotics.end"`` record saying ``complete=false`` and keeps it
    under its partial name (or removes it if ``keep_partial=False``); ``path`` is never touched.
    A killed process leaves the partial file without a summary; :func:`read_log` still reads
    every chunk it completed.

    Parameters
    ----------
    path : str or path-like
        The final file name (conventionally ``*.mcap``).
    kind : str
        What the log holds (``"run"``, ``"search"``, ...), stored in the ``"bnrobotics.log"``
        metadata record and checked by readers.
    overwrite : bool, default=False
        Whether an existing ``path`` may be replaced (only when the log is complete).
    compression : {"lz4", "zstd", "none"}, default="lz4"
        Chunk compression.
    chunk_size : int, default=1048576
        Uncompressed bytes per chunk; a killed writer loses at most the chunk in progress.
    info : mapping of str to str, optional
        Extra pairs for the ``"bnrobotics.log"`` metadata record.
    keep_partial : bool, default=True
        Whether the partial file is kept when the writer is closed by an exception.

    Attributes
    ----------
    path : Path
        The final file name.
    partial_path : Path
        The temporary file being written.

    Raises
    ------
    ParameterError
        If ``path`` exists and ``overwrite`` is false, or a parameter is out of range.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        kind: str,
        overwrite: bool = False,
        compression: str = "lz4",
        chunk_size: int = 1 << 20,
        info: Mapping[str, str] | None = None,
        keep_partial: bool = True,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ParameterError(f"The 'compression' parameter must be one of {sorted(COMPRESSIONS)}; got {compression!r}.")
        if not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
            raise ParameterError(f"The 'chunk_size' parameter must be a positive integer; got {chunk_size!r}.")
        if not isinstance(kind, str) or not kind:
            raise ParameterError(f"The 'kind' parameter must be a non-empty string; got {kind!r}.")
        start_info = {"kind": kind, "format_version": FORMAT_VERSION}
        for k, v in (info or {}).items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise ParameterError(f"The 'info' parameter must map strings to strings; got {k!r}: {v!r}.")
            start_info[k] = v
        self.path = check_writable(path, overwrite, name="path")
        self.kind = kind
        self._overwrite = overwrite
        self._keep_partial = keep_partial
        self.partial_path = partial_path(self.path)
        self._file = open(self.partial_path, "wb")
        self._writer = _BulkWriter(
            self._file,
            chunk_size=int(chunk_size),
            compression=COMPRESSIONS[compression],
            enable_crcs=True,
        )
        self._writer.start(profile=PROFILE, library=f"bnrobotics {package_version()}")
        self._writer.add_metadata("bnrobotics.log", start_info)
        self._file.flush()
        self._channels: dict[str, _OpenChannel] = {}
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._closed = False

    # -- context manager
    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort(f"{exc_type.__name__}: {exc}")

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` or :meth:`abort` has run."""
        return self._closed

    def has_channel(self, topic: str) -> bool:
        """Whether ``topic`` has been added."""
        return topic in self._channels

    # -- channels
    def _schema(self, name: str, encoding: str, data: bytes) -> int:
        """The id of a schema record, registered once per distinct (name, encoding, data)."""
        key = (name, encoding, bytes(data))
        sid = self._schemas.get(key)
        if sid is None:
            sid = self._schemas[key] = self._writer.register_schema(name, encoding, key[2])
        return sid

    def _check_new(self, topic: str) -> None:
        if self._closed:
            raise RecordingError(f"The log '{self.path}' is closed.")
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise ParameterError(f"The 'topic' parameter must be a string starting with '/'; got {topic!r}.")
        if topic in self._channels:
            raise ParameterError(f"The 'topic' parameter names a channel that exists already: {topic!r}.")

    def add_table(
        self,
        topic: str,
        dtype: np.dtype | Any,
        *,
        schema_name: str = "bnrobotics.Table",
        metadata: Mapping[str, str] | None = None,
    ) -> np.dtype:
        """Add a table channel whose messages are blocks of rows of ``dtype``.

        Parameters
        ----------
        topic : str
            Channel topic, starting with ``/``.
        dtype : numpy structured dtype
            Row type; stored little-endian (see :mod:`logs.tables`).
        schema_name : str, default="bnrobotics.Table"
            Name of the schema record.
        metadata : mapping of str to str, optional
            Channel metadata.

        Returns
        -------
        numpy.dtype
            The dtype rows are stored as.
        """
        self._check_new(topic)
        dt = little_endian(dtype)
        schema_id = self._schema(schema_name, DTYPE_SCHEMA_ENCODING, json.dumps(dtype_to_json(dt)).encode())
        cid = self._writer.register_channel(topic, BLOCK_ENCODING, schema_id, dict(metadata or {}))
        self._channels[topic] = _OpenChannel(cid, "table", dt)
        return dt

    def add_json(
        self,
        topic: str,
        schema: Mapping[str, Any] | bytes | None = None,
        *,
        schema_name: str | None = None,
        metadata: Mapping[str, str] | None = None,
    ) -> None:
        """Add a JSON channel (message encoding ``"json"``, schema encoding ``"jsonschema"``).

        Parameters
        ----------
        topic : str
            Channel topic, starting with ``/``.
        schema : mapping or bytes, optional
            A JSON Schema for the messages (or its UTF-8 JSON text); default ``{"type": "object"}``.
        schema_name : str, optional
            Name of the schema record; default ``"bnrobotics" + topic`` with ``/`` → ``.``.
        metadata : mapping of str to str, optional
            Channel metadata.
        """
        self._check_new(topic)
        name = schema_name or "bnrobotics" + topic.replace("/", ".")
        if isinstance(schema, bytes):
            data = schema
        else:
            data = json_dumps(dict(schema) if schema is not None else {"type": "object"}, name="schema").encode()
        schema_id = self._schema(name, "jsonschema", data)
        cid = self._writer.register_channel(topic, "json", schema_id, dict(metadata or {}))
        self._channels[topic] = _OpenChannel(cid, "json")

    def add_protobuf(self, topic: str, schema: ProtobufSchema, *, metadata: Mapping[str, str] | None = None) -> None:
        """Add a protobuf channel, e.g. ``foxglove.PosesInFrame`` (see :mod:`logs.foxglove_encoding`)."""
        self._check_new(topic)
        schema_id = self._schema(schema.name, schema.encoding, schema.data)
        cid = self._writer.register_channel(topic, "protobuf", schema_id, dict(metadata or {}))
        self._channels[topic] = _OpenChannel(cid, "raw")

    # -- messages
    def _channel(self, topic: str, kind: str) -> _OpenChannel:
        if self._closed:
            raise RecordingError(f"The log '{self.path}' is closed.")
        try:
            ch = self._channels[topic]
        except KeyError:
            raise ParameterError(f"The 'topic' parameter must name an added channel; got {topic!r}.") from None
        if kind != "raw" and ch.kind != kind:
            raise ParameterError(f"The channel {topic!r} holds {ch.kind} messages, not {kind}.")
        return ch

    def _add(self, ch: _OpenChannel, data: bytes, log_time: int) -> None:
        self._writer.add_message(ch.id, log_time, data, log_time, ch.count)
        ch.count += 1

    def write_block(self, topic: str, block: np.ndarray, *, log_time: int = 0) -> None:
        """Write ``block`` (rows of the channel's dtype, any length) as one message.

        Parameters
        ----------
        topic : str
            A table channel.
        block : ndarray of shape (n,), structured
            The rows.
        log_time : int, default=0
            Message time in nanoseconds.
        """
        ch = self._channel(topic, "table")
        self._add(ch, encode_block(block, ch.dtype), int(log_time))

    def write_json(self, topic: str, value: Any, *, log_time: int = 0) -> None:
        """Write ``value`` (made JSON-serialisable by :func:`~logs.jsonable.to_jsonable`) as one message."""
        ch = self._channel(topic, "json")
        self._add(ch, json_dumps(value, name="value").encode(), int(log_time))

    def write_message(self, topic: str, data: bytes, *, log_time: int = 0) -> None:
        """Write already-encoded bytes (e.g. a protobuf message) as one message."""
        ch = self._channel(topic, "raw")
        self._add(ch, data, int(log_time))

    def write_messages(self, topic: str, payloads: np.ndarray | PackedMessages | list[bytes], log_times: np.ndarray) -> None:
        """Write many already-encoded messages of one channel at once (``publish_time = log_time``).

        Parameters
        ----------
        topic : str
            An added JSON or protobuf channel.
        payloads : ndarray of shape (n, L), dtype=uint8, PackedMessages or list of n bytes
            The messages: one fixed-length payload per row, packed variable-length ones, or any bytes.
        log_times : ndarray of shape (n,), integer
            Message times in nanoseconds.
        """
        ch = self._channel(topic, "raw")
        if len(payloads) != len(log_times):
            raise ParameterError(
                f"The 'payloads' and 'log_times' parameters must have the same length; got {len(payloads)} and {len(log_times)}."
            )
        self._writer.add_messages(ch.id, log_times, payloads, ch.count)
        ch.count += len(log_times)

    def flush(self) -> None:
        """Finish the chunk in progress and hand everything written so far to the operating system."""
        if not self._closed:
            self._writer.flush()

    # -- closing
    def _finish(self, end: dict[str, str]) -> None:
        self._closed = True
        try:
            self._writer.flush()  # the last chunk goes before the end record
            self._writer.add_metadata("bnrobotics.end", end)
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()

    def close(self) -> Path:
        """Finish the file and rename it onto :attr:`path`; returns :attr:`path`.

        Raises
        ------
        RecordingError
            If ``path`` appeared meanwhile and ``overwrite`` is false (the partial file is kept).
        """
        if self._closed:
            return self.path
        counts = {t: c.count for t, c in self._channels.items()}
        self._finish({"complete": "true", "messages": json.dumps(counts)})
        if not self._overwrite and self.path.exists():
            raise RecordingError(
                f"The file '{self.path}' appeared while recording and overwrite is false; "
                f"the recording is kept at '{self.partial_path}'."
            )
        os.replace(self.partial_path, self.path)
        fsync_dir(self.path.parent)
        return self.path

    def abort(self, reason: str = "aborted", *, keep: bool | None = None) -> Path | None:
        """Finish the partial file marked incomplete; keep it (returned) or remove it.

        ``keep`` overrides the writer's ``keep_partial``.  The final :attr:`path` is never touched.
        """
        if self._closed:
            return None
        try:
            self._finish({"complete": "false", "error": str(reason)[:1000]})
        except Exception:  # a failing disk must not hide the original error
            log.exception("could not finish the partial log %s", self.partial_path)
        if self._keep_partial if keep is None else keep:
            log.warning("recording stopped (%s); the partial log is kept at %s", reason, self.partial_path)
            return self.partial_path
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.partial_path)
        return None


# --------------------------------------------------------------------------------------- reading
class RawMessage(NamedTuple):
    """One message as stored: times in nanoseconds, payload bytes."""

    log_time: int
    publish_time: int
    sequence: int
    data: bytes


@dataclass(frozen=True)
class ChannelInfo:
    """A channel of a log: topic, encodings, schema and metadata."""

    id: int
    topic: str
    message_encoding: str
    schema_name: str
    schema_encoding: str
    schema_data: bytes = field(repr=False)
    metadata: dict[str, str]


@dataclass
class LogFile:
    """The content of a bnrobotics log, by channel.

    Attributes
    ----------
    path : Path
    profile, library : str
        From the MCAP header.
    kind : str or None
        From the ``"bnrobotics.log"`` metadata record.
    info : dict of str to str
        The ``"bnrobotics.log"`` record.
    end : dict of str to str or None
        The ``"bnrobotics.end"`` record (None if the writer never finished).
    channels : dict of str to ChannelInfo
        Every channel seen, by topic.
    complete : bool
        True when the file was finished normally and read to its end without damage.
    problem : str or None
        Why it is not complete.
    """

    path: Path
    profile: str
    library: str
    kind: str | None
    info: dict[str, str]
    end: dict[str, str] | None
    channels: dict[str, ChannelInfo]
    complete: bool
    problem: str | None
    _messages: dict[str, list[RawMessage]] = field(repr=False, default_factory=dict)

    @property
    def topics(self) -> list[str]:
        """Topics of all channels, in the order they appear."""
        return list(self.channels)

    def messages(self, topic: str) -> list[RawMessage]:
        """The messages of ``topic`` in file order (empty if it has none).

        Raises
        ------
        RecordingError
            If the log has no channel ``topic``.
        """
        self._info(topic)
        return self._messages.get(topic, [])

    def _info(self, topic: str) -> ChannelInfo:
        try:
            return self.channels[topic]
        except KeyError:
            raise RecordingError(
                f"The log '{self.path}' has no channel {topic!r}; it has {sorted(self.channels)}."
            ) from None

    def table_dtype(self, topic: str) -> np.dtype:
        """The row dtype of the table channel ``topic``."""
        ch = self._info(topic)
        if ch.message_encoding != BLOCK_ENCODING:
            raise RecordingError(f"The channel {topic!r} of '{self.path}' is not a table ({ch.message_encoding}).")
        return dtype_from_json(ch.schema_data)

    def table(self, topic: str) -> np.ndarray:
        """All blocks of the table channel ``topic`` concatenated in file order.

        Returns
        -------
        ndarray of shape (n_rows,), structured
        """
        dt = self.table_dtype(topic)
        return decode_blocks([m.data for m in self.messages(topic)], dt, what=f"channel {topic!r} of '{self.path}'")

    def json(self, topic: str) -> list[Any]:
        """The decoded messages of the JSON channel ``topic`` in file order."""
        ch = self._info(topic)
        if ch.message_encoding != "json":
            raise RecordingError(f"The channel {topic!r} of '{self.path}' is not JSON ({ch.message_encoding}).")
        try:
            return [json.loads(m.data) for m in self.messages(topic)]
        except ValueError as exc:
            raise RecordingError(f"A message of channel {topic!r} of '{self.path}' is not valid JSON: {exc}.") from None


_MESSAGE_TIMES = struct.Struct("<IQQ")
"""sequence, log_time, publish_time of a Message record (after its 2-byte channel id)."""
_SKIPPED = frozenset({Opcode.MESSAGE_INDEX, Opcode.CHUNK_INDEX, Opcode.ATTACHMENT, Opcode.ATTACHMENT_INDEX, Opcode.STATISTICS,
                      Opcode.METADATA_INDEX, Opcode.SUMMARY_OFFSET, Opcode.DATA_END})


def _chunk_bytes(chunk: Chunk) -> bytes:
    """The uncompressed records of a chunk, its CRC checked."""
    if chunk.compression == "lz4":
        import lz4.frame

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "zstd":
        import zstandard

        data = zstandard.decompress(chunk.data, chunk.uncompressed_size)
    elif chunk.compression == "":
        data = bytes(chunk.data)
    else:
        raise ValueError(f"unknown chunk compression {chunk.compression!r}")
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("the chunk's CRC does not match its data")
    return data


def read_log(
    path: str | os.PathLike[str],
    *,
    topics: Iterable[str] | None = None,
    kind: str | None = None,
    warn: bool = True,
    stacklevel: int = 2,
) -> LogFile:
    """Read a bnrobotics MCAP log by its channels.

    The file is read sequentially, so a file without a summary (the writer was killed) or cut at
    any byte reads back every complete chunk; the messages of a damaged or missing chunk are lost.

    Parameters
    ----------
    path : str or path-like
        The MCAP file.
    topics : iterable of str, optional
        Keep only these topics' messages (all channels are still listed).
    kind : str, optional
        Require the log's kind (e.g. ``"run"``).
    warn : bool, default=True
        Issue :class:`~logs.errors.TruncatedRecordingWarning` when the log is not complete.
    stacklevel : int, default=2
        Passed to :func:`warnings.warn` (callers that wrap this function add one per level).

    Returns
    -------
    LogFile

    Raises
    ------
    RecordingError
        If the file is missing or unreadable, is not MCAP, is not a bnrobotics log, or is not of
        the required ``kind``.

    Warns
    -----
    TruncatedRecordingWarning
        If the file is truncated, damaged, or was closed by an error.
    """
    p = Path(path)
    keep = None if topics is None else set(topics)
    try:
        f = open(p, "rb")
    except FileNotFoundError:
        raise RecordingError(f"The recording '{p}' does not exist.") from None
    except IsADirectoryError:
        raise RecordingError(f"The recording '{p}' is a directory, not an MCAP file.") from None
    except OSError as exc:
        raise RecordingError(f"The recording '{p}' cannot be opened: {exc.strerror or exc}.") from None
    with f:
        size = os.fstat(f.fileno()).st_size
        if f.read(len(_MAGIC)) != _MAGIC:
            raise RecordingError(f"The file '{p}' is not an MCAP file (it does not start with the MCAP magic bytes).")
        f.seek(len(_MAGIC))
        schemas: dict[int, Schema] = {}
        channels: dict[int, ChannelInfo] = {}
        by_topic: dict[str, ChannelInfo] = {}
        messages: dict[str, list[RawMessage]] = {}
        wanted: dict[int, list[RawMessage] | None] = {}  # channel id -> its message list, None: not kept
        meta: dict[str, dict[str, str]] = {}
        header: Header | None = None
        footer = False
        problem: str | None = None
        n_chunks = 0

        def take(rec: Any) -> None:
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                sc = schemas.get(rec.schema_id)
                info = ChannelInfo(
                    rec.id,
                    rec.topic,
                    rec.message_encoding,
                    sc.name if sc else "",
                    sc.encoding if sc else "",
                    bytes(sc.data) if sc else b"",
                    dict(rec.metadata),
                )
                channels[rec.id] = info
                by_topic.setdefault(rec.topic, info)
                wanted.pop(rec.id, None)

        def message(cid: int, data, b: int, e: int) -> None:
            try:
                dest = wanted[cid]
            except KeyError:
                ch = channels.get(cid)
                dest = messages.setdefault(ch.topic, []) if ch is not None and (keep is None or ch.topic in keep) else None
                if ch is not None:
                    wanted[cid] = dest
            if dest is not None:
                seq, log_time, publish_time = _MESSAGE_TIMES.unpack_from(data, b + 2)
                dest.append(RawMessage(log_time, publish_time, seq, bytes(data[b + 22 : e])))

        pending: tuple[int, Chunk, dict[int, np.ndarray]] | None = None  # a chunk and its message indexes so far

        # a complete file lists every schema and channel in its summary: read them first, so that each chunk's
        # kept messages are reached through its message indexes (the others are never touched)
        if size >= 2 * len(_MAGIC) + 29:
            f.seek(size - len(_MAGIC) - 29)
            tail = f.read(29 + len(_MAGIC))
            if tail[-len(_MAGIC):] == _MAGIC and tail[0] == Opcode.FOOTER:
                summary_start = int.from_bytes(tail[9:17], "little")
                if len(_MAGIC) < summary_start < size:
                    f.seek(summary_start)
                    try:
                        while f.tell() < size - len(_MAGIC) - 29:
                            rh = f.read(9)
                            op, ln = rh[0], int.from_bytes(rh[1:9], "little")
                            rb = f.read(ln)
                            if op == Opcode.SCHEMA:
                                take(Schema.read(ReadDataStream(io.BytesIO(rb))))
                            elif op == Opcode.CHANNEL:
                                take(Channel.read(ReadDataStream(io.BytesIO(rb))))
                    except Exception:  # a damaged summary: the chunks are scanned instead
                        pass
            f.seek(len(_MAGIC))

        def scan(data: bytes) -> None:
            n, i = len(data), 0
            while i < n:  # the chunk's records: messages of unwanted channels are skipped unparsed
                op, ln = data[i], int.from_bytes(data[i + 1 : i + 9], "little")
                b, e = i + 9, i + 9 + ln
                if e > n:
                    raise ValueError(f"a record of the chunk runs past its end ({e} > {n})")
                if op == Opcode.MESSAGE:
                    message(data[b] | (data[b + 1] << 8), data, b, e)
                elif op == Opcode.SCHEMA:
                    take(Schema.read(ReadDataStream(io.BytesIO(data[b:e]))))
                elif op == Opcode.CHANNEL:
                    take(Channel.read(ReadDataStream(io.BytesIO(data[b:e]))))
                i = e

        def flush() -> None:
            nonlocal pending, n_chunks
            if pending is None:
                return
            at, chunk, index = pending
            pending = None
            try:
                if index and all(cid in channels for cid in index):
                    for cid in index:
                        if cid not in wanted:
                            ch = channels[cid]
                            wanted[cid] = messages.setdefault(ch.topic, []) if keep is None or ch.topic in keep else None
                    if all(wanted[cid] is None for cid in index):  # nothing kept in this chunk: not even decompressed
                        n_chunks += 1
                        return
                data = _chunk_bytes(chunk)
                if index and all(cid in channels for cid in index):
                    # every channel is known: jump to the kept channels' messages, skip the rest unread
                    n = len(data)
                    for cid, offs in index.items():
                        if cid not in wanted:
                            ch = channels[cid]
                            wanted[cid] = messages.setdefault(ch.topic, []) if keep is None or ch.topic in keep else None
                        if wanted[cid] is None:
                            continue
                        for o in np.sort(offs).tolist():
                            if o + 9 > n or data[o] != Opcode.MESSAGE:
                                raise ValueError(f"the message index points outside the chunk's messages (offset {o})")
                            e = o + 9 + int.from_bytes(data[o + 1 : o + 9], "little")
                            if e > n:
                                raise ValueError(f"a record of the chunk runs past its end ({e} > {n})")
                            message(cid, data, o + 9, e)
                else:
                    scan(data)
            except Exception as exc:
                raise type(exc)(str(exc), at) from None
            n_chunks += 1

        while True:
            offset = f.tell()
            head = f.read(9)
            if not head:
                break
            if len(head) < 9:
                problem = f"the file ends inside a record at byte {offset} of {size}"
                break
            opcode, length = head[0], int.from_bytes(head[1:9], "little")
            if length > size - offset - 9:
                if header is None:
                    raise RecordingError(f"The file '{p}' is not a readable MCAP file: a record runs past the end of the file.")
                problem = f"the file ends inside a record at byte {offset} of {size}"
                break
            if opcode == Opcode.MESSAGE_INDEX and pending is not None:
                body = f.read(length)
                if len(body) == length and length >= 6:
                    cid = body[0] | (body[1] << 8)
                    count = int.from_bytes(body[2:6], "little") // 16
                    pending[2][cid] = np.frombuffer(body, "<u8", count=2 * count, offset=6)[1::2]
                continue
            if opcode in _SKIPPED:  # chunk indexes, statistics, ...: not needed to read the data
                f.seek(length, os.SEEK_CUR)
                continue
            try:
                flush()  # a chunk is read once its message indexes (the records after it) are known
            except Exception as exc:
                problem = f"the chunk at byte {exc.args[-1]} is damaged ({type(exc).__name__}: {exc.args[0]})"
                break
            body = f.read(length)
            try:
                if opcode == Opcode.CHUNK:
                    pending = (offset, Chunk.read(ReadDataStream(io.BytesIO(body))), {})
                    continue
                stream = ReadDataStream(io.BytesIO(body))
                if opcode == Opcode.HEADER:
                    header = Header.read(stream)
                    if header.profile != PROFILE:
                        raise RecordingError(
                            f"The file '{p}' is an MCAP file but not a bnrobotics log "
                            f"(profile {header.profile!r}, written by {header.library!r})."
                        )
                elif header is None:
                    raise RecordingError(f"The file '{p}' is not a readable MCAP file (no header record).")
                elif opcode == Opcode.METADATA:
                    rec = Metadata.read(stream)
                    meta[rec.name] = dict(rec.metadata)
                elif opcode == Opcode.FOOTER:
                    footer = True
                    if f.read(len(_MAGIC)) != _MAGIC:
                        problem = f"the file ends inside the closing magic bytes (at byte {size})"
                    break
                elif opcode == Opcode.MESSAGE:
                    message(body[0] | (body[1] << 8), body, 0, len(body))
                elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                    take((Schema if opcode == Opcode.SCHEMA else Channel).read(stream))
            except RecordingError:
                raise
            except Exception as exc:  # any failure to parse bytes means a cut or damaged file
                if header is None:
                    raise RecordingError(f"The file '{p}' is not a readable MCAP file: {exc}.") from None
                what = "chunk" if opcode == Opcode.CHUNK else "record"
                problem = f"the {what} at byte {offset} is damaged ({type(exc).__name__}: {exc})"
                break
        if pending is not None:  # the last chunk (its indexes cut, or no record after it)
            try:
                flush()
            except Exception as exc:
                problem = problem or f"the chunk at byte {exc.args[-1]} is damaged ({type(exc).__name__}: {exc.args[0]})"
        if header is None:  # pragma: no cover - the magic was there but no header followed
            raise RecordingError(f"The file '{p}' is not a readable MCAP file (no header record).")
        if problem is None and not footer:
            problem = f"the file ends at byte {size} before the MCAP footer"
        info = meta.get("bnrobotics.log")
        if info is None:
            if problem is None:
                raise RecordingError(f"The file '{p}' is a bnrobotics-profile MCAP file without its 'bnrobotics.log' record.")
            info = {}
        file_kind = info.get("kind")
        if kind is not None and file_kind is not None and file_kind != kind:
            raise RecordingError(f"The file '{p}' is a bnrobotics {file_kind} log, not a {kind} log.")
        end = meta.get("bnrobotics.end")
        if problem is None and end is not None and end.get("complete") != "true":
            problem = f"the writer stopped with an error ({end.get('error', 'unknown')})"
        elif problem is None and end is None:
            problem = "the writer did not finish the log"
        n_read = sum(len(v) for v in messages.values())
        if problem is not None and warn:
            warnings.warn(
                f"The recording '{p}' is incomplete: {problem}; read the {n_read} messages of its "
                f"{n_chunks} complete chunks.",
                TruncatedRecordingWarning,
                stacklevel=stacklevel,
            )
        return LogFile(
            path=p,
            profile=header.profile,
            library=header.library,
            kind=file_kind,
            info=info,
            end=end,
            channels=by_topic,
            complete=problem is None,
            problem=problem,
            _messages=messages,
        )
