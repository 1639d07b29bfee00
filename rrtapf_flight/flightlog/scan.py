"""One pass over a flight log's bytes: check the header, index every message.

The scan walks the records from the start and never needs the summary, so a file whose writer
was killed is indexed up to its last complete record (``truncated``). Message data is not
decoded here; :class:`~rrtapf_flight.flightlog.reader.FlightLog` decodes per channel on demand.
"""

from __future__ import annotations

import struct
import zlib
from array import array
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import channels as ch
from rrtapf_flight.flightlog import records as rec
from rrtapf_flight.flightlog.codec import decode

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")


class MessageIndex:
    """Where each message of one channel lies: data start, data end, log time."""

    __slots__ = ("starts", "ends", "times")

    def __init__(self) -> None:
        self.starts = array("Q")
        self.ends = array("Q")
        self.times = array("Q")


@dataclass
class Scan:
    format_version: int
    run_info: dict[str, Any]
    library: str
    truncated: bool
    topics: dict[str, int]
    """topic -> channel id, for the JSON channels declared in the file."""
    index: dict[int, MessageIndex]


def scan(path: Path, data: bytes) -> Scan:
    """Index ``data`` (the bytes of ``path``); raises FlightLogError or rec.RecordError."""
    size = len(data)
    if size == 0:
        raise FlightLogError(f"{path}: empty file, not a flight log")
    if not data.startswith(rec.MAGIC):
        if rec.MAGIC.startswith(data):
            raise FlightLogError(f"{path}: flight log truncated inside its header")
        raise FlightLogError(f"{path}: not an MCAP file, so not a flight log")
    library = _read_header(path, data)
    pos, format_version, run_info = _read_preamble(path, data, library)

    topics: dict[str, int] = {}
    index: dict[int, MessageIndex] = {}
    other_channels: set[int] = set()
    truncated = True
    data_end_at: int | None = None
    data_end_crc = 0
    prefix = rec.RECORD_PREFIX
    op_message = rec.OP_MESSAGE
    message_fixed = rec.MESSAGE_FIXED_LEN
    while pos + prefix.size <= size:
        opcode, length = prefix.unpack_from(data, pos)
        body = pos + prefix.size
        end = body + length
        if end > size:
            break
        if opcode == rec.OP_FOOTER:
            truncated = _check_trailing_magic(path, data, end)
            _check_summary_crc(path, data, body, length)
            break
        if data_end_at is not None:
            pass  # summary section: nothing in it that the data section did not hold
        elif opcode == op_message:
            if length < message_fixed:
                raise FlightLogError(f"{path}: corrupt message record at byte {pos}")
            (channel_id,) = _U16.unpack_from(data, body)
            (t_ns,) = _U64.unpack_from(data, body + 6)
            idx = index.get(channel_id)
            if idx is None:
                if channel_id in other_channels:
                    pos = end
                    continue  # the 3-D scene (protobuf): not read here
                raise FlightLogError(
                    f"{path}: corrupt record at byte {pos}: message on undeclared channel "
                    f"{channel_id}"
                )
            idx.starts.append(body + message_fixed)
            idx.ends.append(end)
            idx.times.append(t_ns)
        elif opcode == rec.OP_CHANNEL:
            channel_id, _, topic, encoding, _ = rec.parse_channel(data, body, end)
            if encoding == ch.MESSAGE_ENCODING:
                topics[topic] = channel_id
                index[channel_id] = MessageIndex()
            else:
                other_channels.add(channel_id)
        elif opcode == rec.OP_DATA_END:
            if length < 4:
                raise FlightLogError(f"{path}: corrupt DataEnd record at byte {pos}")
            data_end_at = pos
            (data_end_crc,) = _U32.unpack_from(data, body)
        pos = end
    footer_at = size - len(rec.MAGIC) - rec.RECORD_PREFIX.size - 20
    if (
        truncated
        and footer_at > 0
        and data.endswith(rec.MAGIC)
        and data[footer_at] == (rec.OP_FOOTER)
    ):  # a whole file whose records do not lead to its Footer: damage
        _check_summary_crc(path, data, footer_at + rec.RECORD_PREFIX.size, 20)
        raise FlightLogError(f"{path}: corrupt flight log: a record's length runs past the Footer")
    if not truncated and data_end_at is not None and data_end_crc != 0:
        if zlib.crc32(memoryview(data)[:data_end_at]) != data_end_crc:
            raise FlightLogError(f"{path}: corrupt flight log: data section CRC mismatch")
    return Scan(
        format_version=format_version,
        run_info=run_info,
        library=library,
        truncated=truncated,
        topics=topics,
        index=index,
    )


