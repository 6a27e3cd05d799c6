"""The MCAP recorder: raw frames, DBC-decoded and derived channels in ROS 2 CDR, zstd chunks.

Records are packed with numpy, a whole batch per channel at once (:mod:`daq.mcapio.cdr`). Raw
frames, DBC-decoded and derived channels go into chunks of their own (:data:`LANES`), so that a
reader of one kind skips the others' chunks by the summary's chunk index without decompressing
them. A chunk's records region is compressed with zstandard and written with its Message Index
records and flushed to the OS as soon as the chunk closes and is compressed: when its first message is
``flush_interval_s`` (0.5 s) old (in message time, or by ``clock`` in live mode), when its records
reach ``chunk_size``, or when :meth:`Recorder.write_chunks` says so (the aligned sink does at the end
of each half second of frame time). A crash so loses at most about one interval of each kind.
The compression runs in a thread of the recorder's own (zstandard and zlib release the GIL, so it
takes another core, not the caller's time); the chunks are written by the caller's thread, in the
order they closed, as their compression ends (at the latest before any other record and at close),
so the file's bytes are the same as compressing in line.
:meth:`Recorder.close` writes the summary (schemas, channels, statistics, chunk/attachment/metadata
indexes, summary offsets) and the footer; the file layout is described in ``docs/recording-format.md``.
"""

from __future__ import annotations

import errno
import os
import zlib
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import BinaryIO

import cantools
import numpy as np
import zstandard

from bridge.batch_decode import BatchDecoder, DecodedMessage
from daq import __version__, msg
from daq.mcapio import integrity
from daq.mcapio import records as rec
from daq.mcapio.cdr import encode_records, record_dtype
from daq.mcapio.dbc_channels import DecodedType, decoded_types
from daq.mcapio.errors import RecordingError
from daq.mcapio.msgdef import STRING, Leaf, MessageRegistry
from daq.outputs import open_stream
from daq.records import VERDICTS, BusStatistics, FrameBatch, WindowBatch
from model.constants import NS_PER_S
from model.errors import ParameterError
from model.identify import IDENTIFIED, TractionFit

FRAME_TYPE = "can_msgs/msg/Frame"
#: derived channels: topic -> message type, each built from a WindowBatch or BusStatistics
DERIVED_TOPICS = {
    "/derived/TractiveState": "lgp30_msgs/msg/TractiveState",
    "/derived/Speeds": "lgp30_msgs/msg/Speeds",
    "/derived/Verdict": "lgp30_msgs/msg/Verdict",
}
BUS_STATS_TOPIC = "/derived/BusStats"
EVENT_TOPIC = "/derived/Events"
EVENT_TYPE = "lgp30_msgs/msg/Event"
IDENTIFICATION_TOPIC = "/derived/Identification"
IDENTIFICATION_TYPE = "lgp30_msgs/msg/Identification"
BUS_STATS_TYPE = "lgp30_msgs/msg/BusStats"
#: upper bound of the bytes of the derived records of one window
WINDOW_ROW_BYTES = 512
PROFILE = "ros2"
_INT32_MAX = 2**31 - 1
#: topic prefixes whose channels share chunks; each prefix has its own open chunk
LANES = ("/can/", "/decoded/", "/derived/")
_FRAMES, _DECODED, _DERIVED = range(len(LANES))


def _lane_of(topic: str) -> int:
    return next(i for i, prefix in enumerate(LANES) if topic.startswith(prefix))


@dataclass
class _Stream:
    channel_id: int
    leaves: tuple[Leaf, ...]
    strings: tuple[bytes, ...]
    stride: int
    lane: int


#: closed chunks left to compress at most (a caller faster than zstd then waits, so memory stays bounded)
MAX_COMPRESSING = 4


@dataclass
class _OpenChunk:
    """Records of one lane not yet written: packed blocks and their message index entries."""

    blocks: list[np.ndarray] = field(default_factory=list)
    index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)
    size: int = 0
    first_t: int = 0
    opened_at: int = 0
    start: int = 2**64 - 1
    end: int = 0


