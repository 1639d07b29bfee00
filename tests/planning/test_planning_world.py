"""World2D: point clearance, the exact segment test, zone containment, counters."""

from __future__ import annotations

import numpy as np
import pytest
from planning_worlds import sampled_clearance

from rrtapf_flight.planning.world import CheckCounters, World2D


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


# ---- what mutation testing (tools/mutate.py --only planning/world.py) found untested


def test_that_every_kind_of_check_is_counted_once_and_reset_to_zero():
    assert CheckCounters() == CheckCounters(0, 0, 0, 0)
    world = unit_circle_world()
    assert world.is_free(np.array([5.0, 5.0]))
    assert world.counters.point_checks == 1
    assert not world.segment_is_free(np.array([-11.0, 0.0]), np.array([5.0, 5.0]))  # leaves
    assert not world.segment_is_free(np.array([-5.0, 0.0]), np.array([5.0, 0.0]))  # crosses
    assert world.segment_is_free(np.array([-5.0, 5.0]), np.array([5.0, 5.0]))
    c = world.counters
    assert (c.point_checks, c.segment_checks, c.segments_valid, c.segments_invalid) == (1, 3, 1, 2)
    c.reset()
    assert c == CheckCounters()
    assert "counters" not in repr(world)  # benchmark state, not part of the world


def test_that_checks_without_a_margin_use_none():
    world = unit_circle_world()
    assert world.is_free(np.array([1.5, 0.0]))  # 0.5 m from the surface
    assert world.segment_is_free(np.array([1.5, -5.0]), np.array([1.5, 5.0]))
    assert world.segments_are_free(np.array([[1.5, -5.0]]), np.array([[1.5, 5.0]])).all()


@pytest.mark.parametrize(
    "zone", [(0.0, 1.0, 1.0, 1.0), (0.0, 1.0, 2.0, 1.0), (1.0, 1.0, 0.0, 1.0), (2.0, 1.0, 0.0, 1.0)]
)
def test_that_a_zone_empty_along_either_axis_is_refused(zone):
    with pytest.raises(ValueError, match="empty"):
        World2D(*zone)


def test_that_a_zero_length_segment_is_the_test_of_its_point():
    world = unit_circle_world()
    point = np.array([1.25, 0.0])
    assert world.segment_is_free(point, point, 0.25)
    assert not world.segment_is_free(point, point, 0.5)
    assert world.path_clearance(np.array([point, point])) == pytest.approx(0.25)


EXACT_CIRCLES = [(1, 1.0), (40, 1.0)]
"""(number of circles, the first one's radius): few circles take the scalar loop, many the
vectorised path; the extra circles stand far away."""


@pytest.mark.parametrize("count, _", EXACT_CIRCLES)
def test_that_a_segment_exactly_at_the_margin_is_free_on_both_paths(count, _):
    far = [[50.0 + 3.0 * k, 50.0] for k in range(count - 1)]
    world = World2D(
        -10.0, 100.0, -10.0, 100.0, np.array([[1.0, 1.0], *far]), np.array([0.25] * count)
    )
    a, b = np.array([0.5, 1.5]), np.array([1.5, 1.5])  # 0.5 from the centre: 0.25 from the surface
    assert world.segment_is_free(a, b, 0.25)
    assert not world.segment_is_free(a, b, 0.25 + 2**-20)


def test_that_a_paths_clearance_counts_its_segments_and_a_single_point():
    world = unit_circle_world()
    assert world.path_clearance(np.array([[3.0, 0.0]])) == pytest.approx(2.0)
    through = np.array([[-5.0, 1.5], [5.0, 1.5]])  # far ends, the middle 0.5 m from the surface
    assert world.path_clearance(through) == pytest.approx(0.5)


def test_that_a_point_exactly_at_the_margin_is_free_and_so_are_segments_checked_together():
    world = unit_circle_world()
    assert world.is_free(np.array([1.25, 0.0]), 0.25)  # clearance exactly 0.25
    assert not world.is_free(np.array([1.25, 0.0]), 0.25 + 2**-20)
    a, b = np.array([[1.25, -5.0]]), np.array([[1.25, 5.0]])
    assert world.segments_are_free(a, b, 0.25).all()
    assert not world.segments_are_free(a, b, 0.25 + 2**-20).any()


def test_that_segments_may_start_and_end_on_the_zones_edges():
    world = World2D(0.0, 4.0, 10.0, 14.0)
    assert world.segment_is_free(np.array([0.0, 10.0]), np.array([4.0, 14.0]))
    assert world.segment_is_free(np.array([4.0, 14.0]), np.array([0.0, 10.0]))
    assert not world.segment_is_free(np.array([-(2**-20), 10.0]), np.array([4.0, 14.0]))


