"""Truncated, foreign, newer and corrupt files: a partial log or a one-line FlightLogError."""

from __future__ import annotations

import io
import struct
from pathlib import Path

import pytest
from mcap.writer import Writer

from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import (
    CHANNELS,
    FORMAT_VERSION,
    FlightLogWriter,
    parse_flight_log,
    read_flight_log,
)
from rrtapf_flight.flightlog import records as rec

CURRENT = str(FORMAT_VERSION)
NEWER = str(FORMAT_VERSION + 1)


def _small_log(path: Path) -> bytes:
    with FlightLogWriter(path, run_info={"command": "fly"}) as log:
        log.phase("navigate", t_ns=1)
        for k in range(3):
            log.pose(10 + k, "cf1", 0.1 * k, 0.2, 0.3, 0, 0, 0, 0, k)
            log.setpoint(10 + k, "cf1", (0.1 * k, 0.2, 0.3), 0.0, tick=k)
        log.event(20, "interrupt", None, "Ctrl-C", "land_all")
    return path.read_bytes()


def _record_ends(raw: bytes) -> tuple[int, list[tuple[str, int]]]:
    """(end of the rrtapf metadata record, [(topic, end offset) of every message])."""
    full = parse_flight_log(raw)
    ends = []
    for topic, channel_id in full._topics.items():  # the channels that carry messages
        ends += [(topic, end) for end in full._index[channel_id].ends]
    pos = len(rec.MAGIC)
    for _ in range(2):  # Header, then the rrtapf Metadata record
        (length,) = struct.unpack_from("<Q", raw, pos + 1)
        pos += 9 + length
    return pos, ends


def test_that_a_log_cut_at_any_byte_reads_its_complete_records_or_fails_cleanly(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    preamble_end, ends = _record_ends(raw)
    topics = [c.topic for c in CHANNELS]
    for cut in range(len(raw) + 1):
        data = raw[:cut]
        if cut < preamble_end:
            with pytest.raises(FlightLogError, match=r"^cut\.mcap: "):
                parse_flight_log(data, "cut.mcap")
            continue
        log = parse_flight_log(data, "cut.mcap")
        assert log.truncated == (cut < len(raw)), cut
        for topic in topics:
            want = sum(1 for t, end in ends if t == topic and end <= cut)
            assert len(log.messages(topic)) == want, (cut, topic)


def test_that_a_truncated_log_keeps_its_run_info_and_version(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    log = parse_flight_log(raw[: len(raw) - 100])
    assert log.truncated
    assert log.run_info == {"command": "fly"}
    assert log.format_version == FORMAT_VERSION
    assert log.outcome() is None


def _written_by_mcap_library(metadata: dict[str, str] | None) -> bytes:
    out = io.BytesIO()
    writer = Writer(out)
    writer.start(profile="", library="someone-else")
    if metadata is not None:
        writer.add_metadata("rrtapf", metadata)
    schema_id = writer.register_schema("s", "jsonschema", b"{}")
    channel_id = writer.register_channel("/x", "json", schema_id)
    writer.add_message(channel_id, log_time=1, data=b"{}", publish_time=1)
    writer.finish()
    return out.getvalue()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty file"),
        (b"hello, this is a text file\n", "not an MCAP file"),
        (rec.MAGIC[:5], "truncated inside its header"),
        (rec.MAGIC + b"\x05" + bytes(8), "no Header record"),
        (_written_by_mcap_library(None), "not an rrtapf flight log"),
        (_written_by_mcap_library({"format_version": "x", "run_info": "{}"}), "corrupt rrtapf"),
        (_written_by_mcap_library({"format_version": NEWER, "run_info": "{}"}), "newer"),
    ],
    ids=["empty", "text", "partial-magic", "no-header", "foreign-mcap", "bad-version", "newer"],
)
def test_that_a_file_that_is_not_a_readable_flight_log_is_one_line_naming_it(data, message):
    with pytest.raises(FlightLogError, match=message) as info:
        parse_flight_log(data, "bad.mcap")
    text = str(info.value)
    assert text.startswith("bad.mcap: ")
    assert "\n" not in text


