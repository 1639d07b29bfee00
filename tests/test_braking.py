"""The speed cap towards moving obstacles (controller/braking.py): a reference never closes on
one faster than it can stop, and backs away from one that comes at it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rrtapf_flight.controller.braking import brake_for_obstacles, nearest_within_caps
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
    return brake_for_obstacles(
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
    out = brake_for_obstacles(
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
            return brake_for_obstacles(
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
        got = brake_for_obstacles(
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


def test_that_a_uav_between_a_pole_and_an_oncoming_cart_slips_out_sideways_not_into_the_pole():
    """Dynamic swarm, seed 0: cf3 between the pole obstacle0 and the cart coming at it. The
    cart's cap alone backs it straight into the pole; with the pole's cap too the velocity
    backs off the cart without closing on the pole, by moving across."""
    position = np.array([[0.0, 0.0]])
    centers = np.array([[0.0, 0.22], [0.15, -0.27]])  # pole above (r 0.1), cart below (r 0.15)
    radii = np.array([0.10, 0.15])
    velocities = np.array([[0.0, 0.0], [0.0, 0.3]])  # the cart comes up at 0.3 m/s
    desired = np.array([[0.0, 0.0]])  # the UAV holds where it is
    keep, rates = np.array([0.125, 0.12]), np.array([BRAKE, BRAKE])
    cart_only = brake_for_obstacles(
        desired, position, centers, radii, velocities, keep, np.array([0.0, BRAKE]), VMAX
    )[0]
    both = brake_for_obstacles(desired, position, centers, radii, velocities, keep, rates, VMAX)[0]
    to_pole = np.array([0.0, 1.0])
    to_cart = (centers[1] - position[0]) / np.hypot(*(centers[1] - position[0]))
    pole_cap = 0.0  # its keep-out disc already touches the pole: no closing at all
    cart_cap = (
        np.sqrt(2 * BRAKE * max(np.hypot(*centers[1]) - 0.15 - 0.12, 0.0))
        + to_cart @ (velocities[1])
    )
    assert cart_only @ to_pole > pole_cap + 0.04  # backed into the pole
    assert both @ to_pole <= pole_cap + 1e-9
    assert both @ to_cart <= cart_cap + 1e-9
    assert both[0] < -0.1 and np.hypot(*both) <= VMAX + 1e-12  # out across, away from the cart


def test_that_the_moving_obstacles_cap_wins_where_no_velocity_satisfies_both():
    position = np.array([[0.0, 0.0]])
    centers = np.array([[0.0, 0.20], [0.0, -0.30]])  # the pole touching the disc, cart below
    velocities = np.array([[0.0, 0.0], [0.0, 0.3]])
    got = brake_for_obstacles(
        np.array([[0.0, 0.0]]),
        position,
        centers,
        np.array([0.10, 0.15]),
        velocities,
        np.array([0.125, 0.12]),
        BRAKE,
        VMAX,
    )[0]
    # exactly in line: the pole's cap (no closing) gives way, the cart's holds
    assert got == pytest.approx((0.0, 0.3 - np.sqrt(2 * BRAKE * (0.30 - 0.15 - 0.12))))


def fly_into_a_pole(fixed_brake: float, speed_mps: float = 0.5) -> float:
    """A reference cruising at ``speed_mps`` and pulled on at full speed straight at a pole
    (the dynamic swarm's cf3, whose path turned round obstacle0 faster than the reference
    could): the smallest gap between the pole's surface and the reference's keep-out disc."""
    params = ControlParams(
        velocity_gain=1.0, max_speed_mps=VMAX, max_accel_mps2=1.0, max_tracking_error_m=10.0
    )
    zone = Box(-5.0, 5.0, -5.0, 5.0, 0.0, 2.0)
    velocity = np.array([[speed_mps, 0.0]])
    refs = References(np.array([[0.0, 0.0]]), velocity, np.array([False]))
    pole, radius, keep, dt = np.array([0.6, 0.0]), 0.1, 0.125, 0.02

    def cap(desired, positions):
        return brake_for_obstacles(
            desired,
            positions,
            pole[None],
            np.array([radius]),
            np.zeros((1, 2)),
            keep,
            fixed_brake,
            VMAX,
        )

    worst = np.inf
    for _ in range(200):
        refs = step_references(
            refs, np.array([[1.0, 0.0]]), refs.position_m, params, zone, dt, brake=cap
        )
        worst = min(worst, float(np.hypot(*(pole - refs.position_m[0])) - radius - keep))
    return worst


def test_that_a_reference_pulled_at_a_fixed_pole_stops_at_its_keep_out_disc():
    assert fly_into_a_pole(fixed_brake=0.0) < -0.1  # no cap: into the pole
    assert fly_into_a_pole(fixed_brake=BRAKE) > -0.01  # stops at the disc's edge


def test_that_among_fixed_obstacles_the_result_is_the_nearest_velocity_within_every_cap():
    """Random UAVs among random fixed poles (standing still is always within their caps):
    every result keeps every cap and the speed limit, and no random velocity that does so
    too is nearer the desired one."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        centers = rng.uniform(0.0, 1.0, (4, 2))
        radii = rng.uniform(0.05, 0.15, 4)
        position = rng.uniform(0.0, 1.0, (1, 2))
        desired = rng.uniform(-VMAX, VMAX, (1, 2)) / np.sqrt(2)
        got = brake_for_obstacles(
            desired, position, centers, radii, np.zeros((4, 2)), 0.125, BRAKE, VMAX
        )[0]
        towards = centers - position[0]
        distance = np.hypot(*towards.T)
        unit = towards / distance[:, None]
        caps = np.sqrt(2 * BRAKE * np.maximum(distance - radii - 0.125, 0.0))
        assert np.all(unit @ got <= caps + 1e-9) and np.hypot(*got) <= VMAX + 1e-9
        samples = rng.uniform(-VMAX, VMAX, (2000, 2))
        ok = np.all(samples @ unit.T <= caps, axis=1) & (np.hypot(*samples.T) <= VMAX)
        nearest = np.hypot(*(samples[ok] - desired[0]).T).min(initial=np.inf)
        assert np.hypot(*(got - desired[0])) <= nearest + 1e-9


