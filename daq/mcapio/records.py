"""MCAP records other than Message: serialisation and bounded parsing (MCAP specification v0).

Every record is ``opcode u8, length u64, content``. Strings are ``u32`` length + UTF-8, byte arrays
``u32`` or ``u64`` length + bytes, maps ``u32`` byte length + entries. Parsing never trusts a length:
one that runs past the record raises :class:`DamagedRecordError`.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache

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


def string(value: str) -> bytes:
    encoded = value.encode("utf-8")
    return struct.pack("<I", len(encoded)) + encoded


def string_map(values: Mapping[str, str]) -> bytes:
    body = b"".join(string(k) + string(v) for k, v in values.items())
    return struct.pack("<I", len(body)) + body


def header(profile: str, library: str) -> bytes:
    return record(HEADER, string(profile) + string(library))


def schema(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    return record(SCHEMA, struct.pack("<H", schema_id) + string(name) + string(encoding) + _u32_bytes(data))


def channel(channel_id: int, schema_id: int, topic: str, encoding: str, metadata: Mapping[str, str]) -> bytes:
    content = struct.pack("<HH", channel_id, schema_id) + string(topic) + string(encoding)
    return record(CHANNEL, content + string_map(metadata))


def chunk(start: int, end: int, uncompressed: int, crc: int, compression: str, data: bytes) -> bytes:
    head = struct.pack("<QQQI", start, end, uncompressed, crc) + string(compression)
    return record(CHUNK, head + struct.pack("<Q", len(data)) + data)


def message_index(channel_id: int, entries: bytes) -> bytes:
    """``entries``: packed little-endian (log_time u64, offset u64) pairs."""
    return record(MESSAGE_INDEX, struct.pack("<HI", channel_id, len(entries)) + entries)


def attachment(log_time: int, create_time: int, name: str, media_type: str, data: bytes) -> bytes:
    content = struct.pack("<QQ", log_time, create_time) + string(name) + string(media_type)
    content += struct.pack("<Q", len(data)) + data
    return record(ATTACHMENT, content + struct.pack("<I", zlib.crc32(content)))


def metadata(name: str, values: Mapping[str, str]) -> bytes:
    return record(METADATA, string(name) + string_map(values))


def data_end(crc: int = 0) -> bytes:
    return record(DATA_END, struct.pack("<I", crc))


def summary_offset(opcode: int, start: int, length: int) -> bytes:
    return record(SUMMARY_OFFSET, struct.pack("<BQQ", opcode, start, length))


def footer(summary_start: int, summary_offset_start: int, summary: bytes) -> bytes:
    """The Footer; its CRC covers the summary section and the Footer up to the CRC field."""
    head = RECORD_PREFIX.pack(FOOTER, 20) + struct.pack("<QQ", summary_start, summary_offset_start)
    return head + struct.pack("<I", zlib.crc32(head, zlib.crc32(summary)))


def _u32_bytes(data: bytes) -> bytes:
    return struct.pack("<I", len(data)) + data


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
        offsets = b"".join(struct.pack("<HQ", k, v) for k, v in self.message_index_offsets.items())
        content = struct.pack("<QQQQ", self.start, self.end, self.offset, self.length)
        content += struct.pack("<I", len(offsets)) + offsets + struct.pack("<Q", self.message_index_length)
        content += string(self.compression) + struct.pack("<QQ", self.compressed_size, self.uncompressed_size)
        return record(CHUNK_INDEX, content)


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
        counts = b"".join(struct.pack("<HQ", k, v) for k, v in self.channel_message_counts.items())
        content = struct.pack(
            "<QHIIIIQQ",
            self.message_count,
            self.schema_count,
            self.channel_count,
            self.attachment_count,
            self.metadata_count,
            self.chunk_count,
            self.start,
            self.end,
        )
        return record(STATISTICS, content + struct.pack("<I", len(counts)) + counts)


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
