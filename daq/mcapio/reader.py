"""Read recordings chunk by chunk with flat memory: frames, windows, any fixed-layout channel.

The data section is walked record by record from the start (so a file without summary, cut by a
crash, reads up to its last complete chunk); a valid summary lets the walk jump over damage to
the next indexed record, gives the Schema and Channel records when those of the data section are
damaged (a broken Header record), and lets a pass that wants some channels skip the chunks that
hold none of them (by the chunk index's channels, without reading them). Chunks are decoded in
time order (by their message start time, which the chunk index confirms or, where it disagrees,
the chunk's messages give), whatever their order in the file, and frames come out merged in log
time; chunks found out of order are counted in the report. Every length read from the
file is checked against the bytes left and against ``max_record_bytes`` before anything is
allocated. Message records are decoded in runs (:mod:`daq.mcapio.scan`) through numpy structured
views (:mod:`daq.mcapio.cdr`); any writer's ``can_msgs/msg/Frame`` (other frame_id lengths,
big-endian CDR, unchunked files) takes the same path. What could not be read is in
:attr:`RecordingReader.report`.
"""

from __future__ import annotations

import functools
import itertools
import os
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import BinaryIO

import numpy as np
import zstandard

from daq import msg
from daq.mcapio import integrity
from daq.mcapio import records as rec
from daq.mcapio.cdr import BODY_START, decode_records
from daq.mcapio.errors import RecordingError
from daq.mcapio.msgdef import Leaf, MessageRegistry
from daq.mcapio.scan import Run, Tail, runs
from daq.mcapio.writer import DERIVED_TOPICS, FRAME_TYPE
from daq.records import VERDICTS, FrameBatch, WindowBatch
from model.errors import Lgp30Error

#: largest record (and decompressed chunk) the reader accepts [bytes]
MAX_RECORD_BYTES = 1 << 30
#: top-level Message records are gathered into blocks of this size before decoding [bytes]
UNCHUNKED_BLOCK_BYTES = 4 << 20
_FRAME_FIELDS = ("id", "is_rtr", "is_extended", "is_error", "dlc", "data")


@dataclass
class ReadReport:
    """What a pass over the file read, and what it could not (``damage``: offset, bytes, why).

    Parameters
    ----------
    complete : bool
        Whether the pass read everything.
    chunks_read : int
        Chunks decompressed and decoded.
    chunks_damaged : int
        Chunks that could not be read.
    chunks_skipped : int
        Chunks not read: the summary says they hold none of the channels asked for.
    bytes_unreadable : int
        Bytes lost to damage [bytes].
    messages_read : int
        Messages decoded.
    last_good_t_ns : int or None
        Log time of the latest message decoded [ns] (None: none).
    chunks_out_of_order : int
        Chunks that lie in the file before a chunk with earlier messages of one of their channels
        (all are decoded in time order).
    frames_out_of_order : int
        Frames still earlier than frames already delivered after the chunks were put in time order
        (a chunk whose start time lies, in a file without summary): dropped, not delivered.
    reason : str
        The first loss, one line (empty if none).
    damage : list of (int, int, str)
        Each loss: offset [bytes], size [bytes], why.
    """

    complete: bool = True
    chunks_read: int = 0
    chunks_damaged: int = 0
    #: chunks not read: the summary says they hold none of the channels asked for
    chunks_skipped: int = 0
    bytes_unreadable: int = 0
    messages_read: int = 0
    last_good_t_ns: int | None = None
    #: chunks that lie in the file before a chunk with earlier messages of one of their channels
    #: (all are decoded in time order)
    chunks_out_of_order: int = 0
    #: frames still earlier than frames already delivered after the chunks were put in time order
    #: (a chunk whose start time lies, in a file without summary): dropped, not delivered
    frames_out_of_order: int = 0
    reason: str = ""
    damage: list[tuple[int, int, str]] = field(default_factory=list)

    def lose(self, offset: int, size: int, why: str) -> None:
        """Note unreadable bytes.

        Parameters
        ----------
        offset : int
            Where they start in the file [bytes].
        size : int
            How many [bytes].
        why : str
            Why they cannot be read.
        """
        self.complete = False
        self.bytes_unreadable += size
        self.damage.append((offset, size, why))
        if not self.reason:
            self.reason = f"{why} at byte {offset} ({size} bytes unreadable)"


