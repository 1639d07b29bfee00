"""The reference shaping of the flight controller: limits, the wait rule and the geofence."""

import numpy as np
import pytest

from rrtapf_flight.controller.reference import (
    clamp_to_zone,
    initial_references,
    setpoints,
    step_references,
)
from rrtapf_flight.mission.model import Box
from rrtapf_flight.params.control import ControlParams

ZONE = Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5)
PARAMS = ControlParams(velocity_gain=2.0, max_speed_mps=0.3, max_accel_mps2=1.0, zone_margin_m=0.1)
DT = 0.02


def test_that_speed_and_acceleration_are_limited():
    refs = initial_references(np.array([[1.0, 1.0]]))
    force = np.array([[10.0, 0.0]])  # asks for 20 m/s
    speeds = []
    for _ in range(50):
        refs = step_references(refs, force, refs.position_m.copy(), PARAMS, ZONE, DT)
        speeds.append(np.hypot(*refs.velocity_mps[0]))
    accelerations = np.diff([0.0, *speeds]) / DT
    assert max(speeds) == pytest.approx(0.3)
    assert np.all(accelerations <= 1.0 + 1e-9)
    assert speeds[0] == pytest.approx(1.0 * DT)


def test_that_the_velocity_follows_the_force_direction_and_gain():
    refs = initial_references(np.array([[1.0, 1.0]]))
    params = ControlParams(velocity_gain=2.0, max_speed_mps=1.0, max_accel_mps2=100.0)
    refs = step_references(refs, np.array([[0.03, -0.04]]), refs.position_m, params, ZONE, DT)
    assert refs.velocity_mps[0] == pytest.approx([0.06, -0.08])
    assert refs.position_m[0] == pytest.approx([1.0 + 0.06 * DT, 1.0 - 0.08 * DT])


def test_that_a_lagging_or_unseen_uav_holds_its_reference():
    refs = initial_references(np.array([[1.0, 1.0], [0.5, 0.5]]))
    measured = np.array([[1.5, 1.0], [np.nan, np.nan]])  # 0.5 m behind; no pose
    refs2 = step_references(refs, np.ones((2, 2)), measured, PARAMS, ZONE, DT)
    assert refs2.waiting.tolist() == [True, True]
    assert np.array_equal(refs2.position_m, refs.position_m)


def test_that_references_never_leave_the_zone_minus_margin():
    refs = initial_references(np.array([[1.85, 0.15]]))
    for _ in range(200):
        refs = step_references(refs, np.array([[5.0, -5.0]]), refs.position_m, PARAMS, ZONE, DT)
    assert refs.position_m[0] == pytest.approx([1.9, 0.1])
    assert np.all(refs.velocity_mps == 0.0)


def test_that_setpoints_are_clamped_in_three_dimensions():
    points = clamp_to_zone(np.array([[-1.0, 3.0, 2.0]]), ZONE, 0.1)
    assert points[0] == pytest.approx([0.1, 1.9, 1.4])
    refs = initial_references(np.array([[1.0, 1.0]]))
    assert setpoints(refs, np.array([5.0]), ZONE, 0.1)[0] == pytest.approx([1.0, 1.0, 1.4])