def test_that_containment_looks_at_each_coordinate_against_its_own_axis():
    world = World2D(0.0, 1.0, 5.0, 6.0)  # x in [0, 1], y in [5, 6]: the ranges do not overlap
    inside = np.array([[0.5, 5.5], [0.0, 5.0], [1.0, 6.0]])
    outside = np.array([[-1.0, 5.5], [2.0, 5.5], [0.5, 4.0], [0.5, 7.0], [5.5, 0.5]])
    assert world.contains(inside).all()
    assert not world.contains(outside).any()


def test_that_the_obstacle_arrays_are_read_only_and_mismatches_are_named():
    world = unit_circle_world()
    with pytest.raises(ValueError):
        world.centers_m[0, 0] = 5.0
    with pytest.raises(ValueError):
        world.radii_m[0] = 5.0
    with pytest.raises(ValueError, match="^3 obstacle centres but 1 radii$"):
        World2D(0, 1, 0, 1, np.array([[0.2, 0.2], [0.5, 0.5], [0.7, 0.7]]), np.array([0.1]))


# ---- segment_free_fraction: how far a motion stays clear (RRT-Connect's connect)


def _free_fraction_by_bisection(world, a, b, margin):
    """The same answer by the exact segment test and bisection (independent of the quadratic)."""
    if world.segment_clearances(a[None], b[None])[0] >= margin:
        return 1.0
    if world.clearance(a[None])[0] < margin:
        return 0.0
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if world.segment_clearances(a[None], (a + mid * (b - a))[None])[0] >= margin:
            lo = mid
        else:
            hi = mid
    return lo


@pytest.mark.parametrize("count", [1, 5, 32, 33, 120])  # both sides of the Python-loop limit
def test_that_the_free_fraction_of_a_motion_matches_bisection_with_the_exact_test(count):
    rng = np.random.default_rng(count)
    world = World2D(0, 100, 0, 100, rng.uniform(0, 100, (count, 2)), rng.uniform(0.5, 4, count))
    margin = 1.0
    partly = 0
    for _ in range(300):
        a, b = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        got = world.segment_free_fraction(a[0], a[1], b[0], b[1], margin)
        want = _free_fraction_by_bisection(world, a, b, margin)
        assert got == pytest.approx(want, abs=1e-9), (a, b)
        assert (got == 1.0) == world.segment_is_free(a, b, margin)
        partly += 0.0 < got < 1.0
    assert partly > 0  # the test saw motions stopped part way


@pytest.mark.parametrize("count", [1, 40])
def test_that_the_free_fraction_handles_a_start_inside_a_tangent_and_no_motion(count):
    centers = np.vstack([[[50.0, 50.0]], np.full((count - 1, 2), 5.0)])
    radii = np.concatenate([[4.0], np.full(count - 1, 0.5)])
    world = World2D(0, 100, 0, 100, centers, radii)
    margin = 1.0  # the ring around the first circle has radius 5
    assert world.segment_free_fraction(52.0, 50.0, 80.0, 50.0, margin) == 0.0  # starts inside
    assert world.segment_free_fraction(40.0, 45.0, 60.0, 45.0, margin) == 1.0  # tangent at y=45
    assert world.segment_free_fraction(40.0, 44.9, 60.0, 44.9, margin) == 1.0  # passes by
    assert world.segment_free_fraction(30.0, 50.0, 30.0, 50.0, margin) == 1.0  # no motion
    assert world.segment_free_fraction(60.0, 50.0, 80.0, 50.0, margin) == 1.0  # moving away
    # straight at it: free up to the ring, 20 - 5 = 15 of the 30 units
    assert world.segment_free_fraction(30.0, 50.0, 60.0, 50.0, margin) == pytest.approx(0.5)
    # the start exactly on the ring, moving in: nothing of the motion is free
    assert world.segment_free_fraction(45.0, 50.0, 60.0, 50.0, margin) == 0.0
    # exactly on the ring, moving away: all of it is free
    assert world.segment_free_fraction(45.0, 50.0, 30.0, 50.0, margin) == 1.0
    # a short motion away from a ring close by (the quadratic's roots both negative)
    assert world.segment_free_fraction(56.0, 50.0, 56.1, 50.0, margin) == 1.0
    # grazing: 0.000125 into the ring (a discriminant below 1) still stops the motion
    grazing = world.segment_free_fraction(40.0, 45.000125, 60.0, 45.000125, margin)
    assert 0.49 < grazing < 0.51
    # no margin by default: a motion 0.5 clear of the surface is free, with the margin it is not
    assert world.segment_free_fraction(40.0, 45.5, 60.0, 45.5) == 1.0
    assert world.segment_free_fraction(40.0, 45.5, 60.0, 45.5, margin) < 1.0
    counted = world.counters.segment_checks
    world.segment_free_fraction(0.0, 0.0, 1.0, 1.0, margin)
    assert world.counters.segment_checks == counted + 1
