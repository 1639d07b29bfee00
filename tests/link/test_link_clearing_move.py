"""The move that takes a landing UAV clear of a downed one (``Crew.land``) is checked for
clearance along the straight line from where the UAV is to the spot
(``footprints.clear_spot``). The firmware's smooth go_to starts from the drone's current
velocity (``planner.c``, ``plan_go_to_from``), so a UAV still moving when the landing begins
bulges off that line (rehearsal swarm10 ``5:drop@3``: cf7, moving at 0.3 m/s, came 0.12 m from
a pole's surface instead of 0.23 m, and once touched it); the linear go_to flies the line."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from link_helpers import open_link, wait_until

from rrtapf_flight.link.commands import GoTo
from rrtapf_flight.runner.crew import CLEARING_SPEED_MPS
from rrtapf_flight.sim import SimDroneSpec, SimServer

pytestmark = pytest.mark.realtime

SPEED_MPS = 0.3
HEIGHT_M = 0.5


@pytest.fixture
def sim() -> Iterator[SimServer]:
    with SimServer([SimDroneSpec(start_m=(1.0, 1.0, 0.0))]) as server:
        yield server


def _off_the_line_m(sim: SimServer, link, linear: bool) -> float:
    """Fly north-east at SPEED_MPS, then a go_to 0.53 m north-west at the landing's clearing
    speed (``crew.CLEARING_SPEED_MPS``: 1.77 s), as cf7 did; the largest distance of the
    drone (ground truth) from the straight line it was sent along."""
    link.takeoff(HEIGHT_M, 1.0)
    assert wait_until(lambda: sim.ground_truth()[0].position_m[2] > HEIGHT_M - 0.05, 5.0)
    x, y, _ = sim.ground_truth()[0].position_m
    v = SPEED_MPS / math.sqrt(2.0)
    for k in range(50):  # 1 s of 50 Hz full-state setpoints: up to speed
        t = 0.02 * k
        link.send_full_state_setpoint((x + v * t, y + v * t, HEIGHT_M), (v, v, 0.0), (0, 0, 0), 0.0)
        link.wait_for_pose(1.0, after_s=link.now() + 0.015)
    start = np.array(sim.ground_truth()[0].position_m[:2])
    spot = start + 0.53 * np.array((-1.0, 1.0)) / math.sqrt(2.0)
    duration_s = 0.53 / CLEARING_SPEED_MPS
    GoTo((*spot, HEIGHT_M), 0.0, duration_s, linear=linear).apply(link)
    track = []
    deadline = link.now() + duration_s + 0.5
    while link.now() < deadline:
        track.append(sim.ground_truth()[0].position_m[:2])
        link.wait_for_pose(1.0, after_s=link.now() + 0.015)
    link.land(0.0, 1.0)
    assert wait_until(lambda: not sim.ground_truth()[0].flying, 5.0)
    line = spot - start
    along = np.clip(((np.array(track) - start) @ line) / (line @ line), 0.0, 1.0)
    nearest = start + along[:, None] * line
    return float(np.hypot(*(np.array(track) - nearest).T).max())


def test_that_a_linear_go_to_keeps_a_moving_uav_near_the_line_a_smooth_one_bulges_off(
    sim: SimServer, toc_cache
) -> None:
    link = open_link("cf0", sim.uris[0], toc_cache)
    try:
        smooth = _off_the_line_m(sim, link, linear=False)
        linear = _off_the_line_m(sim, link, linear=True)
    finally:
        link.close()
    # the hazard: the drone's momentum carries the smooth plan along (0.078-0.084 m here)
    assert smooth > 0.06, smooth
    assert linear < 0.04 and linear < 0.5 * smooth, (linear, smooth)  # 0.019 m
