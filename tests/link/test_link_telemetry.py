"""Telemetry: the 100 Hz pose block and the status block, read by callback; link statistics and
link loss."""

from __future__ import annotations

import statistics
import threading
from collections.abc import Iterator

import pytest
from link_helpers import open_link, wait_until

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link import CrazyflieLink, PoseSample
from rrtapf_flight.sim import LinkDrop, SimDroneSpec, SimServer

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("link-telemetry")]


@pytest.fixture(scope="module")
def sim() -> Iterator[SimServer]:
    # drone 2 and 3 each get their own link drop (a cleared drop lingers for one physics tick)
    drones = [SimDroneSpec(start_m=(0.4 + 0.4 * i, 0.6, 0.5), battery_v=4.05) for i in range(4)]
    with SimServer(drones=drones) as server:
        yield server


@pytest.fixture(scope="module")
def link(sim: SimServer, toc_cache: str) -> Iterator[CrazyflieLink]:
    link = open_link("cf0", sim.uris[0], toc_cache)
    yield link
    link.close()


def test_that_poses_arrive_every_10_ms_of_firmware_time_without_gaps(link: CrazyflieLink) -> None:
    seen: list[PoseSample] = []
    link.add_pose_listener(seen.append)

    assert wait_until(lambda: len(seen) >= 150, timeout_s=10.0)
    link.remove_pose_listener(seen.append)

    stamps = [s.timestamp_ms for s in seen[:150]]
    steps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
    assert all(step > 0 for step in steps)
    assert statistics.median(steps) == 10
    expected = (stamps[-1] - stamps[0]) // 10 + 1
    assert len(stamps) >= 0.95 * expected  # nothing lost on loopback
    receive_times = [s.t_receive_s for s in seen[:150]]
    assert receive_times == sorted(receive_times)


def test_that_the_latest_pose_matches_the_ground_truth_within_noise(
    link: CrazyflieLink,
    sim: SimServer,
) -> None:
    pose = link.wait_for_pose(2.0, after_s=link.now())
    truth = sim.ground_truth()[0]

    for measured, true in zip(pose.position_m, truth.position_m, strict=True):
        assert measured == pytest.approx(true, abs=0.02)
    assert truth.position_m[0] == pytest.approx(0.4, abs=0.01)  # and it is drone 0, not another
    for speed in pose.velocity_mps:
        assert abs(speed) < 0.1


def test_that_the_status_block_reports_battery_lighthouse_and_supervisor(
    link: CrazyflieLink,
) -> None:
    status = link.wait_for_status(2.0, after_s=link.now())

    assert status.battery_v == pytest.approx(4.05, abs=0.1)
    assert status.pm_state == 0
    assert status.lighthouse_status == 2
    assert status.lighthouse_bs_receive and status.lighthouse_bs_active
    assert status.can_fly is True and status.is_flying is False
    assert status.is_locked is False and status.is_crashed is False
    assert status.yaw_rad == pytest.approx(0.0, abs=0.05)


def test_that_a_failing_listener_is_counted_and_does_not_stop_the_others(
    link: CrazyflieLink,
) -> None:
    def broken(_sample: PoseSample) -> None:
        raise RuntimeError("listener bug")

    seen: list[PoseSample] = []
    link.add_pose_listener(broken)
    link.add_pose_listener(seen.append)

    assert wait_until(lambda: len(seen) >= 10, timeout_s=5.0)
    link.remove_pose_listener(broken)
    link.remove_pose_listener(seen.append)
    assert link.stats().listener_errors >= 10
    assert link.latest_pose() is not None and link.latest_pose().t_receive_s >= seen[0].t_receive_s


def test_that_link_statistics_count_packets_and_measure_the_ping(link: CrazyflieLink) -> None:
    assert wait_until(lambda: link.stats().latency_p95_ms is not None, timeout_s=3.0)

    stats = link.stats()
    assert stats.packets_received > stats.pose_samples > 0
    assert stats.status_samples > 0
    assert stats.last_packet_age_s is not None
    assert stats.link_quality_pct is None  # UDP has no radio ACK statistics


def test_that_telemetry_cannot_be_started_twice(link: CrazyflieLink) -> None:
    with pytest.raises(LinkError, match=r"UAV cf0 \(udp://.*\): telemetry is already running"):
        link.start_telemetry()


def test_that_waiting_without_telemetry_is_bounded_and_periods_are_checked(
    sim: SimServer,
    toc_cache: str,
) -> None:
    quiet = open_link("cf1", sim.uris[1], toc_cache, telemetry=False)
    try:
        with pytest.raises(LinkError, match=r"UAV cf1 \(udp://.*\): no pose sample within 0.2 s"):
            quiet.wait_for_pose(0.2)
        assert quiet.latest_pose() is None and quiet.latest_status() is None
        with pytest.raises(LinkError, match="pose period 15 ms: must be a multiple of 10"):
            quiet.start_telemetry(pose_period_ms=15)
        with pytest.raises(LinkError, match="status period 3000 ms: must be a multiple"):
            quiet.start_telemetry(status_period_ms=3000)
        quiet.start_telemetry(pose_period_ms=20, status_period_ms=500)
        assert quiet.wait_for_pose(1.0) is not None
    finally:
        quiet.close()


def test_that_a_drone_that_stops_answering_is_declared_lost(
    sim: SimServer,
    toc_cache: str,
) -> None:
    lost = open_link("cf2", sim.uris[2], toc_cache, silence_timeout_s=0.3)
    calls: list[tuple[str, str]] = []
    called = threading.Event()

    def on_lost(uav_id: str, reason: str) -> None:
        calls.append((uav_id, reason))
        called.set()

    lost.add_link_lost_listener(on_lost)
    lost.wait_for_pose(2.0)
    assert lost.is_connected and not lost.link_lost.is_set()
    try:
        sim.inject(2, LinkDrop())

        assert lost.link_lost.wait(5.0)
        assert called.wait(1.0)
        assert calls == [("cf2", "nothing received for more than 0.3 s")]
        assert lost.link_lost_reason == "nothing received for more than 0.3 s"
        assert not lost.is_connected
        frozen = lost.latest_pose()
        assert lost.wait_for_pose(0.3) is frozen  # no newer pose arrives
    finally:
        lost.close()
        sim.clear_faults(2)
    assert len(calls) == 1


def test_that_a_link_silent_for_a_while_is_lost_then_restored(
    sim: SimServer,
    toc_cache: str,
) -> None:
    link = open_link("cf3", sim.uris[3], toc_cache, silence_timeout_s=0.3)
    events: list[str] = []
    link.add_link_lost_listener(lambda uav, reason: events.append(f"lost {uav}: {reason}"))
    link.add_link_restored_listener(lambda uav: events.append(f"restored {uav}"))
    try:
        link.wait_for_pose(2.0)
        sim.inject(3, LinkDrop(duration_s=1.0))

        assert link.link_lost.wait(3.0)
        assert not link.is_connected
        assert wait_until(lambda: link.is_connected, timeout_s=5.0)
        assert link.wait_for_pose(1.0, after_s=link.now()) is not None  # poses flow again
        assert events == ["lost cf3: nothing received for more than 0.3 s", "restored cf3"]
        assert link.stats().losses == 1 and link.link_lost_reason is None
    finally:
        link.close()
        sim.clear_faults(3)
