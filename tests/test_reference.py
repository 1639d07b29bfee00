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


def test_that_a_margin_of_half_the_zone_leaves_no_zone():
    from rrtapf_flight.controller.reference import zone_limits

    box = Box(0.0, 1.0, 0.0, 2.0, 0.0, 1.5)
    low, high = zone_limits(box, 0.5 - 2**-10)
    assert high[0] - low[0] == pytest.approx(2**-9)
    with pytest.raises(ValueError, match="leaves no flight zone"):
        zone_limits(box, 0.5)


def test_that_a_uav_exactly_at_the_tracking_bound_does_not_hold_its_reference():
    params = ControlParams(
        velocity_gain=1.0, max_speed_mps=1.0, max_accel_mps2=100.0, max_tracking_error_m=0.25
    )
    refs = initial_references(np.array([[1.0, 1.0]]))
    force = np.array([[0.5, 0.0]])
    at_bound = step_references(refs, force, np.array([[1.0, 0.75]]), params, ZONE, DT)
    assert not at_bound.waiting[0] and at_bound.velocity_mps[0, 0] > 0
    past = step_references(refs, force, np.array([[1.0, 0.75 - 2**-10]]), params, ZONE, DT)
    assert past.waiting[0] and past.velocity_mps[0, 0] == 0.0


def test_that_the_acceleration_feed_forward_is_the_velocity_change_over_the_period():
    params = ControlParams(
        velocity_gain=1.0, max_speed_mps=1.0, max_accel_mps2=2.0, accel_feedforward_smoothing_s=0.0
    )
    refs = initial_references(np.array([[1.0, 1.0]]))
    refs = step_references(refs, np.array([[0.01, -0.02]]), refs.position_m, params, ZONE, DT)
    np.testing.assert_allclose(refs.acceleration_mps2[0], [0.01 / DT, -0.02 / DT])


def test_that_the_feed_forward_of_a_reference_stopped_at_once_is_capped_at_max_accel():
    params = ControlParams(
        velocity_gain=1.0,
        max_speed_mps=1.0,
        max_accel_mps2=2.0,
        max_tracking_error_m=0.1,
        accel_feedforward_smoothing_s=0.0,
    )
    moving = initial_references(np.array([[1.0, 1.0]]))
    for _ in range(30):  # up to 0.6 m/s
        moving = step_references(
            moving, np.array([[0.6, 0.0]]), moving.position_m, params, ZONE, DT
        )
    held = step_references(
        moving, np.array([[0.6, 0.0]]), moving.position_m - [0.5, 0.0], params, ZONE, DT
    )
    assert held.waiting[0] and held.velocity_mps[0, 0] == 0.0
    np.testing.assert_allclose(held.acceleration_mps2[0], [-2.0, 0.0])


def _wavering(smoothing_s: float) -> list[np.ndarray]:
    """Feed-forwards of a reference at full speed along +x whose force direction swings
    +-10 degrees every tick (the local goal stepping between path points 2 cm ahead)."""
    params = ControlParams(
        velocity_gain=2.0,
        max_speed_mps=0.3,
        max_accel_mps2=1.0,
        accel_feedforward_smoothing_s=smoothing_s,
    )
    refs = initial_references(np.array([[0.5, 1.0]]))
    out = []
    for k in range(100):
        angle = np.radians(10.0 if k % 2 else -10.0)
        force = np.array([[np.cos(angle), np.sin(angle)]])
        refs = step_references(refs, force, refs.position_m.copy(), params, ZONE, DT)
        out.append(refs.acceleration_mps2[0].copy())
    return out[50:]


def test_that_a_wavering_direction_does_not_swing_the_acceleration_feed_forward():
    raw = _wavering(0.0)
    assert max(abs(a[1]) for a in raw) > 0.9  # the raw change swings by max_accel each tick
    smoothed = _wavering(0.1)
    assert max(np.hypot(*a) for a in smoothed) < 0.15


def test_that_a_sustained_acceleration_still_reaches_the_feed_forward():
    refs = initial_references(np.array([[0.5, 1.0]]))
    params = ControlParams(velocity_gain=2.0, max_speed_mps=1.0, max_accel_mps2=1.0)
    assert params.accel_feedforward_smoothing_s == 0.1
    for _ in range(15):  # 0.3 s at max_accel from rest: three time constants
        refs = step_references(refs, np.array([[5.0, 0.0]]), refs.position_m, params, ZONE, DT)
    assert 0.9 < refs.acceleration_mps2[0, 0] <= 1.0


def test_that_a_reference_held_with_the_feed_forward_smoothed_stops_pushing_at_once():
    """The review: with the low-pass, a reference held (its UAV lags) or clamped at the zone's
    edge kept the feed-forward of its acceleration for 0.1 s more, at a wall into the wall.
    Held, it says this tick's own stop (capped at max_accel), then nothing."""
    params = ControlParams(
        velocity_gain=1.0, max_speed_mps=1.0, max_accel_mps2=2.0, max_tracking_error_m=0.1
    )
    assert params.accel_feedforward_smoothing_s > 0.0
    moving = initial_references(np.array([[1.0, 1.0]]))
    for _ in range(30):  # accelerating along +x, up to 0.6 m/s
        moving = step_references(
            moving, np.array([[0.6, 0.0]]), moving.position_m, params, ZONE, DT
        )
    lagging = moving.position_m - [0.5, 0.0]
    held = step_references(moving, np.array([[0.6, 0.0]]), lagging, params, ZONE, DT)
    np.testing.assert_allclose(held.acceleration_mps2[0], [-2.0, 0.0])
    still = step_references(held, np.array([[0.6, 0.0]]), lagging, params, ZONE, DT)
    np.testing.assert_allclose(still.acceleration_mps2[0], [0.0, 0.0])
    at_wall = initial_references(np.array([[1.85, 1.0]]))
    while at_wall.position_m[0, 0] < 1.9:  # into the wall (zone 2 m minus the 0.1 m margin)
        at_wall = step_references(
            at_wall, np.array([[5.0, 0.0]]), at_wall.position_m, params, ZONE, DT
        )
    assert at_wall.acceleration_mps2[0, 0] == pytest.approx(-2.0)  # it stops, pushing nowhere
