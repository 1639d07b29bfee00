"""The RRT's grid broad phase answers exactly what the plain segment test answers."""

from __future__ import annotations

import numpy as np
import pytest

from rrtapf_flight.planning.broadphase import ShortMotionChecker
from rrtapf_flight.planning.world import World2D


@pytest.mark.parametrize("count", [0, 3, 20, 200])
def test_that_short_motion_checks_agree_with_the_exact_segment_test(count):
    rng = np.random.default_rng(count)
    world = World2D(0, 100, 0, 100, rng.uniform(0, 100, (count, 2)), rng.uniform(0.5, 4, count))
    margin, reach = 1.0, 2.0
    checker = ShortMotionChecker(world, margin, reach)
    a = rng.uniform(0, 100, (3000, 2))
    angle = rng.uniform(0, 2 * np.pi, 3000)
    length = rng.uniform(0, reach, 3000)
    b = np.clip(a + length[:, None] * np.column_stack([np.cos(angle), np.sin(angle)]), 0, 100)
    length = np.hypot(*(b - a).T)
    expected = world.segment_clearances(a, b) >= margin
    clearance_b = world.clearance(b)
    for k in range(a.shape[0]):
        free, bound = checker.check(a[k, 0], a[k, 1], b[k, 0], b[k, 1], float(length[k]))
        assert free == expected[k]
        assert bound <= clearance_b[k] + 1e-9
    if count:
        assert 0 < expected.sum() < expected.size
    assert world.counters.segment_checks == a.shape[0]


@pytest.mark.parametrize("count", [0, 3, 20, 200])
def test_that_the_clearance_bound_of_a_point_is_exact_near_obstacles_and_never_above(count):
    rng = np.random.default_rng(100 + count)
    world = World2D(0, 100, 0, 100, rng.uniform(0, 100, (count, 2)), rng.uniform(0.5, 4, count))
    margin, reach = 1.0, 2.0
    checker = ShortMotionChecker(world, margin, reach)
    points = rng.uniform(0, 100, (2000, 2))
    exact = world.clearance(points)
    bounds = np.array([checker.clearance_bound(x, y) for x, y in points])
    assert np.all(bounds <= exact + 1e-12)
    near = exact < margin + reach  # within a motion's reach of a ring: a candidate, exact
    np.testing.assert_allclose(bounds[near], exact[near], rtol=0, atol=1e-12)
    if count:
        assert near.any()


def test_that_a_world_builds_its_motion_checker_once_per_margin_and_reach():
    world = World2D(0, 10, 0, 10, np.array([[5.0, 5.0]] * 6), np.full(6, 1.0))
    first = ShortMotionChecker.for_world(world, 1.0, 0.5)
    assert ShortMotionChecker.for_world(world, 1.0, 0.5) is first
    assert ShortMotionChecker.for_world(world, 0.5, 0.5) is not first
    assert ShortMotionChecker.for_world(world, 1.0, 0.25) is not first
    other = World2D(0, 10, 0, 10, np.array([[5.0, 5.0]] * 6), np.full(6, 1.0))
    assert ShortMotionChecker.for_world(other, 1.0, 0.5) is not first
