"""MCAP records other than Message: serialisation and bounded parsing (MCAP specification v0).

Every record is ``opcode u8, length u64, content``. Strings are ``u32`` length + UTF-8, byte arrays
``u32`` or ``u64`` length + bytes, maps ``u32`` byte length + entries. The records are built by the
mcap library's ``mcap.records`` (MessageIndex excepted: its entries come packed from numpy). Parsing
is ours and never trusts a length: one that runs past the record raises :class:`DamagedRecordError`.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache

from mcap import records as mr
from mcap.data_stream import RecordBuilder

MAGIC = b"\x89MCAP0\r\n"
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(1, 9)
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = range(9, 16)
#: bytes of the Footer record (opcode, length, two u64 offsets, u32 crc)
FOOTER_SIZE = 1 + 8 + 20
RECORD_PREFIX = struct.Struct("<BQ")


class DamagedRecordError(Exception):
    """A record whose content contradicts its own lengths (internal to the reader)."""


def record(opcode: int, content: bytes) -> bytes:
    """One record: opcode, length and content.

    Parameters
    ----------
    opcode : int
        The record's opcode.
    content : bytes
        Its content.

    Returns
    -------
    bytes
        The record.
    """
    return RECORD_PREFIX.pack(opcode, len(content)) + content


def built(*items: mr.McapRecord) -> bytes:
    """The bytes of records as the mcap library writes them.

    Parameters
    ----------
    *items : mcap.records.McapRecord
        The records, in order.

    Returns
    -------
    bytes
        Their bytes, one after the other.
    """
    builder = RecordBuilder()
    for item in items:
        item.write(builder)
    return builder.end()


def header(profile: str, library: str) -> bytes:
    """The Header record.

    Parameters
    ----------
    profile : str
        The MCAP profile (``ros2``).
    library : str
        The writing library and its version.

    Returns
    -------
    bytes
        The record.
    """
    return built(mr.Header(profile=profile, library=library))


def schema(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    """A Schema record.

    Parameters
    ----------
    schema_id : int
        Its id (from 1).
    name : str
        The message type (``can_msgs/msg/Frame``).
    encoding : str
        Schema encoding (``ros2msg``).
    data : bytes
        The schema text.

    Returns
    -------
    bytes
        The record.
    """
    return built(mr.Schema(id=schema_id, data=data, encoding=encoding, name=name))


def channel(channel_id: int, schema_id: int, topic: str, encoding: str, metadata: Mapping[str, str]) -> bytes:
    """A Channel record.

    Parameters
    ----------
    channel_id : int
        Its id.
    schema_id : int
        Schema of its messages (0: none).
    topic : str
        The topic (``/can/vcan0``).
    encoding : str
        Message encoding (``cdr``).
    metadata : mapping of str to str
        The channel's metadata.

    Returns
    -------
    bytes
        The record.
    """
    return built(
        mr.Channel(
            id=channel_id,
            topic=topic,
            message_encoding=encoding,
            metadata=dict(metadata),
            schema_id=schema_id,
        )
    )


def chunk(start: int, end: int, uncompressed: int, crc: int, compression: str, data: bytes) -> bytes:
    """A Chunk record.

    Parameters
    ----------
    start : int
        Log time of its earliest message [ns].
    end : int
        Log time of its latest message [ns].
    uncompressed : int
        Size of the records uncompressed [bytes].
    crc : int
        CRC-32 of the uncompressed records (0: none).
    compression : str
        ``zstd``, ``lz4`` or empty (none).
    data : bytes
        The records, compressed.

    Returns
    -------
    bytes
        The record.
    """
    return built(
        mr.Chunk(
            compression=compression,
            data=data,
            message_end_time=end,
            message_start_time=start,
            uncompressed_crc=crc,
            uncompressed_size=uncompressed,
        )
    )


def message_index(channel_id: int, entries: bytes) -> bytes:
    """A MessageIndex record.

    Parameters
    ----------
    channel_id : int
        The channel indexed.
    entries : bytes
        Packed little-endian (log_time u64, offset u64) pairs (packed by numpy, not per pair).

    Returns
    -------
    bytes
        The record.
    """
    return record(MESSAGE_INDEX, struct.pack("<HI", channel_id, len(entries)) + entries)


def attachment(log_time: int, create_time: int, name: str, media_type: str, data: bytes) -> bytes:
    """An Attachment record.

    Parameters
    ----------
    log_time : int
        Its log time [ns].
    create_time : int
        When the attached file was made [ns].
    name : str
        Its name.
    media_type : str
        Its media type (``text/plain``).
    data : bytes
        The attached bytes.

    Returns
    -------
    bytes
        The record.
    """
    return built(
        mr.Attachment(create_time=create_time, log_time=log_time, name=name, media_type=media_type, data=data)
    )


def attachment_index(offset: int, length: int, log_time: int, name: str, media_type: str, size: int) -> bytes:
    """An AttachmentIndex record (create time 0).

    Parameters
    ----------
    offset : int
        Where the Attachment record starts in the file [bytes].
    length : int
        Length of the Attachment record [bytes].
    log_time : int
        Its log time [ns].
    name : str
        Its name.
    media_type : str
        Its media type.
    size : int
        Size of the attached data [bytes].

    Returns
    -------
    bytes
        The record.
    """
    return built(
        mr.AttachmentIndex(
            offset=offset,
            length=length,
            log_time=log_time,
            create_time=0,
            data_size=size,
            name=name,
            media_type=media_type,
        )
    )


def metadata(name: str, values: Mapping[str, str]) -> bytes:
    """A Metadata record.

    Parameters
    ----------
    name : str
        Its name.
    values : mapping of str to str
        Its keys and values.

    Returns
    -------
    bytes
        The record.
    """
    return built(mr.Metadata(name=name, metadata=dict(values)))


def metadata_index(offset: int, length: int, name: str) -> bytes:
    """A MetadataIndex record.

    Parameters
    ----------
    offset : int
        Where the Metadata record starts in the file [bytes].
    length : int
        Length of the Metadata record [bytes].
    name : str
        Its name.

    Returns
    -------
    bytes
        The record.
    """
    return built(mr.MetadataIndex(offset=offset, length=length, name=name))


def data_end(crc: int = 0) -> bytes:
    """The DataEnd record.

    Parameters
    ----------
    crc : int, default 0
        CRC-32 of the data section (0: none).

    Returns
    -------
    bytes
        The record.
    """
    return built(mr.DataEnd(data_section_crc=crc))


def summary_offset(opcode: int, start: int, length: int) -> bytes:
    """A SummaryOffset record: where the summary's group of one opcode lies.

    Parameters
    ----------
    opcode : int
        Opcode of the group's records.
    start : int
        Where the group starts in the file [bytes].
    length : int
        Length of the group [bytes].

    Returns
    -------
    bytes
        The record.
    """
    return built(mr.SummaryOffset(group_opcode=opcode, group_start=start, group_length=length))


def footer(summary_start: int, summary_offset_start: int, summary: bytes) -> bytes:
    """The Footer; its CRC covers the summary section and the Footer up to the CRC field.

    Parameters
    ----------
    summary_start : int
        Where the summary section starts in the file [bytes].
    summary_offset_start : int
        Where its SummaryOffset records start [bytes].
    summary : bytes
        The summary section, for the CRC.

    Returns
    -------
    bytes
        The record.
    """
    head = RECORD_PREFIX.pack(FOOTER, 20) + struct.pack("<QQ", summary_start, summary_offset_start)
    crc = zlib.crc32(head, zlib.crc32(summary))
    return built(
        mr.Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc)
    )


@dataclass
class ChunkIndex:
    """Where a chunk is and what it holds (the summary's index of the data section).

    Parameters
    ----------
    start : int
        Log time of the chunk's earliest message [ns].
    end : int
        Log time of its latest message [ns].
    offset : int
        Where the Chunk record starts in the file [bytes].
    length : int
        Length of the Chunk record [bytes].
    message_index_offsets : dict of int to int
        Channel id -> where its MessageIndex record of the chunk starts [bytes].
    message_index_length : int
        Length of the chunk's MessageIndex records together [bytes].
    compression : str
        ``zstd``, ``lz4`` or empty (none).
    compressed_size : int
        Size of the chunk's records compressed [bytes].
    uncompressed_size : int
        Size of the chunk's records uncompressed [bytes].
    """

    start: int
    end: int
    offset: int
    length: int
    message_index_offsets: dict[int, int]
    message_index_length: int
    compression: str
    compressed_size: int
    uncompressed_size: int

    def to_record(self) -> bytes:
        """The ChunkIndex record.

        Returns
        -------
        bytes
            The record.
        """
        return built(
            mr.ChunkIndex(
                chunk_length=self.length,
                chunk_start_offset=self.offset,
                compression=self.compression,
                compressed_size=self.compressed_size,
                message_end_time=self.end,
                message_index_length=self.message_index_length,
                message_index_offsets=self.message_index_offsets,
                message_start_time=self.start,
                uncompressed_size=self.uncompressed_size,
            )
        )


@dataclass
class Statistics:
    """Counts of the whole file.

    Parameters
    ----------
    message_count, schema_count, channel_count, attachment_count, metadata_count, chunk_count : int
        Records of each kind.
    start : int
        Log time of the earliest message [ns].
    end : int
        Log time of the latest message [ns].
    channel_message_counts : dict of int to int
        Channel id -> messages on it.
    """

    message_count: int = 0
    schema_count: int = 0
    channel_count: int = 0
    attachment_count: int = 0
    metadata_count: int = 0
    chunk_count: int = 0
    start: int = 0
    end: int = 0
    channel_message_counts: dict[int, int] = field(default_factory=dict)

    def to_record(self) -> bytes:
        """The Statistics record.

        Returns
        -------
        bytes
            The record.
        """
        return built(
            mr.Statistics(
                attachment_count=self.attachment_count,
                channel_count=self.channel_count,
                channel_message_counts=self.channel_message_counts,
                chunk_count=self.chunk_count,
                message_count=self.message_count,
                message_end_time=self.end,
                message_start_time=self.start,
                metadata_count=self.metadata_count,
                schema_count=self.schema_count,
            )
        )


@cache
def _struct(fmt: str) -> struct.Struct:
    """The little-endian layout ``fmt``, compiled once."""
    return struct.Struct("<" + fmt)


class Cursor:
    """Bounded little-endian reads from one record's content.

    Parameters
    ----------
    data : bytes or memoryview
        The content.
    offset : int, default 0
        Where reading starts [bytes].
    """

    def __init__(self, data: bytes | memoryview, offset: int = 0) -> None:
        self.data = memoryview(data)
        self.offset = offset

    def take(self, size: int) -> memoryview:
        """The next bytes.

        Parameters
        ----------
        size : int
            How many [bytes].

        Returns
        -------
        memoryview
            The bytes (a view, not a copy).

        Raises
        ------
        DamagedRecordError
            If they run past the content.
        """
        if size < 0 or self.offset + size > len(self.data):
            raise DamagedRecordError(
                f"field of {size} bytes at {self.offset} runs past the record ({len(self.data)})"
            )
        out = self.data[self.offset : self.offset + size]
        self.offset += size
        return out

    def unpack(self, fmt: str) -> tuple:
        """The next values of a :mod:`struct` format, little-endian.

        Parameters
        ----------
        fmt : str
            The format, without byte order (``QQ``).

        Returns
        -------
        tuple
            The values.
        """
        spec = _struct(fmt)
        return spec.unpack(self.take(spec.size))

    def u(self, fmt: str) -> int:
        """The next unsigned integer.

        Parameters
        ----------
        fmt : str
            Its :mod:`struct` format (``I``, ``Q``).

        Returns
        -------
        int
            The value.
        """
        return self.unpack(fmt)[0]

    def string(self) -> str:
        """The next string: ``u32`` length + UTF-8.

        Returns
        -------
        str
            The string.

        Raises
        ------
        DamagedRecordError
            If it is not UTF-8 or runs past the content.
        """
        try:
            return bytes(self.take(self.u("I"))).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DamagedRecordError(f"string is not UTF-8: {exc}") from None

    def string_map(self) -> dict[str, str]:
        """The next map of strings: ``u32`` byte length + key, value entries.

        Returns
        -------
        dict of str to str
            The map.
        """
        inner = Cursor(self.take(self.u("I")))
        out = {}
        while inner.offset < len(inner.data):
            key = inner.string()
            out[key] = inner.string()
        return out


@dataclass(frozen=True)
class SchemaRecord:
    """A parsed Schema record.

    Parameters
    ----------
    id : int
        Its id.
    name : str
        The message type.
    encoding : str
        Schema encoding (``ros2msg``).
    data : bytes
        The schema text.
    """

    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class ChannelRecord:
    """A parsed Channel record.

    Parameters
    ----------
    id : int
        Its id.
    schema_id : int
        Schema of its messages (0: none).
    topic : str
        The topic.
    message_encoding : str
        Message encoding (``cdr``).
    metadata : dict of str to str
        The channel's metadata.
    """

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


def parse_schema(content: memoryview) -> SchemaRecord:
    """Parse a Schema record.

    Parameters
    ----------
    content : memoryview
        The record's content (after opcode and length).

    Returns
    -------
    SchemaRecord
        The schema.

    Raises
    ------
    DamagedRecordError
        If a length runs past the record.
    """
    cur = Cursor(content)
    schema_id = cur.u("H")
    name, encoding = cur.string(), cur.string()
    return SchemaRecord(schema_id, name, encoding, bytes(cur.take(cur.u("I"))))


def parse_channel(content: memoryview) -> ChannelRecord:
    """Parse a Channel record.

    Parameters
    ----------
    content : memoryview
        The record's content (after opcode and length).

    Returns
    -------
    ChannelRecord
        The channel.

    Raises
    ------
    DamagedRecordError
        If a length runs past the record.
    """
    cur = Cursor(content)
    channel_id, schema_id = cur.unpack("HH")
    topic, encoding = cur.string(), cur.string()
    return ChannelRecord(channel_id, schema_id, topic, encoding, cur.string_map())


@dataclass(frozen=True)
class ChunkHeader:
    """A parsed Chunk record, its records still compressed.

    Parameters
    ----------
    start : int
        Log time of its earliest message [ns].
    end : int
        Log time of its latest message [ns].
    uncompressed_size : int
        Size of the records uncompressed [bytes].
    crc : int
        CRC-32 of the uncompressed records (0: none).
    compression : str
        ``zstd``, ``lz4`` or empty (none).
    data : memoryview
        The records, compressed (a view of the content).
    """

    start: int
    end: int
    uncompressed_size: int
    crc: int
    compression: str
    data: memoryview


def parse_chunk(content: memoryview) -> ChunkHeader:
    """Parse a Chunk record (its records are not decompressed).

    Parameters
    ----------
    content : memoryview
        The record's content (after opcode and length).

    Returns
    -------
    ChunkHeader
        The chunk.

    Raises
    ------
    DamagedRecordError
        If a length runs past the record.
    """
    cur = Cursor(content)
    start, end, size, crc = cur.unpack("QQQI")
    compression = cur.string()
    return ChunkHeader(start, end, size, crc, compression, cur.take(cur.u("Q")))


_INDEX_ENTRY = struct.Struct("<HQ")


def parse_chunk_index(content: memoryview) -> ChunkIndex:
    """Parse a ChunkIndex record.

    Parameters
    ----------
    content : memoryview
        The record's content (after opcode and length).

    Returns
    -------
    ChunkIndex
        The index entry.

    Raises
    ------
    DamagedRecordError
        If a length runs past the record, or the message index map is not whole (channel, offset) pairs.
    """
    cur = Cursor(content)
    start, end, offset, length = cur.unpack("QQQQ")
    entries = cur.take(cur.u("I"))
    if len(entries) % _INDEX_ENTRY.size:
        raise DamagedRecordError(
            f"chunk index: message index map of {len(entries)} bytes is not whole (channel, offset) pairs"
        )
    offsets = dict(_INDEX_ENTRY.iter_unpack(entries))
    index_length = cur.u("Q")
    compression = cur.string()
    compressed, uncompressed = cur.unpack("QQ")
    return ChunkIndex(
        start, end, offset, length, offsets, index_length, compression, compressed, uncompressed
    )


def parse_attachment(content: memoryview) -> tuple[str, str, bytes]:
    """(name, media type, data) of an Attachment; a CRC mismatch is damage.

    Parameters
    ----------
    content : memoryview
        The record's content (after opcode and length).

    Returns
    -------
    name : str
        The attachment's name.
    media_type : str
        Its media type.
    data : bytes
        The attached bytes.

    Raises
    ------
    DamagedRecordError
        If a length runs past the record, or its CRC (when not 0) does not match.
    """
    cur = Cursor(content)
    cur.unpack("QQ")
    name, media_type = cur.string(), cur.string()
    data = bytes(cur.take(cur.u("Q")))
    end = cur.offset
    crc = cur.u("I")
    if crc and crc != zlib.crc32(content[:end]):
        raise DamagedRecordError(f"attachment {name!r}: CRC mismatch")
    return name, media_type, data


def parse_metadata(content: memoryview) -> tuple[str, dict[str, str]]:
    """Parse a Metadata record.

    Parameters
    ----------
    content : memoryview
        The record's content (after opcode and length).

    Returns
    -------
    name : str
        The record's name.
    values : dict of str to str
        Its keys and values.

    Raises
    ------
    DamagedRecordError
        If a length runs past the record.
    """
    cur = Cursor(content)
    name = cur.string()
    return name, cur.string_map()
