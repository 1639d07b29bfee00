"""Each injectable fault, and what unmodified cflib observes of it."""

from __future__ import annotations

import threading
import time

import pytest
from sim_helpers import start_log, stream_position, wait_until

from rrtapf_flight.sim import Latency, LighthouseLoss, LinkDrop, LowBattery, PacketLoss

pytestmark = pytest.mark.realtime


def test_that_packet_loss_drops_log_data_but_never_parameter_replies(make_server, connect):
    server = make_server(1, seed=3)
    scf = connect(server.uris[0])
    server.inject(0, PacketLoss(0.5))
    rec = start_log(scf, ["stateEstimate.x"], 10)
    for k in range(20):
        scf.cf.param.set_value("kalman.initialX", float(k))
    assert wait_until(lambda: scf.cf.param.get_value("kalman.initialX") == "19.0", 3.0)
    assert wait_until(lambda: len(rec.snapshot()) >= 60, 3.0)
    stamps = [t for t, _ in rec.snapshot()]
    expected = (stamps[-1] - stamps[0]) / 10 + 1
    assert 0.35 < len(stamps) / expected < 0.65
    stream_position(scf, (0.0, 0.0, 0.0), 1.0)
    received = server.stats()[0]["setpoints_received"]
    assert 10 < received < 40, "about half of 50 setpoints arrive"


def test_that_added_latency_shows_in_cflibs_ping_statistics(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    server.inject(0, Latency(0.1))
    seen: list[float] = []
    got = threading.Event()

    def on_latency(ms: float) -> None:
        seen.append(ms)
        if ms >= 200.0:
            got.set()

    scf.cf.link_statistics.latency_updated.add_callback(on_latency)
    assert got.wait(3.0), f"95th-percentile round trip stayed at {seen[-1:]} ms"


def test_that_a_dropped_link_silences_the_drone_and_its_watchdog_locks_it(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    rec = start_log(scf, ["stateEstimate.z"], 10)
    scf.cf.high_level_commander.takeoff(0.5, 1.0)
    assert wait_until(lambda: abs(server.ground_truth()[0].position_m[2] - 0.5) < 0.02, 3.0)
    stream_position(scf, (0.0, 0.0, 0.5), 0.3)
    server.inject(0, LinkDrop())
    time.sleep(0.1)
    count = len(rec.snapshot())
    stream_position(scf, (0.0, 0.0, 0.5), 0.5)
    assert len(rec.snapshot()) == count, "no log data once the link is down"
    assert wait_until(lambda: server.ground_truth()[0].locked, 2.5)
    assert server.ground_truth()[0].position_m[2] < 0.5


def test_that_a_timed_link_drop_ends_after_its_duration(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    rec = start_log(scf, ["stateEstimate.x"], 10)
    assert wait_until(lambda: len(rec.snapshot()) > 5, 1.0)
    server.inject(0, LinkDrop(at_s=server.time_s() + 0.2, duration_s=0.5))
    time.sleep(1.0)
    stamps = [t for t, _ in rec.snapshot()]
    assert max(b - a for a, b in zip(stamps, stamps[1:], strict=False)) >= 450
    assert wait_until(lambda: rec.snapshot()[-1][0] > stamps[-1], 1.0), "the link is back"


def test_that_lighthouse_loss_shows_in_the_status_variables_and_the_estimate_drifts(
    make_server, connect
):
    server = make_server(1, seed=1)
    scf = connect(server.uris[0])
    rec = start_log(
        scf,
        [
            "lighthouse.status",
            "lighthouse.bsActive",
            "lighthouse.bsReceive",
            "kalman.varPX",
            "stateEstimate.x",
        ],
        50,
    )
    assert wait_until(lambda: rec.latest().get("lighthouse.status") == 2, 1.0)
    assert rec.latest()["lighthouse.bsActive"] == 3
    server.inject(0, LighthouseLoss())
    assert wait_until(lambda: rec.latest()["lighthouse.status"] == 0, 1.0)
    first = rec.latest()["kalman.varPX"]
    time.sleep(1.0)
    latest = rec.latest()
    assert latest["lighthouse.bsActive"] == 0 and latest["lighthouse.bsReceive"] == 0
    assert latest["kalman.varPX"] > first + 0.01
    truth = server.ground_truth()[0]
    assert truth.estimate_m != pytest.approx(truth.position_m, abs=1e-4)


def test_that_low_battery_reads_as_low_power_in_the_power_management_log(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    rec = start_log(scf, ["pm.vbat", "pm.state", "pm.batteryLevel"], 20)
    assert wait_until(lambda: rec.latest().get("pm.state") == 0, 1.0)
    server.inject(0, LowBattery(3.1))
    assert wait_until(lambda: rec.latest()["pm.state"] == 3, 1.0)
    assert rec.latest()["pm.vbat"] == pytest.approx(3.1, abs=0.01)
    assert rec.latest()["pm.batteryLevel"] < 10


def test_that_a_physics_step_overdue_when_a_drop_is_injected_does_not_undo_it(make_server):
    """A loaded machine delays the simulator's loop: steps due before the moment of an
    immediate drop may still be to run. They must not bring the link back up (a flake in CI:
    five sends went through a drop that should have blocked them)."""
    sim = make_server()
    with sim._lock:  # hold the loop: the steps due meanwhile pile up, as under load
        time.sleep(0.05)
        overdue_s = sim._next_physics_s
        assert overdue_s < sim.time_s() - 0.02
        sim.inject(0, LinkDrop(duration_s=0.5))
        sim._physics(overdue_s)  # the first of the overdue steps, as the loop will run it
        assert not sim._endpoints[0].link_up


def test_that_a_push_shoves_a_hovering_drone_towards_its_neighbour_and_it_recovers(
    make_server, connect
):
    """Drone 0 hovers at x = 0 with drone 1 on the floor at x = 1.0: a 0.8 m/s push moves it
    towards x = 1 (centimetres: its velocity loop damps the shove in a fraction of a second;
    no teleport), and its position loop brings it back."""
    from rrtapf_flight.sim import Push

    server = make_server(2, starts=[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    scf = connect(server.uris[0])
    scf.cf.high_level_commander.takeoff(0.5, 1.0)
    assert wait_until(lambda: abs(server.ground_truth()[0].position_m[2] - 0.5) < 0.02, 3.0)
    server.inject(0, Push(0.8))
    t0 = server.time_s()
    xs = []
    while server.time_s() - t0 < 3.0:
        truth = server.ground_truth()[0]
        xs.append((truth.time_s - t0, truth.position_m[0], truth.position_m[1]))
        time.sleep(0.02)
    peak = max(x for _, x, _ in xs)
    assert 0.03 < peak < 0.5, peak
    assert max(abs(y) for *_, y in xs) < 0.02, "straight towards the neighbour"
    assert abs(xs[-1][1]) < 0.05, "back at its setpoint"
    assert any("pushed" in e for _, e in server.events(0))
    with pytest.raises(ValueError):
        Push(0.0)
