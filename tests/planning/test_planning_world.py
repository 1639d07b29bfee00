"""World2D: point clearance, the exact segment test, zone containment, counters."""

from __future__ import annotations

import numpy as np
import pytest
from planning_worlds import sampled_clearance

from rrtapf_flight.planning.world import World2D


def unit_circle_world(**kw) -> World2D:
    return World2D(-10.0, 10.0, -10.0, 10.0, np.array([[0.0, 0.0]]), np.array([1.0]), **kw)


def test_that_clearance_is_the_distance_to_the_nearest_obstacle_surface():
    world = World2D(-10, 10, -10, 10, np.array([[0.0, 0.0], [6.0, 0.0]]), np.array([1.0, 2.0]))
    clearance = world.clearance(np.array([[3.0, 4.0], [0.5, 0.0], [3.5, 0.0]]))
    # (3,4): 5 - 1 = 4 to the first, sqrt(9+16) - 2 = 3 to the second; inside: -0.5
    assert clearance == pytest.approx([3.0, -0.5, 0.5])


def test_that_a_world_without_obstacles_has_infinite_clearance():
    world = World2D(0, 1, 0, 1)
    assert np.isinf(world.clearance(np.array([[0.5, 0.5]]))).all()
    assert world.segment_is_free(np.array([0.0, 0.0]), np.array([1.0, 1.0]), 0.5)


def test_that_is_free_needs_the_zone_and_the_margin():
    world = unit_circle_world()
    assert world.is_free(np.array([2.0, 0.0]), 0.9)
    assert not world.is_free(np.array([2.0, 0.0]), 1.1)
    assert not world.is_free(np.array([10.5, 0.0]), 0.0)


def test_that_a_segment_passing_between_its_end_points_close_to_a_circle_is_caught():
    world = unit_circle_world()
    # Both ends are 10 m away, the middle passes 1.5 m from the centre (0.5 m from the surface).
    a, b = np.array([-9.0, 1.5]), np.array([9.0, 1.5])
    assert world.segment_is_free(a, b, 0.4)
    assert not world.segment_is_free(a, b, 0.6)
    assert world.segment_clearances(a[None], b[None]) == pytest.approx([0.5])


def test_that_the_closest_point_is_clamped_to_the_segment_ends():
    world = unit_circle_world()
    # The line through the segment crosses the circle, the segment stops 2 m short of it.
    assert world.segment_clearances(np.array([[3.0, 0.0]]), np.array([[9.0, 0.0]])) == (
        pytest.approx([2.0])
    )


def test_that_a_segment_leaving_the_zone_is_not_free():
    world = unit_circle_world()
    assert not world.segment_is_free(np.array([5.0, 5.0]), np.array([11.0, 5.0]), 0.0)


def test_that_the_scalar_and_vectorised_segment_tests_agree_with_brute_force():
    rng = np.random.default_rng(7)
    for count in (3, 40):  # the Python-loop path and the numpy path
        world = World2D(0, 10, 0, 10, rng.uniform(1, 9, (count, 2)), rng.uniform(0.1, 0.5, count))
        a = rng.uniform(0, 10, (300, 2))
        b = np.clip(a + rng.normal(0, 1.5, (300, 2)), 0, 10)
        vectorised = world.segments_are_free(a, b, 0.2)
        scalar = np.array([world.segment_is_free(p, q, 0.2) for p, q in zip(a, b, strict=True)])
        assert np.array_equal(vectorised, scalar)
        exact = world.segment_clearances(a, b)
        brute = np.array(
            [sampled_clearance(world, np.stack([p, q]), 2000) for p, q in zip(a, b, strict=True)]
        )
        assert np.all(exact <= brute + 1e-12)
        assert np.all(brute - exact < 1e-3)
        assert 0 < vectorised.sum() < 300


def test_that_the_counters_count_every_segment_check():
    world = unit_circle_world()
    world.segment_is_free(np.array([-9.0, 1.5]), np.array([9.0, 1.5]), 0.6)
    world.segments_are_free(np.zeros((4, 2)) + 5.0, np.ones((4, 2)) * 6.0, 0.0)
    assert world.counters.segment_checks == 5
    assert world.counters.segments_invalid == 1
    assert world.counters.segments_valid == 4


def test_that_from_mission_reads_the_zone_and_the_cylinders():
    from rrtapf_flight.mission import Box, Mission, Obstacle, Uav

    mission = Mission(
        name="m",
        source_path="m.yaml",
        zone=Box(0, 2, 0, 3),
        goal_m=(1.0, 1.0),
        safe_zone=Box(0.5, 1.5, 0.5, 1.5),
        uavs=(Uav("cf1", "udp://127.0.0.1:19850", (0.1, 0.1, 0.5)),),
        obstacles=(Obstacle((1.0, 2.0), 0.2), Obstacle((0.5, 0.5), 0.1, 1.0)),
    )
    world = World2D.from_mission(mission)
    assert (world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m) == (0, 2, 0, 3)
    assert world.centers_m.tolist() == [[1.0, 2.0], [0.5, 0.5]]
    assert world.radii_m.tolist() == [0.2, 0.1]
