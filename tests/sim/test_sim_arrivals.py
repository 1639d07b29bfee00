"""When each setpoint reached the simulated drone: the kernel's receive time of its datagram,
on the simulator's clock, so that the period the drones see is measured without the
simulator's own wake-up delay in it."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator

import pytest
from sim_helpers import wait_until

from rrtapf_flight.link.connection import register_driver
from rrtapf_flight.link.uri import parse_uri
from rrtapf_flight.sim import SimDroneSpec, SimProcess

pytestmark = pytest.mark.realtime


@contextlib.contextmanager
def _simulator_held(server, hold_s: float) -> Iterator[None]:
    """The simulator's thread handles no packet for ``hold_s`` from entry: it takes the
    server's lock round every receive (checked: no packet counted meanwhile)."""
    with server._lock:
        counted = server.stats()[0]["packets_in"]
        end = time.monotonic() + hold_s
        yield
        time.sleep(max(0.0, end - time.monotonic()))
        assert server.stats()[0]["packets_in"] == counted, "the simulator was not held"


def _send_spaced_setpoints(
    scf, server, count: int, hold_s: float = 0.0
) -> list[tuple[float, float]]:
    """Full-state setpoints 50 ms apart; (before, after) each send on the simulator's clock
    (cflib's UDP driver sends in the calling thread: the datagram arrives during the call),
    the simulator held for ``hold_s`` from before each send."""
    offset_s = time.monotonic() - server.time_s()
    windows = []
    for _ in range(count):
        with _simulator_held(server, hold_s) if hold_s > 0.0 else contextlib.nullcontext():
            before = time.monotonic() - offset_s
            scf.cf.commander.send_full_state_setpoint(
                (0.0, 0.0, 0.3), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 0, 0, 0
            )
            windows.append((before, time.monotonic() - offset_s))
        time.sleep(0.05)
    return windows


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="kernel receive timestamps")
def test_that_each_setpoints_arrival_is_the_kernels_receive_time(make_server, connect):
    server = make_server(2)
    scf = connect(server.uris[0])
    assert server.setpoint_arrivals(0) == []
    # the simulator's thread cannot handle a packet until 20 ms after it arrived: the time
    # recorded is still the arrival
    windows = _send_spaced_setpoints(scf, server, 20, hold_s=0.02)
    arrivals = server.setpoint_arrivals(0)
    assert len(arrivals) == 20
    slack_s = 0.5e-3  # the wall-to-monotonic conversion, read from the tightest of 5 brackets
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
    """Over ``simradio://`` a client sends a link's next packet after the ACK of its last;
    the simulator's thread sends the ACK, so its wake-up delay is recorded: a frame that
    arrived while the simulator was held is acknowledged no earlier than the hold's end."""
    server = make_server(1)
    uri = server.uris[0].replace("udp://", "simradio://")
    register_driver(parse_uri(uri))
    scf = connect(uri)
    seen = len(server.radio_ack_delays_s(0))
    offset_s = time.monotonic() - server.time_s()
    with _simulator_held(server, 0.1):
        scf.cf.commander.send_full_state_setpoint(
            (0.0, 0.0, 0.3), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 0, 0, 0
        )
    released = time.monotonic() - offset_s
    assert wait_until(lambda: server.stats()[0]["setpoints_received"] == 1, timeout_s=5.0)
    held = [(a, d) for a, d in server.radio_ack_delays_s(0)[seen:] if a < released]
    assert held, server.radio_ack_delays_s(0)[seen:]
    assert all(a + d >= released - 1e-3 for a, d in held), (held, released)
