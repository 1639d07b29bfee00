"""MCAP records, byte by byte: the small subset a flight log needs (https://mcap.dev/spec).

Every record is ``opcode (uint8) | content length (uint64) | content``, little-endian. Strings
are ``uint32 length | UTF-8``; byte arrays in a Schema are ``uint32 length | bytes``; maps are
``uint32 byte length | key, value, ...``. A file is
``magic | Header | data records ... | DataEnd | summary ... | Footer | magic``.

We write the data section unchunked and uncompressed, so that every record is complete on disk
as soon as it is flushed and a killed writer leaves a file readable up to its last full record.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping

MAGIC = b"\x89MCAP0\r\n"

OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_STATISTICS = 0x0B
OP_METADATA = 0x0C
OP_METADATA_INDEX = 0x0D
OP_SUMMARY_OFFSET = 0x0E
OP_DATA_END = 0x0F

RECORD_PREFIX = struct.Struct("<BQ")
"""opcode, content length: the 9 bytes in front of every record."""
MESSAGE_PREFIX = struct.Struct("<BQHIQQ")
"""Record prefix plus a Message's fixed fields: channel_id, sequence, log_time, publish_time."""
MESSAGE_FIXED_LEN = 2 + 4 + 8 + 8
FOOTER_LEN = RECORD_PREFIX.size + 8 + 8 + 4

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")


def _string(text: str) -> bytes:
    data = text.encode("utf-8")
    return _U32.pack(len(data)) + data


def _string_map(items: Mapping[str, str]) -> bytes:
    body = b"".join(_string(k) + _string(v) for k, v in items.items())
    return _U32.pack(len(body)) + body


def record(opcode: int, content: bytes) -> bytes:
    """One complete record: prefix plus content."""
    return RECORD_PREFIX.pack(opcode, len(content)) + content


def header(profile: str, library: str) -> bytes:
    return record(OP_HEADER, _string(profile) + _string(library))


def schema(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    content = _U16.pack(schema_id) + _string(name) + _string(encoding) + _U32.pack(len(data))
    return record(OP_SCHEMA, content + data)


def channel(
    channel_id: int, schema_id: int, topic: str, message_encoding: str, metadata: Mapping[str, str]
) -> bytes:
    content = (
        _U16.pack(channel_id)
        + _U16.pack(schema_id)
        + _string(topic)
        + _string(message_encoding)
        + _string_map(metadata)
    )
    return record(OP_CHANNEL, content)


def message(channel_id: int, sequence: int, log_time_ns: int, data: bytes) -> bytes:
    """A Message record; publish_time is set to log_time."""
    prefix = MESSAGE_PREFIX.pack(
        OP_MESSAGE, MESSAGE_FIXED_LEN + len(data), channel_id, sequence, log_time_ns, log_time_ns
    )
    return prefix + data


def metadata(name: str, items: Mapping[str, str]) -> bytes:
    return record(OP_METADATA, _string(name) + _string_map(items))


def metadata_index(offset: int, length: int, name: str) -> bytes:
    return record(OP_METADATA_INDEX, _U64.pack(offset) + _U64.pack(length) + _string(name))


def data_end(data_section_crc: int) -> bytes:
    return record(OP_DATA_END, _U32.pack(data_section_crc))


def statistics(
    *,
    message_count: int,
    schema_count: int,
    channel_count: int,
    metadata_count: int,
    message_start_time_ns: int,
    message_end_time_ns: int,
    channel_message_counts: Mapping[int, int],
) -> bytes:
    counts = b"".join(struct.pack("<HQ", cid, n) for cid, n in channel_message_counts.items())
    content = struct.pack(
        "<QHIIIIQQ",
        message_count,
        schema_count,
        channel_count,
        0,  # attachment_count
        metadata_count,
        0,  # chunk_count
        message_start_time_ns,
        message_end_time_ns,
    )
    return record(OP_STATISTICS, content + _U32.pack(len(counts)) + counts)


def summary_offset(group_opcode: int, group_start: int, group_length: int) -> bytes:
    return record(OP_SUMMARY_OFFSET, struct.pack("<BQQ", group_opcode, group_start, group_length))


def footer_fields(summary_start: int, summary_offset_start: int) -> bytes:
    """The Footer up to (not including) its summary_crc, which covers these bytes too."""
    return RECORD_PREFIX.pack(OP_FOOTER, 8 + 8 + 4) + struct.pack(
        "<QQ", summary_start, summary_offset_start
    )


class RecordError(ValueError):
    """A record's content is shorter than its fields (a corrupt file)."""


def read_string(buf: bytes | memoryview, pos: int, end: int) -> tuple[str, int]:
    """Decode a length-prefixed string at ``pos``; returns (text, position after it)."""
    if pos + 4 > end:
        raise RecordError("string length runs past the record")
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    if pos + n > end:
        raise RecordError("string runs past the record")
    try:
        return bytes(buf[pos : pos + n]).decode("utf-8"), pos + n
    except UnicodeDecodeError as exc:
        raise RecordError("string is not UTF-8") from exc


def read_string_map(buf: bytes | memoryview, pos: int, end: int) -> tuple[dict[str, str], int]:
    if pos + 4 > end:
        raise RecordError("map length runs past the record")
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    map_end = pos + n
    if map_end > end:
        raise RecordError("map runs past the record")
    items: dict[str, str] = {}
    while pos < map_end:
        key, pos = read_string(buf, pos, map_end)
        value, pos = read_string(buf, pos, map_end)
        items[key] = value
    return items, map_end


def parse_channel(
    buf: bytes | memoryview, pos: int, end: int
) -> tuple[int, int, str, str, dict[str, str]]:
    """(id, schema_id, topic, message_encoding, metadata) of a Channel record's content."""
    if pos + 4 > end:
        raise RecordError("channel record too short")
    channel_id, schema_id = struct.unpack_from("<HH", buf, pos)
    topic, pos = read_string(buf, pos + 4, end)
    encoding, pos = read_string(buf, pos, end)
    meta, _ = read_string_map(buf, pos, end)
    return channel_id, schema_id, topic, encoding, meta


def parse_metadata(buf: bytes | memoryview, pos: int, end: int) -> tuple[str, dict[str, str]]:
    name, pos = read_string(buf, pos, end)
    items, _ = read_string_map(buf, pos, end)
    return name, items
