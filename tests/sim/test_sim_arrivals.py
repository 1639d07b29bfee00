"""When each setpoint reached the simulated drone: the kernel's receive time of its datagram,
on the simulator's clock, so that the period the drones see is measured without the
simulator's own wake-up delay in it."""

from __future__ import annotations

import contextlib
import sys
import time
from typing import Any

import pytest

from rrtapf_flight.link.connection import register_driver
from rrtapf_flight.link.uri import parse_uri
from rrtapf_flight.sim import SimDroneSpec, SimProcess

pytestmark = pytest.mark.realtime


def _send_spaced_setpoints(
    scf, server, count: int, busy: Any = contextlib.nullcontext
) -> list[tuple[float, float]]:
    """Full-state setpoints 50 ms apart; (before, after) each send on the simulator's clock
    (cflib's UDP driver sends in the calling thread: the datagram arrives during the call).
    Inside ``busy()`` for 20 ms from before each send."""
    offset_s = time.monotonic() - server.time_s()
    windows = []
    for _ in range(count):
        with busy():
            before = time.monotonic() - offset_s
            scf.cf.commander.send_full_state_setpoint(
                (0.0, 0.0, 0.3), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 0, 0, 0
            )
            windows.append((before, time.monotonic() - offset_s))
            time.sleep(0.02)
        time.sleep(0.03)
    return windows


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="kernel receive timestamps")
def test_that_each_setpoints_arrival_is_the_kernels_receive_time(make_server, connect):
    server = make_server(2)
    scf = connect(server.uris[0])
    assert server.setpoint_arrivals(0) == []
    # the simulator's thread cannot handle a packet until 20 ms after it arrived: the time
    # recorded is still the arrival
    windows = _send_spaced_setpoints(scf, server, 20, busy=lambda: server._lock)
    arrivals = server.setpoint_arrivals(0)
    assert len(arrivals) == 20
    slack_s = 0.5e-3  # the realtime-to-monotonic conversion, read once at the start
    for arrival, (before, after) in zip(arrivals, windows, strict=True):
        assert before - slack_s <= arrival <= after + slack_s, (arrival, before, after)
    assert server.setpoint_arrivals(1) == []  # only the drone that was sent to


def test_that_a_simulator_process_reports_the_arrivals_too(connect):
    with SimProcess([SimDroneSpec(start_m=(0.0, 0.0, 0.0))]) as server:
        scf = connect(server.uris[0])
        _send_spaced_setpoints(scf, server, 3)
        arrivals = server.setpoint_arrivals(0)
        assert len(arrivals) == 3 and arrivals == sorted(arrivals)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="kernel receive timestamps")
def test_that_the_simulators_share_of_each_radio_acknowledgement_is_measured(make_server, connect):
    """Over ``simradio://`` the client waits for each frame's ACK before its next packet; the
    simulator's thread sends it, so its wake-up delay is in the period the drones see. Held
    20 ms from before a send, the delays recorded include one of about 20 ms."""
    server = make_server(1)
    uri = server.uris[0].replace("udp://", "simradio://")
    register_driver(parse_uri(uri))
    scf = connect(uri)
    before = server.radio_ack_delays_s(0)
    _send_spaced_setpoints(scf, server, 1, busy=lambda: server._lock)
    delays = server.radio_ack_delays_s(0)
    held = [d for d in delays[len(before) :] if d >= 0.015]
    assert len(delays) > len(before) and held, delays[len(before) :]
