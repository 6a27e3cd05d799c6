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
    """One record: opcode, length and content."""
    return RECORD_PREFIX.pack(opcode, len(content)) + content


def built(*items: mr.McapRecord) -> bytes:
    """The bytes of ``items`` as the mcap library writes them."""
    builder = RecordBuilder()
    for item in items:
        item.write(builder)
    return builder.end()


def header(profile: str, library: str) -> bytes:
    return built(mr.Header(profile=profile, library=library))


def schema(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    return built(mr.Schema(id=schema_id, data=data, encoding=encoding, name=name))


def channel(channel_id: int, schema_id: int, topic: str, encoding: str, metadata: Mapping[str, str]) -> bytes:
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
    """``entries``: packed little-endian (log_time u64, offset u64) pairs (packed by numpy, not per pair)."""
    return record(MESSAGE_INDEX, struct.pack("<HI", channel_id, len(entries)) + entries)


def attachment(log_time: int, create_time: int, name: str, media_type: str, data: bytes) -> bytes:
    return built(
        mr.Attachment(create_time=create_time, log_time=log_time, name=name, media_type=media_type, data=data)
    )


def attachment_index(offset: int, length: int, log_time: int, name: str, media_type: str, size: int) -> bytes:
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
    return built(mr.Metadata(name=name, metadata=dict(values)))


def metadata_index(offset: int, length: int, name: str) -> bytes:
    return built(mr.MetadataIndex(offset=offset, length=length, name=name))


def data_end(crc: int = 0) -> bytes:
    return built(mr.DataEnd(data_section_crc=crc))


def summary_offset(opcode: int, start: int, length: int) -> bytes:
    return built(mr.SummaryOffset(group_opcode=opcode, group_start=start, group_length=length))


def footer(summary_start: int, summary_offset_start: int, summary: bytes) -> bytes:
    """The Footer; its CRC covers the summary section and the Footer up to the CRC field."""
    head = RECORD_PREFIX.pack(FOOTER, 20) + struct.pack("<QQ", summary_start, summary_offset_start)
    crc = zlib.crc32(head, zlib.crc32(summary))
    return built(
        mr.Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc)
    )


@dataclass
class ChunkIndex:
    """Where a chunk is and what it holds (the summary's index of the data section)."""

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
    """Counts of the whole file."""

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
    """Bounded little-endian reads from one record's content."""

    def __init__(self, data: bytes | memoryview, offset: int = 0) -> None:
        self.data = memoryview(data)
        self.offset = offset

    def take(self, size: int) -> memoryview:
        if size < 0 or self.offset + size > len(self.data):
            raise DamagedRecordError(
                f"field of {size} bytes at {self.offset} runs past the record ({len(self.data)})"
            )
        out = self.data[self.offset : self.offset + size]
        self.offset += size
        return out

    def unpack(self, fmt: str) -> tuple:
        spec = _struct(fmt)
        return spec.unpack(self.take(spec.size))

    def u(self, fmt: str) -> int:
        return self.unpack(fmt)[0]

    def string(self) -> str:
        try:
            return bytes(self.take(self.u("I"))).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DamagedRecordError(f"string is not UTF-8: {exc}") from None

    def string_map(self) -> dict[str, str]:
        inner = Cursor(self.take(self.u("I")))
        out = {}
        while inner.offset < len(inner.data):
            key = inner.string()
            out[key] = inner.string()
        return out


@dataclass(frozen=True)
class SchemaRecord:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class ChannelRecord:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


def parse_schema(content: memoryview) -> SchemaRecord:
    cur = Cursor(content)
    schema_id = cur.u("H")
    name, encoding = cur.string(), cur.string()
    return SchemaRecord(schema_id, name, encoding, bytes(cur.take(cur.u("I"))))


def parse_channel(content: memoryview) -> ChannelRecord:
    cur = Cursor(content)
    channel_id, schema_id = cur.unpack("HH")
    topic, encoding = cur.string(), cur.string()
    return ChannelRecord(channel_id, schema_id, topic, encoding, cur.string_map())


@dataclass(frozen=True)
class ChunkHeader:
    start: int
    end: int
    uncompressed_size: int
    crc: int
    compression: str
    data: memoryview


def parse_chunk(content: memoryview) -> ChunkHeader:
    cur = Cursor(content)
    start, end, size, crc = cur.unpack("QQQI")
    compression = cur.string()
    return ChunkHeader(start, end, size, crc, compression, cur.take(cur.u("Q")))


_INDEX_ENTRY = struct.Struct("<HQ")


def parse_chunk_index(content: memoryview) -> ChunkIndex:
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
    """(name, media type, data) of an Attachment; a CRC mismatch is damage."""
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
    cur = Cursor(content)
    name = cur.string()
    return name, cur.string_map()