def test_that_an_obstacle_closing_faster_than_max_speed_sends_the_uav_away_at_full_speed():
    # 0.2 m off, closing at 0.8 m/s: no velocity within 0.6 m/s keeps the cap; straight away
    got = brake((0.0, 0.6), (0.0, 0.0), (0.2, 0.0), 0.15, (-0.8, 0.0))
    assert got == pytest.approx((-VMAX, 0.0), abs=1e-6)


def test_that_between_two_carts_closing_from_both_sides_the_uav_rams_neither():
    centers = np.array([[0.3, 0.0], [-0.3, 0.0], [0.0, 0.25]])  # two carts and a pole above
    velocities = np.array([[-0.3, 0.0], [0.3, 0.0], [0.0, 0.0]])
    got = brake_for_obstacles(
        np.array([[0.0, 0.3]]),
        np.zeros((1, 2)),
        centers,
        np.array([0.15, 0.15, 0.1]),
        velocities,
        np.array([0.12, 0.12, 0.125]),
        BRAKE,
        VMAX,
    )[0]
    assert got[0] == pytest.approx(0.0, abs=1e-6)  # the same violation of both carts' caps
    # and closing on the pole no faster than its cap: gap 0.25 - 0.1 - 0.125
    assert got[1] == pytest.approx(np.sqrt(2 * BRAKE * 0.025), abs=1e-6)


def test_that_a_uav_a_cart_drives_into_a_pole_closes_on_the_pole_as_little_as_it_can():
    """The cart's cap (v_y >= 0.5) and the pole's (gap 0: no closing) cannot both hold; the
    cart's wins, and of the velocities that keep it the one closing least on the pole."""
    to_pole = np.array([0.3, 0.954]) / np.hypot(0.3, 0.954)
    got = nearest_within_caps(
        np.array([0.3, 0.0]),
        np.array([[0.0, -1.0], to_pole]),
        np.array([-0.5, 0.0]),
        np.array([True, False]),
        VMAX,
    )
    assert got[1] >= 0.5 - 1e-6
    assert got @ to_pole == pytest.approx(
        min(v @ to_pole for v in _disc_points() if v[1] >= 0.5), abs=2e-3
    )


def _disc_points(count: int = 400) -> np.ndarray:
    grid = np.linspace(-VMAX, VMAX, count)
    points = np.stack(np.meshgrid(grid, grid), axis=-1).reshape(-1, 2)
    return points[np.hypot(*points.T) <= VMAX]


def test_that_the_caps_are_solved_exactly_against_a_brute_force_search():
    """Random caps of moving (negative bounds) and fixed obstacles: wherever a velocity keeps
    them all, the result keeps them and none on a fine grid is nearer the desired one."""
    rng = np.random.default_rng(5)
    grid = _disc_points(240)
    solved = 0
    for _ in range(150):
        count = int(rng.integers(1, 5))
        angle = rng.uniform(0, 2 * np.pi, count)
        normals = np.column_stack([np.cos(angle), np.sin(angle)])
        bounds = rng.uniform(-0.4, 0.6, count)
        desired = rng.uniform(-VMAX, VMAX, 2) / np.sqrt(2)
        got = nearest_within_caps(desired, normals, bounds, bounds < 0, VMAX)
        assert np.hypot(*got) <= VMAX + 1e-9
        ok = np.all(grid @ normals.T <= bounds, axis=1)
        if not ok.any():
            continue
        solved += 1
        assert np.all(normals @ got <= bounds + 1e-9)
        assert np.hypot(*(got - desired)) <= np.hypot(*(grid[ok] - desired).T).min() + 1e-9
    assert solved > 50
