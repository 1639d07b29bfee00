"""The firmware's takeoff and land start from the current setpoint at rest (``planner.c``,
``plan_takeoff_or_landing``: zero velocity and acceleration), whatever the plan being flown:
a land sent in the middle of a linear go_to comes straight down where the setpoint was,
instead of carrying the go_to's speed on and back (the simulator used to)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from sim_helpers import wait_until

pytestmark = pytest.mark.realtime


def test_that_a_land_during_a_linear_go_to_comes_straight_down(make_server, connect):
    server = make_server(1, starts=[(1.0, 1.0, 0.0)])
    scf = connect(server.uris[0])
    hlc = scf.cf.high_level_commander
    hlc.takeoff(0.5, 1.0)
    assert wait_until(lambda: server.ground_truth()[0].position_m[2] > 0.45, 5.0)
    time.sleep(0.5)
    hlc.go_to(1.6, 1.0, 0.5, 0.0, 2.0, linear=True)  # 0.3 m/s east
    time.sleep(1.0)
    setpoint = server.drones[0].planner.current_goal(server.time_s())[:2]  # where it is sent
    hlc.land(0.0, 2.0)
    track = []
    deadline = time.monotonic() + 2.5
    while time.monotonic() < deadline:
        track.append(server.ground_truth()[0].position_m[:2])
        time.sleep(0.02)
    assert wait_until(lambda: not server.ground_truth()[0].flying, 6.0)
    assert setpoint[0] > 1.2  # it was on its way east, at 0.3 m/s
    # past the setpoint of the moment by the drone's own momentum only, not by a plan that
    # carried the go_to's speed on (0.227 v T = 0.14 m, back to it at the end)
    beyond = np.array(track)[:, 0] - setpoint[0]
    assert beyond.max() < 0.06, beyond.max()