def test_that_a_newer_format_version_names_both_versions(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    newer = raw.replace(
        b"format_version\x01\x00\x00\x00" + CURRENT.encode(),
        b"format_version\x01\x00\x00\x00" + NEWER.encode(),
    )
    assert newer != raw
    path = tmp_path / "newer.mcap"
    path.write_bytes(newer)
    with pytest.raises(
        FlightLogError, match=rf"newer.mcap: .*version {NEWER} is newer.*up to {CURRENT}"
    ):
        read_flight_log(path)


def test_that_a_missing_file_or_a_directory_is_a_flight_log_error(tmp_path):
    with pytest.raises(FlightLogError, match="cannot read"):
        read_flight_log(tmp_path / "nope.mcap")
    with pytest.raises(FlightLogError, match="not a regular file"):
        read_flight_log(tmp_path)


def test_that_a_device_or_a_pipe_is_refused_without_reading_it(tmp_path):
    import os

    with pytest.raises(FlightLogError, match="not a regular file"):
        read_flight_log("/dev/zero")  # read_bytes() would never return
    fifo = tmp_path / "fifo.mcap"
    os.mkfifo(fifo)  # open() would block until a writer came
    with pytest.raises(FlightLogError, match="not a regular file"):
        read_flight_log(fifo)


def test_that_a_flipped_byte_in_a_closed_log_is_a_crc_error(tmp_path):
    raw = bytearray(_small_log(tmp_path / "small.mcap"))
    at = raw.index(b'"x_m":0.1') + 6
    raw[at] = ord("7")
    with pytest.raises(FlightLogError, match="CRC mismatch"):
        parse_flight_log(bytes(raw), "flipped.mcap")


def test_that_corrupt_json_in_a_truncated_log_is_a_flight_log_error_on_reading(tmp_path):
    raw = bytearray(_small_log(tmp_path / "small.mcap"))
    at = raw.index(b'"x_m":0.1')
    raw[at] = ord("?")
    log = parse_flight_log(bytes(raw[: len(raw) - 10]), "bad.mcap")
    with pytest.raises(FlightLogError, match=r"bad.mcap: corrupt message at byte \d+ on"):
        log.messages("/rrtapf/pose")


def test_that_garbage_after_the_footer_is_a_flight_log_error(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    with pytest.raises(FlightLogError, match="after the Footer"):
        parse_flight_log(raw[:-8] + b"NOTMAGIC", "tail.mcap")


def _header_end(raw: bytes) -> int:
    (length,) = struct.unpack_from("<Q", raw, len(rec.MAGIC) + 1)
    return len(rec.MAGIC) + 9 + length


@pytest.mark.parametrize("extra", [0, 4, 9, 12])
def test_that_our_log_cut_right_after_its_header_is_truncated_not_foreign(tmp_path, extra):
    raw = _small_log(tmp_path / "small.mcap")
    with pytest.raises(FlightLogError, match="truncated inside its header"):
        parse_flight_log(raw[: _header_end(raw) + extra], "cut.mcap")


def test_that_a_foreign_mcap_cut_right_after_its_header_is_foreign_not_truncated():
    raw = _written_by_mcap_library(None)
    with pytest.raises(FlightLogError, match="not an rrtapf flight log .*someone-else"):
        parse_flight_log(raw[: _header_end(raw)], "foreign.mcap")


@pytest.mark.parametrize(("version", "ok"), [("0", False), ("1", True), (CURRENT, True)])
def test_that_format_versions_below_one_are_corrupt_and_older_ones_read(tmp_path, version, ok):
    raw = _small_log(tmp_path / "small.mcap")
    assert len(version) == len(CURRENT)  # the records' lengths stay right
    changed = raw.replace(
        b"format_version\x01\x00\x00\x00" + CURRENT.encode(),
        b"format_version\x01\x00\x00\x00" + version.encode(),
    )
    changed = changed[:-60]  # cut inside the summary: no data CRC to disagree
    if ok:
        assert parse_flight_log(changed, "v.mcap").format_version == int(version)
    else:
        with pytest.raises(
            FlightLogError,
            match=rf"corrupt rrtapf metadata record: "
            rf"format_version {version}",
        ):
            parse_flight_log(changed, "v.mcap")


def test_that_a_data_end_without_a_crc_is_not_checked(tmp_path):
    """MCAP: a DataEnd CRC of 0 means "not computed"; a reader must not compare it."""
    raw = bytearray(_small_log(tmp_path / "small.mcap"))
    at = raw.rindex(bytes([rec.OP_DATA_END]) + struct.pack("<Q", 4))
    raw[at + 9 : at + 13] = bytes(4)
    log = parse_flight_log(bytes(raw), "nocrc.mcap")
    assert not log.truncated and len(log.messages("/rrtapf/pose")) == 3


def test_that_short_garbage_after_the_footer_is_an_error_not_a_cut_magic(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    with pytest.raises(FlightLogError, match="after the Footer"):
        parse_flight_log(raw[:-8] + b"xx", "tail.mcap")
    assert parse_flight_log(raw[:-3], "cut.mcap").truncated  # a cut magic is a cut


def test_that_a_message_record_too_short_for_its_fields_is_corrupt_even_at_the_end(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    _, ends = _record_ends(raw)
    last = max(end for _, end in ends)
    for length in (0, rec.MESSAGE_FIXED_LEN - 1):
        data = raw[:last] + struct.pack("<BQ", rec.OP_MESSAGE, length) + bytes(length)
        with pytest.raises(FlightLogError, match="corrupt message record"):
            parse_flight_log(data, "short.mcap")


def test_that_a_message_with_an_empty_payload_is_indexed(tmp_path):
    """MCAP allows empty message data: the scan indexes it (reading it is the reader's
    business), it does not call the record corrupt."""
    raw = _small_log(tmp_path / "small.mcap")
    _, ends = _record_ends(raw)
    last = max(end for _, end in ends)
    full = parse_flight_log(raw)
    channel = full._topics["/rrtapf/pose"]
    fields = struct.pack("<HIQQ", channel, 99, 30, 30)
    data = raw[:last] + struct.pack("<BQ", rec.OP_MESSAGE, len(fields)) + fields
    log = parse_flight_log(data, "empty.mcap")
    index = log._index[channel]
    assert len(index.starts) == 4 and index.starts[-1] == index.ends[-1]


def test_that_a_flipped_byte_anywhere_in_the_summary_section_is_detected(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    (summary_start,) = struct.unpack_from("<Q", raw, len(raw) - 8 - 4 - 8 - 8)  # Footer
    crc_field = len(raw) - 8 - 4
    assert 0 < summary_start < crc_field
    for at in range(summary_start, crc_field, 7):
        damaged = bytearray(raw)
        damaged[at] ^= 0x10
        with pytest.raises(FlightLogError):
            parse_flight_log(bytes(damaged), "damaged.mcap")
    damaged = bytearray(raw)
    damaged[summary_start + 20] ^= 0x01
    with pytest.raises(FlightLogError, match="summary section CRC mismatch"):
        parse_flight_log(bytes(damaged), "damaged.mcap")


def _footer_at(raw: bytes) -> int:
    return len(raw) - len(rec.MAGIC) - 9 - 20  # opcode, length, three fields


def test_that_a_footer_saying_no_crc_or_no_summary_reads(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    footer = _footer_at(raw)
    assert raw[footer] == rec.OP_FOOTER
    no_crc = bytearray(raw)
    no_crc[footer + 9 + 16 : footer + 9 + 20] = bytes(4)  # 0: the writer did not compute it
    assert not parse_flight_log(bytes(no_crc), "no_crc.mcap").truncated
    no_summary = bytearray(raw)
    no_summary[footer + 9 : footer + 9 + 8] = bytes(8)  # summary start 0: "no summary"
    assert not parse_flight_log(bytes(no_summary), "no_summary.mcap").truncated


def test_that_a_footer_too_short_for_its_fields_is_named_with_its_offset(tmp_path):
    raw = _small_log(tmp_path / "small.mcap")
    footer = _footer_at(raw)
    body = raw[footer + 9 : footer + 9 + 20]
    short = raw[:footer] + bytes([rec.OP_FOOTER]) + (19).to_bytes(8, "little") + body[:19]
    with pytest.raises(FlightLogError, match=f"corrupt Footer record at byte {footer}$"):
        parse_flight_log(short + rec.MAGIC, "short.mcap")
