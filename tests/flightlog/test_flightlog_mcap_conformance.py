"""The `mcap` library (the reference reader, used only here) reads our logs: closed or killed."""

from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import pytest
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Channel, DataEnd, Footer, Message
from mcap.stream_reader import StreamReader

from rrtapf_flight.flightlog import CHANNELS, FORMAT_VERSION, read_flight_log
from rrtapf_flight.flightlog.codec import decode

REPO = Path(__file__).resolve().parents[2]


def test_that_the_reference_reader_finds_header_metadata_schemas_and_channels(sample_log):
    path, _ = sample_log
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().library.startswith("foxglove-sdk-python")
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic: c for c in summary.channels.values() if c.message_encoding == "json"}
        assert set(topics) == {c.topic for c in CHANNELS}
        for spec in CHANNELS:
            channel = topics[spec.topic]
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "json"
            assert schema.encoding == "jsonschema"
            assert schema.name == spec.schema_name
            assert json.loads(schema.data)["type"] == "object"
        (meta,) = list(reader.iter_metadata())
        assert meta.name == "rrtapf"
        assert meta.metadata["format_version"] == str(FORMAT_VERSION)


def test_that_the_reference_reader_decodes_the_same_messages_as_ours(sample_log):
    path, _ = sample_log
    ours = read_flight_log(path)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        theirs: dict[str, list] = {}
        scene_count = 0
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding != "json":
                scene_count += 1  # the 3-D scene, in Foxglove's protobuf schemas
                continue
            theirs.setdefault(channel.topic, []).append((message.log_time, message.data))
    assert summary.statistics.message_count == scene_count + sum(len(v) for v in theirs.values())
    assert set(theirs) == {c.topic for c in CHANNELS}
    for topic, items in theirs.items():
        mine = ours.messages(topic)
        assert [t for t, _ in items] == [m["log_time_ns"] for m in mine]
        assert [decode(d) for _, d in items] == [  # ours gives a left-out field as None
            {k: v for k, v in m.items() if k != "log_time_ns" and v is not None} for m in mine
        ]


def test_that_the_statistics_count_every_message_per_channel(sample_log):
    path, expected = sample_log
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    by_topic = {c.topic: c.id for c in summary.channels.values()}
    counts = summary.statistics.channel_message_counts
    for topic, msgs in expected.items():
        assert counts[by_topic[topic]] == len(msgs), topic
    assert summary.statistics.message_start_time == 10
    assert summary.statistics.message_end_time == 2_000_000_003


def test_that_the_data_and_summary_crcs_validate(sample_log):
    path, _ = sample_log
    with open(path, "rb") as f:
        records = list(StreamReader(f, validate_crcs=True).records)
    assert isinstance(records[-1], Footer)
    data_end = next(r for r in records if isinstance(r, DataEnd))
    assert data_end.data_section_crc != 0
    footer = records[-1]
    raw = path.read_bytes()
    covered = raw[footer.summary_start : len(raw) - 8 - 4]
    assert zlib.crc32(covered) == footer.summary_crc


KILLED_WRITER = """
import sys
from rrtapf_flight.flightlog import FlightLogWriter
log = FlightLogWriter(sys.argv[1], run_info={"command": "fly"})
log.phase("navigate", t_ns=0)
k = 0
while True:
    k += 1
    log.pose(k * 1_000_000, "cf1", k * 0.001, 0.5, 0.3, 0.0, 0.0, 0.0, 0.0, k)
    if k == 2000:
        log.flush()
        print("ready", flush=True)
"""


def test_that_a_log_killed_mid_write_reads_with_ours_and_with_the_reference_reader(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITER, str(path)],
        stdout=subprocess.PIPE,
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    try:
        assert proc.stdout.readline().strip() == b"ready"
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL

    ours = read_flight_log(path)
    assert ours.truncated
    poses = ours.poses("cf1")
    # flush() hands over what is older than the 100 ms reorder window: 100 poses at 1 ms
    assert len(poses.t_ns) >= 2000 - 100
    assert poses.estimator_ts_ms.tolist() == list(range(1, len(poses.t_ns) + 1))

    theirs = []
    with open(path, "rb") as f:
        try:
            json_channels = set()
            for record in StreamReader(f).records:
                if isinstance(record, Channel) and record.message_encoding == "json":
                    json_channels.add(record.id)
                if isinstance(record, Message) and record.channel_id in json_channels:
                    theirs.append(record)  # the scene's /tf messages are counted apart
        except EndOfFile:
            pass  # the reference reader's way of saying "truncated"
    assert len(theirs) == 1 + len(poses.t_ns)  # the phase record, then the poses
    assert [m.log_time for m in theirs[1:]] == poses.t_ns.tolist()

    # what docs/flightlog.md says of the reference seeking reader: it takes the file's last
    # bytes for a footer and fails before any message (a killed log has none)
    with open(path, "rb") as f, pytest.raises((McapError, struct.error)):
        next(iter(make_reader(f).iter_messages()))


def test_that_the_reference_non_seeking_reader_yields_a_truncated_logs_messages(sample_log):
    path, _ = sample_log
    raw = path.read_bytes()
    cut = path.with_name("cut.mcap")
    cut.write_bytes(raw[: len(raw) // 2])
    ours = read_flight_log(cut)
    got = 0
    with open(cut, "rb") as f:
        try:
            for _, channel, _ in NonSeekingReader(f).iter_messages(log_time_order=False):
                got += channel.message_encoding == "json"
        except (EndOfFile, struct.error):
            pass  # the reference reader raises either, depending on where the cut falls
    assert ours.truncated
    assert got == sum(ours.message_count(c.topic) for c in CHANNELS)
