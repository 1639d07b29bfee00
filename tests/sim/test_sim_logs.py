"""Log blocks: periods, timestamps, packed types, and the firmware's error codes."""

from __future__ import annotations

import struct
import threading

import pytest
from cflib.crtp.crtpstack import CRTPPacket
from sim_helpers import start_log, wait_until

from rrtapf_flight.sim.logblocks import E2BIG, EEXIST, ENOENT, ENOEXEC, ENOMEM
from rrtapf_flight.sim.toc import LOG_VARS

pytestmark = pytest.mark.realtime

VAR_ID = {(v.group, v.name): k for k, v in enumerate(LOG_VARS)}


def test_that_log_blocks_arrive_at_the_requested_period_with_increasing_timestamps(
    make_server, connect
):
    server = make_server(1)
    scf = connect(server.uris[0])
    recorders = {
        period: start_log(scf, ["stateEstimate.x", "pm.vbat"], period) for period in (10, 50, 1000)
    }
    assert wait_until(lambda: len(recorders[1000].snapshot()) >= 3, 5.0)
    for period, rec in recorders.items():
        stamps = [t for t, _ in rec.snapshot()]
        assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
        intervals = len(stamps) - 1
        mean_ms = (stamps[-1] - stamps[0]) / intervals
        assert mean_ms == pytest.approx(period, rel=0.03)
    fast = recorders[10].snapshot()
    assert len(fast) >= 0.97 * (fast[-1][0] - fast[0][0]) / 10


def test_that_packed_types_carry_the_same_pose(make_server, connect):
    server = make_server(1, starts=[(1.234, -0.5, 0.0)])
    scf = connect(server.uris[0])
    rec = start_log(
        scf,
        [
            "stateEstimate.x",
            "stateEstimateZ.x",
            "stateEstimateZ.y",
            "supervisor.info",
            "pm.state",
            "kalman.varPX",
        ],
        10,
        types={"stateEstimate.x": "FP16"},
    )
    assert wait_until(lambda: len(rec.snapshot()) >= 5, 3.0)
    sample = rec.latest()
    assert sample["stateEstimate.x"] == pytest.approx(1.234, abs=0.01)
    assert sample["stateEstimateZ.x"] == pytest.approx(1234, abs=10)
    assert sample["stateEstimateZ.y"] == pytest.approx(-500, abs=10)
    assert sample["supervisor.info"] == 0x020E
    assert sample["pm.state"] == 0


def _control(scf, payload: bytes) -> bytes:
    """Send one raw log control request and return the drone's reply payload."""
    got: list[bytes] = []
    done = threading.Event()

    def on_packet(pk) -> None:
        if pk.channel == 1 and pk.data[0] == payload[0] and not done.is_set():
            got.append(bytes(pk.data))
            done.set()

    scf.cf.add_port_callback(5, on_packet)
    try:
        pk = CRTPPacket()
        pk.set_header(5, 1)
        pk.data = payload
        scf.cf.send_packet(pk)
        assert done.wait(2.0)
    finally:
        scf.cf.remove_port_callback(5, on_packet)
    return got[0]


def _op(name: str, code: int = 7) -> bytes:
    return struct.pack("<BH", code | code << 4, VAR_ID[tuple(name.split("."))])


def test_that_bad_log_block_requests_get_the_firmware_errors(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    x = _op("stateEstimate.x")
    assert _control(scf, bytes((6, 200)) + x) == bytes((6, 200, 0))
    assert _control(scf, bytes((6, 200)) + x) == bytes((6, 200, EEXIST))
    assert _control(scf, bytes((7, 201)) + x) == bytes((7, 201, ENOENT))
    assert _control(scf, bytes((7, 200)) + struct.pack("<BH", 0x77, 9999)) == bytes(
        (7, 200, ENOENT)
    )
    assert _control(scf, bytes((7, 200)) + x * 5) == bytes((7, 200, 0))
    assert _control(scf, bytes((7, 200)) + x) == bytes((7, 200, E2BIG))
    assert _control(scf, bytes((3, 202, 10))) == bytes((3, 202, ENOENT))
    assert _control(scf, bytes((4, 202))) == bytes((4, 202, ENOENT))
    assert _control(scf, bytes((2, 202))) == bytes((2, 202, ENOENT))
    assert _control(scf, bytes((0x42, 200))) == bytes((0x42, 200, ENOEXEC))
    for block in range(210, 225):
        assert _control(scf, bytes((6, block)) + x) == bytes((6, block, 0))
    assert _control(scf, bytes((6, 230)) + x) == bytes((6, 230, ENOMEM))
    assert _control(scf, bytes((5,)))[0] == 5
    assert _control(scf, bytes((3, 200, 10))) == bytes((3, 200, ENOENT))
