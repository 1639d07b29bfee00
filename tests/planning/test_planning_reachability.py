"""The grid test that a goal cannot be reached: sound (never says so when a path exists) and
quick where the RRT would spend its whole budget."""

from __future__ import annotations

import numpy as np
import pytest

from rrtapf_flight.errors import PlanningError
from rrtapf_flight.params.planning import RrtParams, SmoothingParams
from rrtapf_flight.planning.plan import plan_one
from rrtapf_flight.planning.reachability import cut_off
from rrtapf_flight.planning.rrt import PlannerStatus
from rrtapf_flight.planning.rrt_connect import plan_rrt_connect
from rrtapf_flight.planning.world import World2D

START = np.array([0.2, 0.2])
GOAL = np.array([1.5, 1.5])


def ring(count: int, gap_at: float | None = None) -> World2D:
    """Poles (radius 5 cm) on a 30 cm circle round the goal; ``gap_at``: one pole left out."""
    angles = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    if gap_at is not None:
        angles = np.delete(angles, int(np.argmin(np.abs(angles - gap_at))))
    centers = np.c_[GOAL[0] + 0.3 * np.cos(angles), GOAL[1] + 0.3 * np.sin(angles)]
    return World2D(0.0, 2.0, 0.0, 2.0, centers, np.full(len(angles), 0.05))


def test_that_a_goal_inside_a_closed_ring_is_refused_before_the_rrt_runs():
    world = ring(40)
    assert cut_off(world, START, GOAL, 0.05)
    rrt = RrtParams(max_iterations=100_000, goal_bias=0.0, clearance_m=0.05)
    with pytest.raises(PlanningError, match="cut them apart") as caught:
        plan_one("cf1", START, GOAL, world, rrt, SmoothingParams(), np.random.default_rng(0))
    assert "cf1" in str(caught.value)


def test_that_a_ring_with_a_gap_wide_enough_lets_the_planner_through():
    world = ring(12, gap_at=np.pi * 1.25)  # the gap faces the start
    assert not cut_off(world, START, GOAL, 0.05)
    rrt = RrtParams(max_iterations=20_000, clearance_m=0.05, algorithm="rrt-connect")
    plan = plan_one("cf1", START, GOAL, world, rrt, SmoothingParams(), np.random.default_rng(0))
    assert plan.raw_path_m.shape[0] >= 2


def test_that_a_goal_the_planner_reaches_is_never_called_cut_off():
    """Random crowded maps near the edge of passability: wherever RRT-Connect finds a path
    (so one exists), the grid test must not say there is none; the maps give both answers, so
    the test exercises both sides (54 reachable and 5 cut off of these 60)."""
    reached = cut = 0
    for seed in range(60):
        rng = np.random.default_rng(seed)
        count = int(rng.integers(10, 60))
        centers = rng.uniform(0.0, 2.0, (count, 2))
        radii = rng.uniform(0.03, 0.15, count)
        keep = (np.hypot(*(centers - START).T) > radii + 0.1) & (
            np.hypot(*(centers - GOAL).T) > radii + 0.1
        )
        world = World2D(0.0, 2.0, 0.0, 2.0, centers[keep], radii[keep])
        rrt = RrtParams(step_m=0.05, max_iterations=5000, clearance_m=0.05, algorithm="rrt-connect")
        result = plan_rrt_connect(START, GOAL, world, rrt, np.random.default_rng(seed))
        apart = cut_off(world, START, GOAL, 0.05)
        if result.status is PlannerStatus.EXACT_SOLUTION:
            assert not apart, seed
            reached += 1
        cut += apart
    assert reached >= 40 and cut >= 3, (reached, cut)
