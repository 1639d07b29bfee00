"""Tracked obstacles in a mission file, and the motion scripts that carry them in ``--sim``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_mission import VALID, load_error, write

from rrtapf_flight.mission import load_mission
from rrtapf_flight.mission.motion import bounce, motion_state, waypoints

TRACKED = VALID.replace(
    "  - {center: [100, 120], radius: 10}\n",
    """\
  - id: walker
    center: [100, 120]
    radius: 10
    tracked: {uri: radio://0/80/2M/E7E7E7E7F1, max_speed: 120, stale_after: 0.3}
    motion: {waypoints: [[100, 20], [40, 20]], speed: 50, repeat: loop}
""",
)


def test_that_a_tracked_obstacle_is_loaded_in_si_units(tmp_path):
    mission = load_mission(write(tmp_path, TRACKED))

    fixed, walker = mission.obstacles
    assert fixed.tracked is None and fixed.id == "obstacle0"
    assert walker.id == "walker"
    assert walker.tracked.uri == "radio://0/80/2M/E7E7E7E7F1"
    assert walker.tracked.max_speed_mps == pytest.approx(1.2)
    assert walker.tracked.stale_after_s == pytest.approx(0.3)
    assert walker.tracked.predict is True
    assert walker.motion == waypoints([(1.0, 0.2), (0.4, 0.2)], 0.5, "loop")
    assert mission.tracked_indices() == [1]


@pytest.mark.parametrize(
    ("old", "new", "field", "words"),
    [
        (
            "    tracked: {uri: radio://0/80/2M/E7E7E7E7F1, max_speed: 120, stale_after: 0.3}\n",
            "",
            "obstacles[1].motion",
            "must be tracked",
        ),
        ("E7E7E7E7F1", "E7E7E7E701", "obstacles[1].tracked.uri", "reaches cf1's Crazyflie"),
        ("E7E7E7E7F1", "E7E7E7E7F1X", "obstacles[1].tracked.uri", "address"),
        ("max_speed: 120", "max_speed: -1", "obstacles[1].tracked.max_speed", ">= 0"),
        ("stale_after: 0.3", "stale_after: 0", "obstacles[1].tracked.stale_after", "> 0"),
        (
            "[[100, 20], [40, 20]]",
            "[[100, 20], [400, 20]]",
            "obstacles[1].motion.waypoints[1]",
            "outside the flight zone",
        ),
        ("[[100, 20], [40, 20]]", "[]", "obstacles[1].motion.waypoints", "1 to 1000"),
        ("repeat: loop", "repeat: forever", "obstacles[1].motion.repeat", "reverse, loop, once"),
        ("id: walker", "id: obstacle0", "obstacles[1].id", "duplicate obstacle id"),
    ],
)
def test_that_each_tracked_obstacle_mistake_names_its_field(tmp_path, old, new, field, words):
    error = load_error(tmp_path, TRACKED.replace(old, new, 1))

    assert f": {field}: " in str(error) and words in str(error), str(error)


def test_that_a_bouncing_obstacle_stays_inside_its_bounds_by_its_radius():
    script = bounce((0.7, -0.3), (0.0, 2.0, 0.0, 1.0))
    for k in range(2000):
        (x, y), (vx, vy) = motion_state(script, (1.0, 0.5), 0.1, k * 0.013)
        assert 0.1 - 1e-9 <= x <= 1.9 + 1e-9 and 0.1 - 1e-9 <= y <= 0.9 + 1e-9
        assert (abs(vx), abs(vy)) == pytest.approx((0.7, 0.3))
    (x0, _), _ = motion_state(script, (1.0, 0.5), 0.1, 0.0)
    (x1, _), (vx1, _) = motion_state(script, (1.0, 0.5), 0.1, 0.5)
    assert x1 == pytest.approx(x0 + 0.35) and vx1 == pytest.approx(0.7)
    (x2, _), (vx2, _) = motion_state(script, (1.0, 0.5), 0.1, 2.0)  # 1.4 m: off the wall at 1.9
    assert x2 == pytest.approx(1.9 - 0.5) and vx2 == pytest.approx(-0.7)


def test_that_the_velocity_of_each_script_is_the_derivative_of_its_position():
    scripts = [
        bounce((0.4, 0.9), (0.0, 3.0, 0.0, 2.0)),
        waypoints([(2.0, 0.5), (2.0, 1.5)], 0.6, "reverse"),
        waypoints([(2.0, 0.5), (2.0, 1.5)], 0.6, "loop"),
        waypoints([(2.0, 0.5)], 0.6, "once"),
    ]
    for script in scripts:
        for t in [0.3 * k + 0.05 for k in range(40)]:
            (x0, y0), (vx, vy) = motion_state(script, (0.5, 0.5), 0.1, t)
            (x1, y1), _ = motion_state(script, (0.5, 0.5), 0.1, t + 1e-6)
            if math.dist((x0 + vx * 1e-6, y0 + vy * 1e-6), (x1, y1)) > 1e-9:
                # only where a turn falls between t and t + 1 us
                (x2, y2), _ = motion_state(script, (0.5, 0.5), 0.1, t - 1e-6)
                assert math.dist((x0 - vx * 1e-6, y0 - vy * 1e-6), (x2, y2)) < 1e-9, script


def test_that_waypoint_scripts_go_out_and_back_round_or_stop():
    out = [(2.0, 0.0)]
    at = {
        repeat: [
            motion_state(waypoints(out, 1.0, repeat), (0.0, 0.0), 0.1, t)[0][0]
            for t in (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)
        ]
        for repeat in ("reverse", "loop", "once")
    }
    assert at["reverse"] == pytest.approx([0, 1, 2, 1, 0, 1])
    assert at["loop"] == pytest.approx([0, 1, 2, 1, 0, 1])  # a 1-point loop is out and back
    assert at["once"] == pytest.approx([0, 1, 2, 2, 2, 2])
    square = waypoints([(1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], 1.0, "loop")
    assert motion_state(square, (0.0, 0.0), 0.1, 3.5)[0] == pytest.approx((0.0, 0.5))
    assert motion_state(square, (0.0, 0.0), 0.1, 4.25)[0] == pytest.approx((0.25, 0.0))
    assert motion_state(waypoints(out, 1.0, "once"), (0.0, 0.0), 0.1, 9.0)[1] == (0.0, 0.0)


# ---- where the controller places the obstacles each tick


def tracks_of(tmp_path, **tracked):
    from rrtapf_flight.controller.obstacles import ObstacleTracks

    options = ", ".join(f"{k}: {v}" for k, v in tracked.items())
    text = TRACKED.replace(
        "max_speed: 120, stale_after: 0.3",
        f"max_speed: 120, stale_after: 0.3{', ' + options if options else ''}",
    )
    return ObstacleTracks(load_mission(write(tmp_path, text)))


def test_that_a_fresh_pose_is_moved_on_by_its_velocity_over_its_age(tmp_path):
    tracks = tracks_of(tmp_path)
    scene = tracks.scene(np.array([[0.5, 0.6, 1.0]]), np.array([[1.0, -2.0, 0.0]]), np.array([0.1]))
    assert scene.centers_m[1] == pytest.approx((0.6, 0.4))
    assert scene.centers_m[0] == pytest.approx((0.8, 0.8))  # the fixed one, as in the file
    assert scene.radii_m == pytest.approx((0.1, 0.1)) and not scene.stale.any()
    assert np.isnan(scene.ages_s[0]) and scene.ages_s[1] == pytest.approx(0.1)
    (tmp_path / "b").mkdir()
    still = tracks_of(tmp_path / "b", predict="false").scene(
        np.array([[0.5, 0.6, 1.0]]), np.array([[1.0, -2.0, 0.0]]), np.array([0.1])
    )
    assert still.centers_m[1] == pytest.approx((0.5, 0.6))


def test_that_a_stale_obstacle_stays_put_and_grows_by_its_possible_travel_up_to_a_cap(tmp_path):
    from rrtapf_flight.controller.obstacles import MAX_INFLATION_M

    tracks = tracks_of(tmp_path)
    pose, velocity = np.array([[0.5, 0.6, 1.0]]), np.array([[1.0, 0.0, 0.0]])
    edge = tracks.scene(pose, velocity, np.array([0.3]))
    assert not edge.stale[1] and edge.radii_m[1] == pytest.approx(0.1)
    stale = tracks.scene(pose, velocity, np.array([0.5]))
    assert stale.stale[1] and stale.centers_m[1] == pytest.approx((0.5, 0.6))  # no prediction
    assert stale.radii_m[1] == pytest.approx(0.1 + 1.2 * 0.5)
    old = tracks.scene(pose, velocity, np.array([60.0]))
    assert old.radii_m[1] == pytest.approx(0.1 + MAX_INFLATION_M)
    never = tracks.scene(np.full((1, 3), np.nan), np.full((1, 3), np.nan), np.array([np.inf]))
    assert never.stale[1] and never.centers_m[1] == pytest.approx((1.0, 1.2))  # as planned
    assert never.radii_m[1] == pytest.approx(0.1 + MAX_INFLATION_M)


def test_that_a_uav_near_a_moving_obstacle_is_reported_and_one_near_a_fixed_one_lands(tmp_path):
    from rrtapf_flight.params.control import SafetyParams
    from rrtapf_flight.runner import monitors

    mission = load_mission(write(tmp_path, TRACKED))
    centers = mission.obstacle_centers_m()
    near = centers + np.array([[0.15, 0.0], [0.15, 0.0]])  # 5 cm from each surface
    snap = monitors.TickSnapshot(
        ["cf1", "cf2"],
        np.array([True, True]),
        np.column_stack([near, [0.5, 0.5]]),
        np.zeros(2),
        np.full(2, 4.0),
        np.ones(2, bool),
        0,
        np.ones(2, bool),
    )
    moving = np.array([o.tracked is not None for o in mission.obstacles])
    events, _ = monitors.check(
        snap,
        SafetyParams(),
        0.1,
        mission.zone,
        centers,
        mission.obstacle_radii_m(),
        np.full(2, np.inf),
        frozenset(),
        moving,
    )
    got = {(e.kind, e.uav_id, e.reaction) for e in events}
    assert got == {("clearance", "cf1", "land_uav"), ("moving_obstacle_close", "cf2", "none")}