class Recorder:
    """Write a recording to ``target`` (a path, or a binary file object open for writing).

    Parameters
    ----------
    target : path-like or binary file object
        Where the recording goes: a path, or a binary file object open for writing (left open).
    can_channel : str, default "can0"
        Name of the bus; raw frames go to ``/can/<can_channel>`` with that frame_id.
    dbc_path : path-like, optional
        The DBC; attached to the file, and its messages give the ``/decoded/*`` channels.
    scenario_toml : str, optional
        The scenario's TOML text, attached as ``scenario.toml``.
    metadata : mapping of str to mapping of str to str, optional
        Metadata records, name -> {key: value} strings (``calibration``, ``scenario``,
        ``lgp30``; ``lgp30`` gets ``version`` if not given).
    flush_interval_s : float, default 0.5
        A chunk is written once its first message is this old [s].
    chunk_size : int, default 4 MiB
        A chunk is written once its uncompressed records reach this size [bytes] (at least 1024).
    clock : callable, optional
        Wall clock [ns] (e.g. ``time.monotonic_ns``) for the interval in live mode; without it
        the interval is measured in message time.
    compression_level : int, default 1
        zstd level.
    decoded : bool, default True
        Write the ``/decoded/*`` channels (False: only attach the DBC; about half the size,
        and ``lgp30 analyze FILE --record OUT`` writes them later).
    overwrite : bool, default False
        Replace an existing file at the path ``target`` (never through a symbolic link:
        :func:`daq.outputs.open_stream`); without it an existing file is an error.
    """

    def __init__(
        self,
        target: str | os.PathLike[str] | BinaryIO,
        *,
        can_channel: str = "can0",
        dbc_path: str | os.PathLike[str] | None = None,
        scenario_toml: str | None = None,
        metadata: Mapping[str, Mapping[str, str]] | None = None,
        flush_interval_s: float = 0.5,
        chunk_size: int = 4 << 20,
        clock: Callable[[], int] | None = None,
        compression_level: int = 1,
        decoded: bool = True,
        overwrite: bool = False,
    ) -> None:
        if not flush_interval_s > 0:
            raise ParameterError(f"flush_interval_s must be > 0 s, got {flush_interval_s!r}")
        if chunk_size < 1024:
            raise ParameterError(f"chunk_size must be >= 1024 bytes, got {chunk_size!r}")
        self._interval_ns = int(flush_interval_s * NS_PER_S)
        self._chunk_size = chunk_size
        self._clock = clock
        self._compressor = zstandard.ZstdCompressor(level=compression_level)
        self._registry = MessageRegistry(msg.definition_text)
        self._can_channel = can_channel
        self._schemas: dict[str, int] = {}
        self._schema_records: list[bytes] = []
        self._channel_records: list[bytes] = []
        self._streams: dict[tuple[str, tuple[bytes, ...]], _Stream] = {}
        self._channel_ids: dict[str, int] = {}
        self._stats = rec.Statistics()
        self._chunk_indexes: list[rec.ChunkIndex] = []
        self._attachment_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._open = [_OpenChunk() for _ in LANES]
        #: closed chunks in the order they closed, with their records and their compression's future
        self._compressing: deque[tuple[_OpenChunk, bytes, Future[tuple[bytes, int]]]] = deque()
        self._compression: ThreadPoolExecutor | None = None
        self._closed = False
        self._failure: str | None = None
        self._decoded: tuple[DecodedType, ...] = ()
        self._decoded_row_bytes = 0
        if isinstance(target, (str, os.PathLike)):
            self._name = os.fspath(target)
            self._file: BinaryIO = open_stream(self._name, force=overwrite)
            self._owns_file = True
        else:
            self._name = getattr(target, "name", "<stream>")
            self._file = target
            self._owns_file = False
        self._offset = 0
        self._good_offset = 0
        self._write(rec.MAGIC + rec.header(PROFILE, f"lgp30-daq/{__version__}"))
        if dbc_path is not None and decoded:
            database = cantools.database.load_file(os.fspath(dbc_path))
            self._decoded = decoded_types(database)
            self._decoder = BatchDecoder(database)
            for decoded_type in self._decoded:
                self._registry.register(decoded_type.type_name, decoded_type.definition)
            self._decoded_row_bytes = max(
                record_dtype(self._registry.leaves(d.type_name), []).itemsize for d in self._decoded
            )
        if dbc_path is not None:
            self.add_attachment(Path(dbc_path).name, Path(dbc_path).read_bytes(), "text/plain")
        if scenario_toml is not None:
            self.add_attachment("scenario.toml", scenario_toml.encode("utf-8"), "application/toml")
        all_metadata = {"lgp30": {"version": __version__}, **(metadata or {})}
        for name, values in all_metadata.items():
            self.add_metadata(name, values)
        self._flush()

    # -- public API -------------------------------------------------------------------------

    def write_frames(self, batch: FrameBatch, decoded: Mapping[str, DecodedMessage] | None = None) -> None:
        """Record raw frames on ``/can/<channel>`` and the DBC's messages on ``/decoded/*``.

        Parameters
        ----------
        batch : FrameBatch
            The frames, classic CAN (8 data bytes at most).
        decoded : mapping of str to DecodedMessage, optional
            The batch's messages as the pipeline decoded them with the same DBC
            (:attr:`DecodedBatch.messages`), so they are not decoded twice; None: decoded here.
        """
        n = len(batch)
        if n == 0:
            return
        t_ns = self._checked_times(batch.t_ns, "FrameBatch.t_ns")
        for column in ("arbitration_id", "is_extended", "is_remote", "is_error", "dlc"):
            if getattr(batch, column).shape != (n,):
                raise ParameterError(
                    f"FrameBatch.{column} has shape {getattr(batch, column).shape}, not ({n},)"
                )
        if batch.data.shape != (n, 8):
            raise ParameterError(f"FrameBatch.data has shape {batch.data.shape}, not ({n}, 8)")
        if n and int(batch.dlc.max()) > 8:
            raise ParameterError(f"FrameBatch.dlc has {int(batch.dlc.max())}, more than 8")
        frame = self._stream(f"/can/{self._can_channel}", FRAME_TYPE, (self._can_channel.encode(),))
        row_bytes = {_FRAMES: frame.stride}
        if self._decoded:
            row_bytes[_DECODED] = self._decoded_row_bytes
        for start, stop in self._pieces(t_ns, row_bytes):
            part = slice(start, stop)
            t = t_ns[part]
            columns = {
                **self._stamp_columns("header.stamp", t),
                "id": batch.arbitration_id[part],
                "is_rtr": batch.is_remote[part],
                "is_extended": batch.is_extended[part],
                "is_error": batch.is_error[part],
                "dlc": batch.dlc[part],
                "data": batch.data[part],
            }
            self._append(frame, columns, t)
            self._append_decoded(batch, decoded, part, t)
        self._close_if_due()

    def write_windows(self, batch: WindowBatch) -> None:
        """Record the derived channels (tractive state, speeds, verdicts) of logger windows.

        Parameters
        ----------
        batch : WindowBatch
            The windows.
        """
        n = len(batch)
        if n == 0:
            return
        t_ns = self._checked_times(batch.t_ns, "WindowBatch.t_ns")
        for name in ("verdict", "measured_verdict"):
            top = int(np.asarray(getattr(batch, name)).max())
            if top >= len(VERDICTS):
                raise ParameterError(f"WindowBatch.{name} has code {top}; known: {VERDICTS}")
        for start, stop in self._pieces(t_ns, {_DERIVED: WINDOW_ROW_BYTES}):
            part = slice(start, stop)
            t = t_ns[part]
            for topic, type_name in DERIVED_TOPICS.items():
                leaves = self._registry.leaves(type_name)
                verdict_leaves = [leaf.path for leaf in leaves if leaf.type_name == STRING]
                if verdict_leaves:  # one stream per combination of the verdict strings
                    codes = np.stack([np.asarray(getattr(batch, p))[part] for p in verdict_leaves], axis=1)
                    for combination in np.unique(codes, axis=0):
                        rows = (codes == combination).all(axis=1)
                        strings = tuple(VERDICTS[c].encode() for c in combination)
                        stream = self._stream(topic, type_name, strings)
                        self._append(stream, self._window_columns(batch, part, leaves, rows, t), t[rows])
                else:
                    stream = self._stream(topic, type_name, ())
                    self._append(stream, self._window_columns(batch, part, leaves, None, t), t)
        self._close_if_due()

    def write_bus_statistics(self, t_ns: int, stats: BusStatistics) -> None:
        """Record the logger's bus counters at ``t_ns`` on ``/derived/BusStats``.

        Parameters
        ----------
        t_ns : int
            Time of the snapshot [ns].
        stats : BusStatistics
            The counters.
        """
        t = self._checked_times(np.array([t_ns], np.int64), "t_ns")
        columns = {
            **self._stamp_columns("stamp", t),
            "received": stats.received,
            "decoded": stats.decoded,
            **{f"rejected_{k}": v for k, v in stats.rejected.items()},
            "lost": stats.lost_total,
            "error_frames": stats.error_frames,
            "queue_overflow": stats.queue_overflow,
        }
        stream = self._stream(BUS_STATS_TOPIC, BUS_STATS_TYPE, ())
        unknown = set(columns) - {leaf.path for leaf in stream.leaves}
        if unknown:
            raise ParameterError(f"BusStatistics.rejected has unknown reasons {sorted(unknown)}")
        self._append(stream, columns, t)
        self._close_if_due()

    def write_event(self, t_ns: int, level: str, text: str) -> None:
        """Record one logger event (a bus gap, a reconnect ...) at ``t_ns`` on ``/derived/Events``.

        Parameters
        ----------
        t_ns : int
            Time of the event [ns].
        level : str
            Its level.
        text : str
            What happened.
        """
        t = self._checked_times(np.array([t_ns], np.int64), "t_ns")
        stream = self._stream(EVENT_TOPIC, EVENT_TYPE, (level.encode("utf-8"), text.encode("utf-8")))
        self._append(stream, self._stamp_columns("stamp", t), t)
        self._close_if_due()

    def write_identification(self, t_ns: int, fit: TractionFit) -> None:
        """Record one refit of the identified soil quantities at ``t_ns`` on ``/derived/Identification``.

        Parameters
        ----------
        t_ns : int
            Time of the refit [ns].
        fit : TractionFit
            The fit: values, 95 % intervals, variability and windows used.
        """
        t = self._checked_times(np.array([t_ns], np.int64), "t_ns")
        columns: dict[str, object] = {
            **self._stamp_columns("stamp", t),
            "variability_pct_fitted": fit.variability_pct,
            "windows_used": fit.windows_used,
            "identified": fit.identified,
        }
        for name in IDENTIFIED:
            lo, hi = fit.ci95[name]
            stem = name.removesuffix("_n")
            suffix = "_n" if name.endswith("_n") else ""
            columns.update({name: fit.values[name], f"{stem}_lo{suffix}": lo, f"{stem}_hi{suffix}": hi})
        self._append(self._stream(IDENTIFICATION_TOPIC, IDENTIFICATION_TYPE, ()), columns, t)
        self._close_if_due()

    def add_attachment(self, name: str, data: bytes, media_type: str, log_time_ns: int = 0) -> None:
        """Attach a file (DBC, scenario...) to the recording.

        Parameters
        ----------
        name : str
            Name of the attachment.
        data : bytes
            Its content.
        media_type : str
            Its media type (``text/plain``).
        log_time_ns : int, default 0
            Its log time [ns].
        """
        record = rec.attachment(log_time_ns, 0, name, media_type, data)
        offset = self._write_record(record)
        self._attachment_indexes.append(
            rec.attachment_index(offset, len(record), log_time_ns, name, media_type, len(data))
        )
        self._stats.attachment_count += 1

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        """Add a Metadata record of string keys and values, sealed with its checksum.

        Parameters
        ----------
        name : str
            Name of the record.
        values : mapping of str to str
            Its keys and values; key ``sha256`` is the checksum's (:mod:`daq.mcapio.integrity`) and
            must not be used.
        """
        bad = {k: v for k, v in values.items() if not (isinstance(k, str) and isinstance(v, str))}
        if bad:
            raise ParameterError(f"metadata {name!r} must map str to str, got {bad!r}")
        if integrity.CHECKSUM_KEY in values:
            raise ParameterError(f"metadata {name!r}: key {integrity.CHECKSUM_KEY!r} is the checksum's")
        record = rec.metadata(name, integrity.sealed(name, values))
        offset = self._write_record(record)
        self._metadata_indexes.append(rec.metadata_index(offset, len(record), name))
        self._stats.metadata_count += 1

    def poll(self) -> None:
        """Write the current chunk if it is due (call regularly in live mode when frames pause)."""
        self._close_if_due()

    def write_chunks(self) -> None:
        """Close and write every open chunk now (at the end of a group of whole periods)."""
        for lane in range(len(LANES)):
            self._close_chunk(lane)

    def close(self) -> None:
        """Write the pending chunk, the summary and the footer, and close the file (idempotent)."""
        if self._closed:
            return
        try:
            if self._failure is None:
                self.write_chunks()
                self._write_compressed(wait=True)
                self._write(rec.data_end())
                self._write_summary()
                self._flush()
        finally:
            self._closed = True
            if self._compression is not None:
                self._compression.shutdown(cancel_futures=True)
            if self._owns_file:
                self._file.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    # -- streams and chunks -----------------------------------------------------------------

    def _stream(self, topic: str, type_name: str, strings: tuple[bytes, ...]) -> _Stream:
        key = (topic, strings)
        stream = self._streams.get(key)
        if stream is not None:
            return stream
        self._declare(topic, type_name)
        leaves = self._registry.leaves(type_name)
        stride = record_dtype(leaves, [len(s) + 1 for s in strings]).itemsize
        stream = _Stream(self._channel_ids[topic], leaves, strings, stride, _lane_of(topic))
        self._streams[key] = stream
        return stream

    def _declare(self, topic: str, type_name: str) -> None:
        """Write the schema and channel records of ``topic`` if not done yet."""
        if type_name not in self._schemas:
            schema_id = len(self._schemas) + 1
            text = self._registry.schema_text(type_name).encode("utf-8")
            record = rec.schema(schema_id, type_name, "ros2msg", text)
            self._schemas[type_name] = schema_id
            self._schema_records.append(record)
            self._stats.schema_count += 1
            self._write_record(record)
        if topic not in self._channel_ids:
            channel_id = len(self._channel_ids) + 1
            record = rec.channel(channel_id, self._schemas[type_name], topic, "cdr", {})
            self._channel_ids[topic] = channel_id
            self._channel_records.append(record)
            self._stats.channel_count += 1
            self._write_record(record)

    def _append(self, stream: _Stream, columns: dict[str, object], t_ns: np.ndarray) -> None:
        n = len(t_ns)
        if n == 0:
            return
        counts = self._stats.channel_message_counts
        first = counts.get(stream.channel_id, 0)
        sequence = (first + np.arange(n, dtype=np.uint64)) & np.uint64(0xFFFFFFFF)
        block = encode_records(stream.leaves, columns, stream.strings, stream.channel_id, sequence, t_ns)
        chunk = self._open[stream.lane]
        if not chunk.blocks:
            chunk.first_t = int(t_ns[0])
            chunk.opened_at = self._clock() if self._clock is not None else 0
        offsets = chunk.size + np.arange(n, dtype=np.uint64) * np.uint64(stream.stride)
        chunk.index.setdefault(stream.channel_id, []).append((t_ns, offsets))
        chunk.blocks.append(block)
        chunk.size += block.size
        chunk.start = min(chunk.start, int(t_ns.min()))
        chunk.end = max(chunk.end, int(t_ns.max()))
        counts[stream.channel_id] = first + n

    def _append_decoded(
        self,
        batch: FrameBatch,
        decoded: Mapping[str, DecodedMessage] | None,
        part: slice,
        t_ns: np.ndarray,
    ) -> None:
        if not self._decoded:
            return
        if decoded is None:
            messages = self._decoder.decode(batch.slice(part.start, part.stop)).messages
        else:
            messages = {name: m.rows_in(part.start, part.stop) for name, m in decoded.items()}
        for decoded_type in self._decoded:
            message = messages[decoded_type.message_name]
            if not len(message):
                continue
            t = t_ns[message.rows]
            values = {field: message.signals[name] for name, field in decoded_type.fields.items()}
            columns = {**self._stamp_columns("stamp", t), **values}
            self._append(self._stream(decoded_type.topic, decoded_type.type_name, ()), columns, t)

    def _window_columns(
        self,
        batch: WindowBatch,
        part: slice,
        leaves: tuple[Leaf, ...],
        rows: np.ndarray | None,
        t_ns: np.ndarray,
    ) -> dict[str, object]:
        select = slice(None) if rows is None else rows
        columns: dict[str, object] = self._stamp_columns("stamp", t_ns[select])
        for leaf in leaves:
            if leaf.type_name != STRING and not leaf.path.startswith("stamp."):
                columns[leaf.path] = np.asarray(getattr(batch, leaf.path))[part][select]
        return columns

    def _pieces(self, t_ns: np.ndarray, row_bytes: dict[int, int]) -> Iterator[tuple[int, int]]:
        """Row ranges of a time-ordered batch that each fit the open chunks of the lanes written.

        ``row_bytes`` bounds the bytes one row adds to each lane; full or due chunks are closed.
        """
        start, n = 0, len(t_ns)
        while start < n:
            room = n - start
            for lane, size in row_bytes.items():
                chunk = self._open[lane]
                first = chunk.first_t if chunk.blocks else int(t_ns[start])
                lane_room = (self._chunk_size - chunk.size) // size
                if self._clock is None:
                    lane_room = min(lane_room, int(np.searchsorted(t_ns[start:], first + self._interval_ns)))
                if lane_room < 1 and chunk.blocks:
                    self._close_chunk(lane)
                    break
                room = min(room, lane_room)
            else:
                stop = min(n, start + max(room, 1))
                yield start, stop
                start = stop

    def _close_if_due(self) -> None:
        self._write_compressed(wait=False)
        for lane, chunk in enumerate(self._open):
            if not chunk.blocks:
                continue
            if self._clock is not None:
                due = self._clock() - chunk.opened_at >= self._interval_ns
            else:
                due = chunk.end - chunk.first_t >= self._interval_ns
            if due or chunk.size >= self._chunk_size:
                self._close_chunk(lane)

    def _close_chunk(self, lane: int) -> None:
        """Hand a lane's open chunk to the compression thread; write the chunks compressed so far."""
        open_chunk = self._open[lane]
        if not open_chunk.blocks:
            return
        self._open[lane] = _OpenChunk()
        records = b"".join(memoryview(block) for block in open_chunk.blocks)
        if self._compression is None:
            self._compression = ThreadPoolExecutor(max_workers=1, thread_name_prefix="lgp30-mcap-zstd")
        future = self._compression.submit(_compressed, self._compressor, records)
        self._compressing.append((open_chunk, records, future))
        self._write_compressed(wait=False)

    def _write_compressed(self, wait: bool) -> None:
        """Write the closed chunks whose compression has ended, in the order they closed (all of them,
        waiting, with ``wait``; the oldest, waiting, while more than :data:`MAX_COMPRESSING` are left):
        each with its Message Index records, flushed to the OS."""
        pending = self._compressing
        while pending and (wait or len(pending) > MAX_COMPRESSING or pending[0][2].done()):
            open_chunk, records, future = pending.popleft()
            compressed, crc = future.result()
            self._write_chunk(open_chunk, records, compressed, crc)

    def _write_chunk(self, open_chunk: _OpenChunk, records: bytes, compressed: bytes, crc: int) -> None:
        start, end = open_chunk.start, open_chunk.end
        chunk = rec.chunk(start, end, len(records), crc, "zstd", compressed)
        chunk_offset = self._offset
        index_offsets = {}
        indexes = []
        position = chunk_offset + len(chunk)
        for channel_id, parts in open_chunk.index.items():
            t_ns = np.concatenate([t for t, _ in parts])
            offsets = np.concatenate([o for _, o in parts])
            order = np.argsort(t_ns, kind="stable")
            entries = np.empty((len(t_ns), 2), "<u8")
            entries[:, 0] = t_ns[order]
            entries[:, 1] = offsets[order]
            index = rec.message_index(channel_id, entries.tobytes())
            index_offsets[channel_id] = position
            position += len(index)
            indexes.append(index)
        index_bytes = b"".join(indexes)
        self._write(chunk + index_bytes)
        self._flush()
        self._chunk_indexes.append(
            rec.ChunkIndex(
                start=start,
                end=end,
                offset=chunk_offset,
                length=len(chunk),
                message_index_offsets=index_offsets,
                message_index_length=len(index_bytes),
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(records),
            )
        )
        stats = self._stats
        stats.start = start if not stats.chunk_count else min(stats.start, start)
        stats.end = max(stats.end, end)
        stats.chunk_count += 1

    def _write_summary(self) -> None:
        stats = self._stats
        stats.message_count = sum(stats.channel_message_counts.values())
        groups = [
            (rec.SCHEMA, b"".join(self._schema_records)),
            (rec.CHANNEL, b"".join(self._channel_records)),
            (rec.STATISTICS, stats.to_record()),
            (rec.CHUNK_INDEX, b"".join(index.to_record() for index in self._chunk_indexes)),
            (rec.ATTACHMENT_INDEX, b"".join(self._attachment_indexes)),
            (rec.METADATA_INDEX, b"".join(self._metadata_indexes)),
        ]
        summary_start = self._offset
        position = summary_start
        offsets = []
        for opcode, group in groups:
            if group:
                offsets.append(rec.summary_offset(opcode, position, len(group)))
                position += len(group)
        summary = b"".join(group for _, group in groups) + b"".join(offsets)
        self._write(summary + rec.footer(summary_start, position, summary) + rec.MAGIC)

    # -- file -------------------------------------------------------------------------------

    def _checked_times(self, t_ns: np.ndarray, name: str) -> np.ndarray:
        self._check_open()
        t = np.asarray(t_ns)
        if t.dtype.kind not in "iu":
            raise ParameterError(f"{name} must be integer nanoseconds, got dtype {t.dtype}")
        if t.size and (int(t.min()) < 0 or int(t.max()) // NS_PER_S > _INT32_MAX):
            raise ParameterError(f"{name} must lie in [0, 2**31) s, got {int(t.min())}..{int(t.max())} ns")
        return t.astype(np.int64, copy=False)

    @staticmethod
    def _stamp_columns(prefix: str, t_ns: np.ndarray) -> dict[str, np.ndarray]:
        sec, nanosec = np.divmod(t_ns, NS_PER_S)
        return {f"{prefix}.sec": sec, f"{prefix}.nanosec": nanosec}

    def _check_open(self) -> None:
        if self._failure is not None:
            raise RecordingError(self._failure)
        if self._closed:
            raise RecordingError(f"recording {self._name} is closed")

    def _write_record(self, record: bytes) -> int:
        """Write a record after the chunks still compressing (so the file keeps the order of the
        calls); returns its offset."""
        self._write_compressed(wait=True)
        offset = self._offset
        self._write(record)
        return offset

    def _write(self, data: bytes) -> None:
        self._check_open()
        try:
            self._file.write(data)  # daq.outputs' file loops over short writes itself
        except OSError as exc:
            self._fail(exc)
        self._offset += len(data)

    def _flush(self) -> None:
        try:
            self._file.flush()
        except OSError as exc:
            self._fail(exc)
        self._good_offset = self._offset

    def _fail(self, exc: OSError) -> None:
        """Cut the file back to the last complete chunk and raise :class:`RecordingError`."""
        reason = "disk full" if exc.errno == errno.ENOSPC else f"I/O error ({exc.strerror or exc})"
        self._failure = (
            f"recording {self._name} stopped: {reason}; the file is readable up to byte "
            f"{self._good_offset} (the last complete chunk)"
        )
        try:
            self._file.seek(self._good_offset)
            self._file.truncate()
            self._file.flush()
        except (OSError, ValueError, AttributeError):
            pass  # the reader reports whatever partial record is left
        raise RecordingError(self._failure) from exc


def _compressed(compressor: zstandard.ZstdCompressor, records: bytes) -> tuple[bytes, int]:
    """``records`` compressed, and their CRC-32 (in the compression thread: both release the GIL)."""
    return compressor.compress(records), zlib.crc32(records)
