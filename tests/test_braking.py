"""The speed cap towards moving obstacles (controller/braking.py): a reference never closes on
one faster than it can stop, and backs away from one that comes at it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rrtapf_flight.controller.braking import brake_for_moving_obstacles
from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.controller.obstacles import ObstacleTracks
from rrtapf_flight.controller.reference import References, step_references
from rrtapf_flight.mission import load_mission
from rrtapf_flight.mission.model import Box
from rrtapf_flight.params.control import ControlParams
from rrtapf_flight.planning.plan import plan_mission

REPO = Path(__file__).resolve().parents[1]
KEEP_OUT, BRAKE, VMAX = 0.12, 0.5, 0.6


def brake(desired, position, center, radius, velocity):
    return brake_for_moving_obstacles(
        np.array([desired], dtype=float),
        np.array([position], dtype=float),
        np.array([center], dtype=float),
        np.array([radius], dtype=float),
        np.array([velocity], dtype=float),
        KEEP_OUT,
        BRAKE,
        VMAX,
    )[0]


def test_that_a_reference_heading_at_an_oncoming_obstacle_slows_to_what_it_can_brake():
    # gap 0.5 - 0.15 - 0.12 = 0.23 m: sqrt(2 * 0.5 * 0.23) = 0.480 m/s, less the walker's 0.25
    out = brake((0.6, 0.0), (0.0, 0.0), (0.5, 0.0), 0.15, (-0.25, 0.0))
    assert out == pytest.approx((np.sqrt(0.23) - 0.25, 0.0))
    # the same obstacle walking away lets it close faster; standing, in between
    away = brake((0.6, 0.0), (0.0, 0.0), (0.5, 0.0), 0.15, (0.25, 0.0))
    assert away == pytest.approx((0.6, 0.0))
    across = brake((0.6, 0.0), (0.0, 0.0), (0.5, 0.0), 0.15, (0.0, 0.01))
    assert across[0] == pytest.approx(np.sqrt(0.23)) and across[1] == pytest.approx(0.0)


def test_that_only_the_component_towards_the_obstacle_is_capped():
    out = brake((0.3, 0.4), (0.0, 0.0), (0.5, 0.0), 0.15, (-0.25, 0.0))
    assert out[1] == pytest.approx(0.4) and out[0] == pytest.approx(np.sqrt(0.23) - 0.25)
    sideways = brake((0.0, 0.5), (0.0, 0.0), (0.5, 0.0), 0.15, (-0.25, 0.0))
    assert sideways == pytest.approx((0.0, 0.5))  # moving across: nothing to take off
    far = brake((0.6, 0.0), (0.0, 0.0), (3.0, 0.0), 0.15, (-0.25, 0.0))
    assert far == pytest.approx((0.6, 0.0))


def test_that_a_reference_inside_the_gap_backs_away_at_the_obstacles_speed_within_max_speed():
    out = brake((0.6, 0.0), (0.0, 0.0), (0.2, 0.0), 0.15, (-0.3, 0.0))
    assert out == pytest.approx((-0.3, 0.0))
    # backing away and going across at full speed: across gives way, the speed stays max
    both = brake((0.0, 0.6), (0.0, 0.0), (0.2, 0.0), 0.15, (-0.3, 0.0))
    assert both[0] == pytest.approx(-0.3) and np.hypot(*both) == pytest.approx(VMAX)


def test_that_no_moving_obstacle_leaves_the_velocities_alone():
    desired = np.array([[0.6, 0.0], [0.0, -0.2]])
    out = brake_for_moving_obstacles(
        desired, np.zeros((2, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), 0.1, 0.5, 0.6
    )
    assert np.array_equal(out, desired)


def fly_head_on(braking: bool, walker_mps: float = 0.3) -> float:
    """A reference pulled at full speed (force 1, gain 1) straight at a walker coming the
    other way, through step_references as the navigator runs it; the smallest gap between
    its APF disc and the walker's surface."""
    params = ControlParams(
        velocity_gain=1.0, max_speed_mps=VMAX, max_accel_mps2=1.0, max_tracking_error_m=10.0
    )
    zone = Box(-5.0, 5.0, -5.0, 5.0, 0.0, 2.0)
    refs = References(np.array([[0.0, 0.0]]), np.array([[0.0, 0.0]]), np.array([False]))
    walker, radius, dt = np.array([2.0, 0.0]), 0.15, 0.02
    velocity = np.array([-walker_mps, 0.0])
    worst = np.inf
    for _ in range(400):

        def cap(desired, positions, walker=walker):
            return brake_for_moving_obstacles(
                desired,
                positions,
                walker[None],
                np.array([radius]),
                velocity[None],
                KEEP_OUT,
                BRAKE,
                VMAX,
            )

        refs = step_references(
            refs,
            np.array([[1.0, 0.0]]),
            refs.position_m,
            params,
            zone,
            dt,
            brake=cap if braking else None,
        )
        walker = walker + velocity * dt
        worst = min(worst, float(np.hypot(*(walker - refs.position_m[0])) - radius - KEEP_OUT))
    return worst