@dataclass
class _Summary:
    metadata_offsets: list[int]
    attachment_offsets: list[int]
    data_end: int
    #: chunk offset -> its ChunkIndex (its channels are the keys of ``message_index_offsets``)
    chunk_index: dict[int, rec.ChunkIndex] = field(default_factory=dict)
    #: (opcode, content) of the summary's Schema and Channel records
    definitions: list[tuple[int, bytes]] = field(default_factory=list)

    @property
    def record_offsets(self) -> list[int]:
        """Offsets of the indexed records of the data section, in file order (where a walk resumes)."""
        return sorted({*self.chunk_index, *self.metadata_offsets, *self.attachment_offsets})


@dataclass(frozen=True)
class _Region:
    """A part of the data section decoded as one: a Chunk, or consecutive top-level Message records.

    ``start``: earliest log time of its messages (a chunk's, as confirmed), 0 for Message records;
    ``indexed``: the summary's chunk index agrees with the chunk's own header (its channels hold).
    """

    opcode: int
    offset: int
    length: int
    start: int = 0
    indexed: bool = False


class RecordingReader:
    """A recording opened for reading (a path or a seekable binary file object).

    Parameters
    ----------
    source : path-like or binary file object
        The MCAP file: a path (opened here, closed by :meth:`close`) or a seekable binary file object.
    max_record_bytes : int, default MAX_RECORD_BYTES
        Largest record (and decompressed chunk) accepted [bytes].
    """

    def __init__(self, source: str | os.PathLike[str] | BinaryIO, max_record_bytes: int = MAX_RECORD_BYTES):
        if isinstance(source, (str, os.PathLike)):
            self._file: BinaryIO = open(source, "rb")  # noqa: SIM115 - closed by close()
            self._name = os.fspath(source)
        else:
            self._file, self._name = source, getattr(source, "name", "<stream>")
        self._max_record = max_record_bytes
        self._size = self._file.seek(0, os.SEEK_END)
        if self._read(0, len(rec.MAGIC)) != rec.MAGIC:
            raise RecordingError(f"{self._name} is not an MCAP file (no MCAP magic at its start)")
        self._dctx = zstandard.ZstdDecompressor()
        self._summary = self._read_summary()
        self._schemas: dict[int, rec.SchemaRecord] = {}
        self._channels: dict[int, rec.ChannelRecord] = {}
        self._leaves: dict[int, tuple[Leaf, ...] | None] = {}
        #: Schema and Channel records registered so far (what a channel means may change with each)
        self._registrations = 0
        self._report: ReadReport | None = None
        for opcode, content in self._summary.definitions if self._summary else ():
            self._register(opcode, memoryview(content), self._summary.data_end, ReadReport())

    # -- public API -------------------------------------------------------------------------

    @property
    def report(self) -> ReadReport:
        """The :class:`ReadReport` of the last full pass (a pass is made if none was).

        A pass for some channels (``iter_frames``, ``iter_windows``, ``read_topic``) does not check
        the chunks it skipped (``chunks_skipped``); the pass made here checks every chunk.
        """
        if self._report is None:
            for _ in self._chunks({}, skip_unwanted=False):
                pass
        assert self._report is not None
        return self._report

    @property
    def channels(self) -> list[str]:
        """The raw ``/can/*`` topics (``can_msgs/msg/Frame``).

        Taken from the top-level Schema and Channel records (ours are all there) without reading a
        chunk; only a file with no Frame channel at top level gets a full pass that reads every chunk.
        """
        if not self._channels:
            report = ReadReport()
            for opcode, offset, _, content in self._top_level(report, {rec.SCHEMA, rec.CHANNEL}):
                if content is not None:
                    self._register(opcode, content, offset, report)
        if not any(self._is_frame(c.id) for c in self._channels.values()):
            self.report  # noqa: B018 - a pass registers the channels found inside chunks
        return [c.topic for c in self._channels.values() if self._is_frame(c.id)]

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Metadata records by name (without their checksum: see :attr:`metadata_status`)."""
        return {
            name: integrity.verified(name, values)[0]
            for name, values in self._records_of(rec.METADATA, rec.parse_metadata)
        }

    @property
    def metadata_records(self) -> dict[str, dict[str, str]]:
        """Metadata records by name as stored, checksum included (to copy them into another file)."""
        return dict(self._records_of(rec.METADATA, rec.parse_metadata))

    @property
    def metadata_status(self) -> dict[str, str]:
        """Each Metadata record's checksum status, by name (:mod:`daq.mcapio.integrity`).

        ``verified``, ``unverified`` (none: an older recording) or ``mismatch`` (a value changed after
        recording).
        """
        return {
            name: integrity.verified(name, values)[1]
            for name, values in self._records_of(rec.METADATA, rec.parse_metadata)
        }

    @property
    def attachments(self) -> dict[str, tuple[str, bytes]]:
        """Attachments by name: (media type, data)."""
        return {
            name: (media, data)
            for name, media, data in self._records_of(rec.ATTACHMENT, rec.parse_attachment)
        }

    def iter_frames(
        self, batch_frames: int = 65536, topics: Iterable[str] | None = None
    ) -> Iterator[FrameBatch]:
        """Raw frames in batches, merged in log time.

        Parameters
        ----------
        batch_frames : int, default 65536
            Frames per batch (the last may have fewer).
        topics : iterable of str, optional
            The ``/can/*`` topics to read (default: every one, merged).

        Yields
        ------
        FrameBatch
            The next batch of frames.
        """
        wanted = None if topics is None else set(topics)
        pending: list[dict[str, np.ndarray]] = []
        pending_rows = 0
        merge = _TimeMerge()
        regions = self._chunks({FRAME_TYPE: set(_FRAME_FIELDS)}, wanted)
        for columns, bound in itertools.chain(regions, [({}, None)]):  # the end releases every frame
            for part in columns.get(FRAME_TYPE, []):
                merge.add(part)
            released = merge.release(bound)
            if released is not None:
                pending.append(released)
                pending_rows += released["log_time"].size
            while pending_rows >= batch_frames:
                batch, pending = _frame_batch(pending, batch_frames)
                pending_rows -= batch_frames
                yield batch
        assert self._report is not None  # the pass is over
        self._report.frames_out_of_order = merge.dropped
        if pending_rows:
            yield _frame_batch(pending, pending_rows)[0]

    def iter_windows(self) -> Iterator[WindowBatch]:
        """The logger's windows, one batch per chunk that holds any.

        Yields
        ------
        WindowBatch
            The windows of the next chunk.

        Raises
        ------
        daq.mcapio.errors.RecordingError
            If the windows lack some of today's columns (a recording of an older lgp30-daq).
        """
        wanted_types = {type_name: None for type_name in DERIVED_TOPICS.values()}
        for columns, _ in self._chunks(wanted_types, set(DERIVED_TOPICS)):
            batch = _window_batch(columns, self._name)
            if batch is not None:
                yield batch

    def read_topic(self, topic: str) -> dict[str, np.ndarray]:
        """Every message of a topic as columns, in log time order.

        Parameters
        ----------
        topic : str
            The topic.

        Returns
        -------
        dict of str to numpy.ndarray
            One column per leaf path (strings as str), plus ``log_time`` [ns]; empty if the topic
            has no message.
        """
        parts: list[dict[str, np.ndarray]] = []
        for columns, _ in self._chunks(None, {topic}):
            for type_parts in columns.values():
                parts.extend(type_parts)
        if not parts:
            return {}
        table = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
        order = np.argsort(table["log_time"], kind="stable")
        return {key: value[order] for key, value in table.items()}

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> RecordingReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- walking the file -------------------------------------------------------------------

    def _read(self, offset: int, size: int) -> bytes:
        self._file.seek(offset)
        return self._file.read(size)

    def _read_summary(self) -> _Summary | None:
        """The chunk, metadata and attachment offsets of a valid summary, else None."""
        tail = rec.FOOTER_SIZE + len(rec.MAGIC)
        if self._size < len(rec.MAGIC) + tail:
            return None
        footer = self._read(self._size - tail, tail)
        opcode, length, start, _, crc = struct.unpack("<BQQQI", footer[: rec.FOOTER_SIZE])
        if footer[-8:] != rec.MAGIC or opcode != rec.FOOTER or length != 20:
            return None
        if start == 0 or not len(rec.MAGIC) < start <= self._size - tail:
            return None
        summary = self._read(start, self._size - tail - start)
        if crc and crc != zlib.crc32(footer[: rec.FOOTER_SIZE - 4], zlib.crc32(summary)):
            return None
        found = _Summary([], [], start)
        try:
            cursor = rec.Cursor(summary)
            while cursor.offset < len(summary):
                opcode, length = cursor.unpack("BQ")
                content = cursor.take(length)
                if opcode == rec.CHUNK_INDEX:
                    index = rec.parse_chunk_index(content)
                    found.chunk_index[index.offset] = index
                elif opcode in (rec.SCHEMA, rec.CHANNEL):
                    found.definitions.append((opcode, bytes(content)))
                elif opcode in (rec.METADATA_INDEX, rec.ATTACHMENT_INDEX):
                    offset = struct.unpack_from("<Q", content)[0]
                    kind = (
                        found.metadata_offsets if opcode == rec.METADATA_INDEX else found.attachment_offsets
                    )
                    kind.append(offset)
        except (rec.DamagedRecordError, struct.error):
            return None
        return found

    def _top_level(
        self, report: ReadReport, keep: set[int], skip: Callable[[int], bool] | None = None
    ) -> Iterator[tuple[int, int, int, memoryview | None]]:
        """(opcode, offset, length, content) of each top-level record.

        ``content`` is None (the bytes not read) if the opcode is not in ``keep``, or for a Chunk at
        an offset where ``skip(offset)`` is true.
        """
        end = self._summary.data_end if self._summary else self._size
        position = len(rec.MAGIC)
        resume = self._summary.record_offsets if self._summary else []
        while position < end:
            problem = None
            prefix = self._read(position, 9)
            if len(prefix) < 9 or end - position < 9:
                problem = "record header cut short"
            else:
                opcode, length = rec.RECORD_PREFIX.unpack(prefix)
                if length > end - position - 9:
                    problem = (
                        f"record (opcode 0x{opcode:02X}) of {length} bytes runs past the end of the data"
                    )
                elif length > self._max_record:
                    problem = f"record (opcode 0x{opcode:02X}) of {length} bytes exceeds the sane maximum"
            if problem is not None:
                later = [offset for offset in resume if offset > position]
                stop = later[0] if later else end
                report.lose(position, stop - position, problem)
                position = stop
                continue
            if opcode == rec.DATA_END:
                break
            wanted = opcode in keep and not (opcode == rec.CHUNK and skip is not None and skip(position))
            content = memoryview(self._read(position + 9, length)) if wanted else None
            yield opcode, position, length, content
            position += 9 + length
        if not self._summary:
            report.complete = False
            report.reason = report.reason or f"no valid summary: the file ends at byte {self._size}"

    def _records_of(self, opcode: int, parse) -> Iterator[tuple]:
        """Parsed records of one kind, located by the summary's index or by a walk."""
        if self._summary is not None:
            offsets = (
                self._summary.metadata_offsets if opcode == rec.METADATA else self._summary.attachment_offsets
            )
            for offset in offsets:
                prefix = self._read(offset, 9)
                if len(prefix) == 9:
                    kind, length = rec.RECORD_PREFIX.unpack(prefix)
                    if kind == opcode and length <= min(self._max_record, self._size - offset - 9):
                        try:
                            yield parse(memoryview(self._read(offset + 9, length)))
                        except rec.DamagedRecordError:
                            continue
            return
        for _, _, _, content in self._top_level(ReadReport(), {opcode}):
            if content is not None:
                try:
                    yield parse(content)
                except rec.DamagedRecordError:
                    continue

    def _chunks(
        self,
        types: dict[str, set[str] | None] | None,
        topics: set[str] | None = None,
        *,
        skip_unwanted: bool = True,
    ) -> Iterator[tuple[dict[str, list[dict[str, np.ndarray]]], int | None]]:
        """Decoded columns per chunk (or block of top-level messages), in time order.

        Yields (type -> column parts, bound): no message of a region still to come is earlier than
        ``bound`` [ns] (None: unknown, top-level messages are decoded in file order). ``types``
        maps a message type to the leaf paths wanted (None: all); None takes every type.
        ``topics`` restricts the channels. With ``skip_unwanted``, chunks that the summary says hold
        only known channels, none of them wanted, are not read (nor checked: their damage is not
        reported). Each pass replaces :attr:`report`.
        """
        report = ReadReport()
        regions = self._plan(report)
        verdicts: dict[tuple[frozenset[int], int], bool] = {}

        def unwanted(region: _Region) -> bool:
            if not region.indexed:
                return False
            held = frozenset(self._summary.chunk_index[region.offset].message_index_offsets)
            key = (held, self._registrations)
            if key not in verdicts:
                verdicts[key] = held <= self._channels.keys() and not any(
                    self._wanted(channel_id, types, topics) for channel_id in held
                )
            return verdicts[key]

        ordered = all(region.opcode == rec.CHUNK for region in regions)
        if skip_unwanted:
            kept = [region for region in regions if region.opcode == rec.MESSAGE or not unwanted(region)]
            report.chunks_skipped = len(regions) - len(kept)
            regions = kept
        placed: dict[int, int] = {}  # channel id -> file offset of the last region that held it
        for i, region in enumerate(regions):
            bound = regions[i + 1].start if ordered and i + 1 < len(regions) else None
            if region.opcode == rec.MESSAGE:
                records = np.frombuffer(self._read(region.offset, region.length), np.uint8)
            else:
                content = memoryview(self._read(region.offset + 9, region.length))
                records = self._decompress(content, region.offset, report)
                if records is None:
                    continue
                report.chunks_read += 1
            yield self._decode_region(records, region.offset, types, topics, report, placed), bound
        self._report = report

    def _plan(self, report: ReadReport) -> list[_Region]:
        """The regions of the data section to decode, in time order (registering the definitions).

        Chunks are ordered by the start time of their messages: the chunk's header, where the
        summary's index agrees with it, else the messages themselves. A file with top-level
        Message records keeps its file order.
        """
        regions: list[_Region] = []
        unchunked = False
        for opcode, offset, length, content in self._top_level(report, {rec.SCHEMA, rec.CHANNEL}):
            if opcode in (rec.SCHEMA, rec.CHANNEL):
                self._register(opcode, content, offset, report)
            elif opcode == rec.MESSAGE:
                unchunked = True
                last = regions[-1] if regions else None
                if (
                    last is not None
                    and last.opcode == rec.MESSAGE
                    and last.offset + last.length == offset
                    and last.length + 9 + length <= UNCHUNKED_BLOCK_BYTES
                ):
                    regions[-1] = _Region(rec.MESSAGE, last.offset, last.length + 9 + length)
                else:
                    regions.append(_Region(rec.MESSAGE, offset, 9 + length))
            elif opcode == rec.CHUNK and length >= 16:
                region = self._chunk_region(offset, length, report)
                if region is not None:
                    regions.append(region)
        if self._summary is not None:
            regions += self._missed_chunks({r.offset for r in regions}, report)
            for opcode, content in self._summary.definitions:  # what the summary says wins
                self._register(opcode, memoryview(content), self._summary.data_end, report)
        return regions if unchunked else sorted(regions, key=lambda r: (r.start, r.offset))

    def _missed_chunks(self, seen: set[int], report: ReadReport) -> list[_Region]:
        """Indexed chunks the walk did not find (a damaged length made it step over them)."""
        found = []
        for offset, index in self._summary.chunk_index.items() if self._summary else ():
            if offset in seen or index.length < 9 + 16:
                continue
            prefix = self._read(offset, 9)
            if len(prefix) == 9 and rec.RECORD_PREFIX.unpack(prefix) == (rec.CHUNK, index.length - 9):
                region = self._chunk_region(offset, index.length - 9, report)
                if region is not None:
                    found.append(region)
        return found

    def _chunk_region(self, offset: int, length: int, report: ReadReport) -> _Region | None:
        """The chunk at ``offset`` with its true start time; None if it is damaged (reported)."""
        start, end = struct.unpack("<QQ", self._read(offset + 9, 16))
        index = self._summary.chunk_index.get(offset) if self._summary else None
        if index is None or (index.start, index.end, index.length) == (start, end, 9 + length):
            return _Region(rec.CHUNK, offset, length, start, indexed=index is not None)
        # the index describes another chunk here (chunks moved) or the header lies: ask the messages
        records = self._decompress(memoryview(self._read(offset + 9, length)), offset, report)
        if records is None:
            return None
        times = [
            np.frombuffer(records, _log_time_dtype(run.stride), run.count, run.offset)["log_time"]
            for run in runs(records, self._max_record)
            if isinstance(run, Run) and run.opcode == rec.MESSAGE
        ]
        true_start = min((int(t.min()) for t in times if t.size), default=start)
        return _Region(rec.CHUNK, offset, length, true_start)

    def _decompress(self, content: memoryview, offset: int, report: ReadReport) -> np.ndarray | None:
        """The records region of a Chunk, or None (and the loss reported) if it is damaged."""
        try:
            chunk = rec.parse_chunk(content)
            if chunk.uncompressed_size > self._max_record:
                raise rec.DamagedRecordError(
                    f"uncompressed size {chunk.uncompressed_size} exceeds the maximum"
                )
            if chunk.compression == "zstd":
                declared = zstandard.frame_content_size(chunk.data)
                if declared not in (-1, chunk.uncompressed_size):
                    raise rec.DamagedRecordError(
                        f"zstd frame of {declared} bytes, chunk says {chunk.uncompressed_size}"
                    )
                data = self._dctx.decompress(chunk.data, max_output_size=chunk.uncompressed_size)
            elif chunk.compression == "":
                data = bytes(chunk.data)
            else:
                raise rec.DamagedRecordError(f"compression {chunk.compression!r} is not supported")
            if len(data) != chunk.uncompressed_size:
                raise rec.DamagedRecordError(
                    f"{len(data)} bytes decompressed, chunk says {chunk.uncompressed_size}"
                )
            if chunk.crc and zlib.crc32(data) != chunk.crc:
                raise rec.DamagedRecordError("CRC of the decompressed records does not match")
        except (rec.DamagedRecordError, zstandard.ZstdError) as exc:
            report.chunks_damaged += 1
            report.lose(offset, 9 + len(content), f"damaged chunk ({exc})")
            return None
        return np.frombuffer(data, np.uint8)

    def _register(self, opcode: int, content: memoryview, offset: int, report: ReadReport) -> None:
        self._registrations += 1
        try:
            if opcode == rec.SCHEMA:
                schema = rec.parse_schema(content)
                self._schemas[schema.id] = schema
            else:
                channel = rec.parse_channel(content)
                self._channels[channel.id] = channel
                self._leaves.pop(channel.id, None)
        except rec.DamagedRecordError as exc:
            report.lose(
                offset, 9 + len(content), f"damaged {'Schema' if opcode == rec.SCHEMA else 'Channel'} ({exc})"
            )

    def _channel_type(self, channel_id: int) -> str | None:
        channel = self._channels.get(channel_id)
        schema = self._schemas.get(channel.schema_id) if channel else None
        if schema is None or channel.message_encoding != "cdr" or schema.encoding != "ros2msg":
            return None
        return schema.name

    def _wanted(
        self, channel_id: int, types: dict[str, set[str] | None] | None, topics: set[str] | None
    ) -> bool:
        """Whether a pass for ``types`` and ``topics`` (see :meth:`_chunks`) decodes this channel."""
        type_name = self._channel_type(channel_id)
        channel = self._channels.get(channel_id)
        if type_name is None or channel is None or (types is None and topics is None):
            return False
        return (types is None or type_name in types) and (topics is None or channel.topic in topics)

    def _is_frame(self, channel_id: int) -> bool:
        return self._channel_type(channel_id) == FRAME_TYPE

    def _channel_leaves(self, channel_id: int) -> tuple[Leaf, ...] | None:
        """Flattened layout of a channel's messages; None if it has no usable ros2msg schema."""
        if channel_id not in self._leaves:
            type_name = self._channel_type(channel_id)
            leaves = None
            if type_name is not None:
                registry = MessageRegistry(msg.definition_text)
                try:
                    if type_name != FRAME_TYPE:  # the standard Frame layout, whatever text came with it
                        registry.register_schema_text(type_name, self._schemas_by_name(type_name))
                    leaves = registry.leaves(type_name)
                except (Lgp30Error, UnicodeDecodeError):
                    leaves = None
            self._leaves[channel_id] = leaves
        return self._leaves[channel_id]

    def _schemas_by_name(self, type_name: str) -> str:
        return next(s for s in self._schemas.values() if s.name == type_name).data.decode("utf-8")

    def _decode_region(
        self,
        records: np.ndarray,
        offset: int,
        types: dict[str, set[str] | None] | None,
        topics: set[str] | None,
        report: ReadReport,
        placed: dict[int, int],
    ) -> dict[str, list[dict[str, np.ndarray]]]:
        """Columns of the wanted messages of a region at ``offset``; ``placed`` (channel id -> the
        file offset of the last region decoded with it) finds regions out of time order."""
        out: dict[str, list[dict[str, np.ndarray]]] = {}
        misplaced = False
        for run in runs(records, self._max_record):
            if isinstance(run, Tail):
                report.lose(offset, records.size - run.offset, f"records region damaged ({run.why})")
                break
            if run.opcode in (rec.SCHEMA, rec.CHANNEL):
                for i in range(run.count):
                    start = run.offset + i * run.stride + 9
                    self._register(
                        run.opcode,
                        memoryview(records[start : run.offset + (i + 1) * run.stride]),
                        offset,
                        report,
                    )
                continue
            if run.opcode != rec.MESSAGE:
                continue
            misplaced |= placed.get(run.channel_id, -1) > offset
            placed[run.channel_id] = max(placed.get(run.channel_id, -1), offset)
            self._decode_run(records, run, types, topics, report, out)
        report.chunks_out_of_order += misplaced
        return out

    def _decode_run(
        self,
        records: np.ndarray,
        run: Run,
        types: dict[str, set[str] | None] | None,
        topics: set[str] | None,
        report: ReadReport,
        out: dict[str, list[dict[str, np.ndarray]]],
    ) -> None:
        if not self._wanted(run.channel_id, types, topics):
            return
        type_name = self._channel_type(run.channel_id)
        leaves = self._channel_leaves(run.channel_id)
        if leaves is None or run.stride < BODY_START:
            return
        wanted = (types or {}).get(type_name) or {leaf.path for leaf in leaves}
        columns, valid = decode_records(records, run.offset, run.count, run.stride, leaves, wanted)
        if not valid.all():
            columns = {key: value[valid] for key, value in columns.items()}
        if columns["log_time"].size:
            report.messages_read += columns["log_time"].size
            last = int(columns["log_time"].max())
            report.last_good_t_ns = max(last, report.last_good_t_ns or 0)
        out.setdefault(type_name, []).append(columns)


@functools.lru_cache(maxsize=256)
def _log_time_dtype(stride: int) -> np.dtype:
    """The log time of Message records ``stride`` bytes apart (after opcode, length, channel, sequence)."""
    return np.dtype({"names": ["log_time"], "formats": ["<u8"], "offsets": [15], "itemsize": stride})


class _TimeMerge:
    """Frame columns from regions decoded in time order, released merged in log time.

    Rows earlier than ``bound`` (no region still to come holds any) are released sorted; a row
    earlier than one already released (a region whose start time lied) is dropped and counted.
    """

    def __init__(self) -> None:
        self._parts: list[dict[str, np.ndarray]] = []
        self._last: int | None = None
        self.dropped = 0

    def add(self, part: dict[str, np.ndarray]) -> None:
        self._parts.append(part)

    def release(self, bound: int | None) -> dict[str, np.ndarray] | None:
        """The rows before ``bound`` [ns] (None: all), in log-time order; None if there are none."""
        if not self._parts:
            return None
        if len(self._parts) == 1:
            merged = self._parts[0]
        else:
            merged = {key: np.concatenate([p[key] for p in self._parts]) for key in self._parts[0]}
        t = merged["log_time"]
        if t.size > 1 and not bool(np.all(t[1:] >= t[:-1])):
            order = np.argsort(t, kind="stable")
            merged = {key: value[order] for key, value in merged.items()}
            t = merged["log_time"]
        cut = t.size if bound is None else int(np.searchsorted(t, bound, side="left"))
        out = {key: value[:cut] for key, value in merged.items()}
        rest = {key: value[cut:] for key, value in merged.items()}
        self._parts = [rest] if cut < t.size else []
        if self._last is not None and cut and int(out["log_time"][0]) < self._last:
            keep = out["log_time"] >= self._last
            self.dropped += int(keep.size - np.count_nonzero(keep))
            out = {key: value[keep] for key, value in out.items()}
        if not out["log_time"].size:
            return None
        self._last = int(out["log_time"][-1])
        return out


def _frame_batch(
    parts: list[dict[str, np.ndarray]], rows: int
) -> tuple[FrameBatch, list[dict[str, np.ndarray]]]:
    """The first ``rows`` frames of ``parts`` as a batch, and the parts left."""
    merged = {key: np.concatenate([p[key] for p in parts]) for key in ("log_time", *_FRAME_FIELDS)}
    batch = FrameBatch(
        t_ns=merged["log_time"][:rows],
        arbitration_id=merged["id"][:rows].astype(np.uint32),
        is_extended=merged["is_extended"][:rows].astype(bool),
        is_remote=merged["is_rtr"][:rows].astype(bool),
        is_error=merged["is_error"][:rows].astype(bool),
        dlc=merged["dlc"][:rows].astype(np.uint8),
        data=merged["data"][:rows].astype(np.uint8),
    )
    rest = {key: value[rows:] for key, value in merged.items()}
    return batch, ([rest] if rest["log_time"].size else [])


def _window_batch(columns: dict[str, list[dict[str, np.ndarray]]], name: str) -> WindowBatch | None:
    """Join the three derived channels of one chunk (of file ``name``) on their time into a
    :class:`WindowBatch`; a recording whose windows lack some of its columns (an older schema) is
    a :class:`RecordingError` naming them."""
    tables = []
    for type_name in DERIVED_TOPICS.values():
        parts = columns.get(type_name, [])
        if not parts:
            return None
        table = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
        order = np.argsort(table["log_time"], kind="stable")
        tables.append({key: value[order] for key, value in table.items()})
    common = tables[0]["log_time"]
    for table in tables[1:]:
        common = np.intersect1d(common, table["log_time"])
    values: dict[str, np.ndarray] = {"t_ns": common}
    for table in tables:
        rows = np.searchsorted(table["log_time"], common)
        for key, value in table.items():
            if key != "log_time" and not key.startswith("stamp."):
                values[key] = value[rows]
    missing = [column for column in WindowBatch.column_names() if column not in values]
    if missing:
        raise RecordingError(
            f"{name}: its windows lack {', '.join(missing)} (recorded by an older lgp30-daq); "
            f"lgp30 analyze {name} works them out again from its frames"
        )
    for column in ("verdict", "measured_verdict"):
        values[column] = np.array(
            [VERDICTS.index(v) if v in VERDICTS else VERDICTS.index("unknown") for v in values[column]],
            np.uint8,
        )
    for column in WindowBatch.column_names():
        if column.endswith(("_ok", "_valid")):
            values[column] = values[column].astype(bool)
    return WindowBatch(**{column: values[column] for column in WindowBatch.column_names()})
