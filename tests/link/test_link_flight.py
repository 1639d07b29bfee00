"""Commands through the link move the simulated drone (checked against its ground truth), and
the link's lifetime never cuts the motors of a flying drone by accident."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from link_helpers import open_link, wait_until

from rrtapf_flight.errors import LinkError
from rrtapf_flight.sim import SimDroneSpec, SimServer

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("link-flight")]

ROUND_TRIP, CLOSE_IN_FLIGHT, EMERGENCY, KEEPALIVE, STOP = range(5)


@pytest.fixture(scope="module")
def sim() -> Iterator[SimServer]:
    drones = [SimDroneSpec(start_m=(0.4 + 0.5 * i, 0.5, 0.4)) for i in range(5)]
    with SimServer(drones=drones) as server:
        yield server


def z_of(sim: SimServer, index: int) -> float:
    return sim.ground_truth()[index].position_m[2]


def take_off(link, sim: SimServer, index: int, height_m: float = 0.4) -> None:
    link.takeoff(height_m, 1.0)
    assert wait_until(lambda: z_of(sim, index) > height_m - 0.05, timeout_s=5.0)


def test_that_takeoff_setpoints_and_landing_move_the_drone(sim: SimServer, toc_cache) -> None:
    link = open_link("cf0", sim.uris[ROUND_TRIP], toc_cache)
    start_x, start_y, _ = sim.ground_truth()[ROUND_TRIP].position_m
    try:
        take_off(link, sim, ROUND_TRIP)
        assert sim.ground_truth()[ROUND_TRIP].flying
        target = (start_x + 0.3, start_y + 0.2, 0.5)

        for _ in range(100):  # 2 s of 50 Hz setpoints
            link.send_position_setpoint(*target, yaw_deg=0.0)
            link.wait_for_pose(1.0, after_s=link.now() + 0.015)

        truth = sim.ground_truth()[ROUND_TRIP]
        assert truth.position_m == pytest.approx(target, abs=0.05)
        pose = link.latest_pose()
        assert pose.position_m == pytest.approx(truth.position_m, abs=0.03)
        link.notify_setpoint_stop()
        link.land(0.0, 1.0)
        assert wait_until(lambda: not sim.ground_truth()[ROUND_TRIP].flying, timeout_s=5.0)
        landed = sim.ground_truth()[ROUND_TRIP]
        assert landed.position_m[:2] == pytest.approx(target[:2], abs=0.05)
        assert not landed.crashed and not landed.locked
    finally:
        link.close()


def test_that_go_to_flies_a_high_level_trajectory(sim: SimServer, toc_cache) -> None:
    link = open_link("cf0", sim.uris[ROUND_TRIP], toc_cache)
    try:
        take_off(link, sim, ROUND_TRIP)
        x, y, _ = sim.ground_truth()[ROUND_TRIP].position_m

        link.go_to(x - 0.2, y, 0.6, yaw_rad=0.0, duration_s=1.0)

        assert wait_until(
            lambda: (
                sim.ground_truth()[ROUND_TRIP].position_m
                == pytest.approx((x - 0.2, y, 0.6), abs=0.03)
            ),
            timeout_s=5.0,
        )
        link.land(0.0, 1.0)
        assert wait_until(lambda: not sim.ground_truth()[ROUND_TRIP].flying, timeout_s=5.0)
    finally:
        link.close()


def test_that_closing_the_link_of_a_flying_drone_does_not_cut_its_motors(
    sim: SimServer,
    toc_cache,
) -> None:
    link = open_link("cf1", sim.uris[CLOSE_IN_FLIGHT], toc_cache)
    take_off(link, sim, CLOSE_IN_FLIGHT)

    link.close()  # cflib's close_link would send a zero-thrust setpoint here

    assert not wait_until(lambda: z_of(sim, CLOSE_IN_FLIGHT) < 0.3, timeout_s=1.0)
    truth = sim.ground_truth()[CLOSE_IN_FLIGHT]
    assert truth.flying and not truth.locked
    with pytest.raises(LinkError, match=r"UAV cf1 \(udp://.*\): link is not open"):
        link.land(0.0, 1.0)
    again = open_link("cf1", sim.uris[CLOSE_IN_FLIGHT], toc_cache)  # a new link lands it
    try:
        again.land(0.0, 1.0)
        assert wait_until(lambda: not sim.ground_truth()[CLOSE_IN_FLIGHT].flying, timeout_s=5.0)
    finally:
        again.close()


def test_that_emergency_stop_cuts_the_motors_and_locks_the_drone(
    sim: SimServer,
    toc_cache,
) -> None:
    link = open_link("cf2", sim.uris[EMERGENCY], toc_cache)
    try:
        take_off(link, sim, EMERGENCY)

        link.emergency_stop()

        assert wait_until(lambda: sim.ground_truth()[EMERGENCY].locked, timeout_s=2.0)
        assert wait_until(lambda: z_of(sim, EMERGENCY) < 0.01, timeout_s=3.0)
        status = link.wait_for_status(1.0, after_s=link.now())
        assert status.is_locked is True
        assert any("emergency stop" in what for _, what in sim.events(EMERGENCY))
    finally:
        link.close()


def test_that_missing_emergency_keepalives_stop_the_drone(sim: SimServer, toc_cache) -> None:
    link = open_link("cf3", sim.uris[KEEPALIVE], toc_cache)
    try:
        take_off(link, sim, KEEPALIVE)
        link.emergency_keepalive()  # arms the firmware's 1 s watchdog; we send no second one

        assert wait_until(lambda: sim.ground_truth()[KEEPALIVE].locked, timeout_s=3.0)
        assert any("watchdog" in what for _, what in sim.events(KEEPALIVE))
    finally:
        link.close()


def test_that_stop_motors_drops_a_hovering_drone(sim: SimServer, toc_cache) -> None:
    link = open_link("cf4", sim.uris[STOP], toc_cache)
    try:
        take_off(link, sim, STOP)

        link.stop_motors()

        # flying = motors on or still above the floor: a drop takes a few ticks to land
        assert wait_until(lambda: not sim.ground_truth()[STOP].flying, timeout_s=3.0)
        assert z_of(sim, STOP) < 0.01
    finally:
        link.close()