def test_that_a_reference_pulled_into_an_oncoming_walker_never_lets_its_disc_touch_it():
    assert fly_head_on(braking=False) < -0.1  # the pull wins: straight into the walker
    assert fly_head_on(braking=True) > -0.01  # stops short, then backs off at its pace


def test_that_the_navigator_brakes_only_for_obstacles_that_move():
    mission = load_mission(REPO / "missions" / "dynamic-crossing.yaml")
    tracks = ObstacleTracks(mission)
    k = int(tracks.tracked[0])
    paths = [p.smooth_path_m for p in plan_mission(mission)]
    measured = mission.starts_m()[:, :2]
    walker_at = measured[0] + np.array([0.35, 0.0])  # 35 cm ahead of cf1, surface 20 cm
    results = {}
    for label, speed in (("standing", 0.0), ("coming", -0.3)):
        navigator = Navigator(mission, paths, 1)
        for _ in range(25):  # reach cruise speed first
            navigator.tick(measured)
        scene = tracks.scene(walker_at[None], np.array([[speed, 0.0]]), np.array([0.0]))
        assert scene.centers_m[k] == pytest.approx(walker_at)
        results[label] = navigator.tick(measured, obstacles=scene).references.velocity_mps[0]
    towards = lambda v: float(v @ np.array([1.0, 0.0]))  # noqa: E731
    assert towards(results["coming"]) < towards(results["standing"]) - 1e-3


def test_that_every_velocity_keeps_its_cap_and_one_within_it_is_untouched():
    """Random UAVs round one moving obstacle, near it and far (where the cap cannot bind and
    the obstacle is skipped): a velocity within its cap comes back as it was, one over it is
    brought down to it."""
    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 7))  # one UAV alone is often out of reach: skipped
        heading = rng.uniform(0.0, 2 * np.pi, n)
        desired = rng.uniform(0.0, VMAX, n)[:, None] * np.column_stack(
            [np.cos(heading), np.sin(heading)]
        )
        positions = rng.uniform(0.0, 4.0, (n, 2))
        center = rng.uniform(1.0, 3.0, 2)
        velocity = rng.uniform(-0.3, 0.3, 2)
        got = brake_for_moving_obstacles(
            desired,
            positions,
            center[None],
            np.array([0.15]),
            velocity[None],
            KEEP_OUT,
            BRAKE,
            VMAX,
        )
        towards = center - positions
        distance = np.hypot(*towards.T)
        unit = towards / distance[:, None]
        cap = np.sqrt(2 * BRAKE * np.maximum(distance - 0.15 - KEEP_OUT, 0.0)) + unit @ velocity
        within = np.einsum("ij,ij->i", desired, unit) <= cap
        assert np.array_equal(got[within], desired[within])
        along = np.einsum("ij,ij->i", got, unit)
        assert np.allclose(along[~within], cap[~within])
        assert np.all(np.hypot(*got.T) <= VMAX + 1e-12)