def _read_header(path: Path, data: bytes) -> str:
    pos = len(rec.MAGIC)
    if pos + rec.RECORD_PREFIX.size > len(data):
        raise FlightLogError(f"{path}: flight log truncated inside its header")
    opcode, length = rec.RECORD_PREFIX.unpack_from(data, pos)
    if opcode != rec.OP_HEADER:
        raise FlightLogError(f"{path}: not a valid MCAP file (no Header record)")
    body = pos + rec.RECORD_PREFIX.size
    if body + length > len(data):
        raise FlightLogError(f"{path}: flight log truncated inside its header")
    _, after = rec.read_string(data, body, body + length)
    library, _ = rec.read_string(data, after, body + length)
    return library


def _read_preamble(path: Path, data: bytes, library: str) -> tuple[int, int, dict[str, Any]]:
    """The ``rrtapf`` Metadata record right after the Header: (end, format_version, run_info)."""
    (header_len,) = _U64.unpack_from(data, len(rec.MAGIC) + 1)
    pos = len(rec.MAGIC) + rec.RECORD_PREFIX.size + header_len
    not_ours = f"{path}: an MCAP file but not an rrtapf flight log (library {library!r})"
    if pos + rec.RECORD_PREFIX.size > len(data):
        if library.startswith(ch.WRITER_LIBRARIES):
            raise FlightLogError(f"{path}: flight log truncated inside its header")
        raise FlightLogError(not_ours)
    opcode, length = rec.RECORD_PREFIX.unpack_from(data, pos)
    body = pos + rec.RECORD_PREFIX.size
    if opcode != rec.OP_METADATA:
        raise FlightLogError(not_ours)
    if body + length > len(data):
        raise FlightLogError(f"{path}: flight log truncated inside its header")
    name, items = rec.parse_metadata(data, body, body + length)
    if name != ch.METADATA_NAME:
        raise FlightLogError(not_ours)
    try:
        version = int(items["format_version"])
        run_info = decode(items["run_info"].encode("utf-8"))
    except (KeyError, ValueError) as exc:
        raise FlightLogError(f"{path}: corrupt rrtapf metadata record: {exc}") from exc
    if version > ch.FORMAT_VERSION:
        raise FlightLogError(
            f"{path}: flight log format version {version} is newer than this program reads "
            f"(up to {ch.FORMAT_VERSION}); upgrade rrtapf-flight"
        )
    if version < 1:
        raise FlightLogError(f"{path}: corrupt rrtapf metadata record: format_version {version}")
    return body + length, version, run_info


def _check_summary_crc(path: Path, data: bytes, footer_body: int, length: int) -> None:
    """The Footer's summary CRC covers the summary section up to the Footer's own CRC field."""
    if length < 20:
        raise FlightLogError(f"{path}: corrupt Footer record at byte {footer_body - 9}")
    (summary_start,) = _U64.unpack_from(data, footer_body)
    (summary_crc,) = _U32.unpack_from(data, footer_body + 16)
    if summary_start == 0 or summary_crc == 0:
        return  # no summary, or a writer that did not compute the CRC
    if (
        summary_start > footer_body
        or zlib.crc32(memoryview(data)[summary_start : footer_body + 16]) != summary_crc
    ):
        raise FlightLogError(f"{path}: corrupt flight log: summary section CRC mismatch")


def _check_trailing_magic(path: Path, data: bytes, footer_end: int) -> bool:
    """True (truncated) if the file stops inside the trailing magic; error if it is wrong."""
    rest = data[footer_end:]
    if rest == rec.MAGIC:
        return False
    if len(rest) < len(rec.MAGIC) and rec.MAGIC.startswith(rest):
        return True
    raise FlightLogError(f"{path}: corrupt flight log: bad bytes after the Footer")
