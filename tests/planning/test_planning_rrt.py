"""Properties of the RRT over many seeds, and its statuses."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planning_worlds import (
    TABLE3_GOAL,
    TABLE3_RRT,
    TABLE3_STARTS,
    inside_zone,
    random_world,
    sampled_clearance,
    table3_world,
)

from rrtapf_flight.params.planning import RrtParams
from rrtapf_flight.planning.rrt import PlannerStatus, nearest_node, plan_rrt, steer
from rrtapf_flight.planning.world import World2D

PAPER_RRT = RrtParams(step_m=1.0, max_iterations=1000, goal_bias=0.1, clearance_m=1.0)


def assert_valid_path(result, world, start, goal, params):
    path = result.path_m
    assert result.status is PlannerStatus.EXACT_SOLUTION
    assert np.array_equal(path[0], start)
    assert np.array_equal(path[-1], goal)
    assert inside_zone(world, path)
    assert world.segments_are_free(path[:-1], path[1:], params.clearance_m).all()
    assert sampled_clearance(world, path) >= params.clearance_m - 1e-9
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(steps <= params.step_m * (1 + 1e-12))
    assert np.all(steps > 0)


@pytest.mark.parametrize("seed", range(40))
def test_that_every_table3_path_is_collision_free_inside_the_zone_from_start_to_goal(seed):
    world = table3_world()
    for start in TABLE3_STARTS:
        result = plan_rrt(start, TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(seed))
        assert_valid_path(result, world, start, TABLE3_GOAL, TABLE3_RRT)
        assert 0 < result.iterations <= TABLE3_RRT.max_iterations


def test_that_every_path_on_a_random_paper_map_keeps_the_clearance():
    """A timeout is allowed (rare: the benchmark reports the rate); a test that every plan
    times out would pass is not, so most must succeed."""
    goal = np.array([85.0, 85.0])
    solved = attempts = 0
    for seed in range(15):
        world, starts = random_world(seed)
        for start in starts:
            attempts += 1
            result = plan_rrt(start, goal, world, PAPER_RRT, np.random.default_rng(seed))
            if result.status is PlannerStatus.TIMEOUT:
                continue
            solved += 1
            assert_valid_path(result, world, start, goal, PAPER_RRT)
    assert solved >= 0.9 * attempts, (solved, attempts)


def test_that_the_tree_itself_is_a_valid_rrt():
    world = table3_world()
    result = plan_rrt(TABLE3_STARTS[0], TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(3))
    nodes, parents = result.nodes_m, result.parents
    assert parents[0] == -1
    child = np.arange(1, nodes.shape[0])
    assert np.all(parents[child] < child)
    edges = np.hypot(*(nodes[child] - nodes[parents[child]]).T)
    assert np.all(edges <= TABLE3_RRT.step_m * (1 + 1e-12))
    assert world.segments_are_free(nodes[parents[child]], nodes[child], 0.08).all()
    assert result.nodes_m.shape[0] <= result.iterations + 2


def test_that_the_same_seed_gives_the_same_tree_and_another_seed_another():
    world = table3_world()
    a = plan_rrt(TABLE3_STARTS[1], TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(11))
    b = plan_rrt(TABLE3_STARTS[1], TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(11))
    c = plan_rrt(TABLE3_STARTS[1], TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(12))
    assert np.array_equal(a.path_m, b.path_m) and np.array_equal(a.nodes_m, b.nodes_m)
    assert a.iterations == b.iterations
    assert not np.array_equal(a.path_m, c.path_m)


def test_that_without_goal_bias_the_search_is_still_valid_when_it_succeeds():
    world = table3_world()
    params = replace(TABLE3_RRT, goal_bias=0.0)
    solved = 0
    for seed in range(10):
        result = plan_rrt(TABLE3_STARTS[0], TABLE3_GOAL, world, params, np.random.default_rng(seed))
        if result.solved:
            solved += 1
            assert_valid_path(result, world, TABLE3_STARTS[0], TABLE3_GOAL, params)
            # Without the goal bias the goal is reached from a node within one step.
            assert np.hypot(*(result.path_m[-1] - result.path_m[-2])) <= params.step_m
    assert solved > 0


def test_that_a_goal_walled_in_by_obstacles_times_out_without_raising():
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.column_stack([1.5 + 0.3 * np.cos(angles), 1.5 + 0.3 * np.sin(angles)])
    world = World2D(0, 2, 0, 2, ring, np.full(24, 0.05))
    params = replace(TABLE3_RRT, max_iterations=300)
    result = plan_rrt(
        np.array([0.2, 0.2]), np.array([1.5, 1.5]), world, params, np.random.default_rng(0)
    )
    assert result.status is PlannerStatus.TIMEOUT
    assert result.path_m.shape == (0, 2)
    assert result.iterations == 300
    assert result.nodes_m.shape[0] > 10


def test_that_a_start_within_the_clearance_of_an_obstacle_is_an_invalid_start():
    world = table3_world()
    # 0.15 m from the centre of the pole at (0.8, 0.8): 5 cm from its surface, margin 8 cm
    result = plan_rrt(
        np.array([0.95, 0.8]), TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(0)
    )
    assert result.status is PlannerStatus.INVALID_START
    assert result.iterations == 0


def test_that_a_goal_outside_the_zone_is_an_invalid_goal():
    world = table3_world()
    result = plan_rrt(
        TABLE3_STARTS[0], np.array([2.5, 1.0]), world, TABLE3_RRT, np.random.default_rng(0)
    )
    assert result.status is PlannerStatus.INVALID_GOAL


def test_that_a_start_in_sight_of_a_goal_one_step_away_needs_no_iteration():
    world = table3_world()
    result = plan_rrt(
        np.array([1.68, 1.7]), TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(0)
    )
    assert result.solved and result.iterations == 0
    assert result.path_m.tolist() == [[1.68, 1.7], [1.7, 1.7]]


def test_that_the_broad_phase_saves_segment_tests_without_changing_validity():
    world = table3_world()
    result = plan_rrt(TABLE3_STARTS[2], TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(5))
    assert result.solved
    assert 0 < result.segment_checks < result.iterations


def reference_rrt(start, goal, world, params, seed):
    """The paper's loop written plainly with the eq. 1 and eq. 2 helpers (no speed tricks)."""
    draws = np.random.default_rng(seed).random((params.max_iterations, 3))
    lo = np.array([world.x_min_m, world.y_min_m])
    span = np.array([world.x_max_m - world.x_min_m, world.y_max_m - world.y_min_m])
    nodes = np.empty((params.max_iterations + 2, 2))
    nodes[0] = start
    parents, n = [-1], 1
    for it in range(params.max_iterations):
        q = goal if draws[it, 0] < params.goal_bias else lo + span * draws[it, 1:]
        i = nearest_node(nodes[:n], q)
        if np.array_equal(nodes[i], q):
            continue
        new = steer(nodes[i], q, params.step_m)
        if not world.segment_is_free(nodes[i], new, params.clearance_m):
            continue
        nodes[n] = new
        parents.append(i)
        n += 1
        if np.hypot(*(goal - new)) <= params.step_m and world.segment_is_free(
            new, goal, params.clearance_m
        ):
            if not np.array_equal(new, goal):
                nodes[n] = goal
                parents.append(n - 1)
                n += 1
            return nodes[:n], np.array(parents), it + 1
    return nodes[:n], np.array(parents), params.max_iterations


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("bias", [0.0, 0.1])
def test_that_the_fast_rrt_grows_exactly_the_tree_of_the_plain_eq1_eq2_loop(seed, bias):
    world, starts = random_world(seed)
    params = replace(PAPER_RRT, goal_bias=bias)
    goal = np.array([85.0, 85.0])
    result = plan_rrt(starts[0], goal, world, params, np.random.default_rng(seed))
    nodes, parents, iterations = reference_rrt(starts[0], goal, world, params, seed)
    assert result.iterations == iterations
    assert np.array_equal(result.parents, parents)
    assert np.allclose(result.nodes_m, nodes, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("seed", "iterations"), [(1, 2500), (2, 5000)])
def test_that_a_tree_of_thousands_of_nodes_is_still_exactly_the_plain_loops(seed, iterations):
    """Past the k-d tree's rebuilds and the arrays' doublings: the goal far behind the
    obstacles, no goal bias, a half step."""
    world, _ = random_world(seed)
    params = replace(PAPER_RRT, max_iterations=iterations, goal_bias=0.0, step_m=0.5)
    start, goal = np.array([2.0, 2.0]), np.array([98.0, 98.0])
    assert world.is_free(start, 1.0) and world.is_free(goal, 1.0)
    result = plan_rrt(start, goal, world, params, np.random.default_rng(seed))
    nodes, parents, used = reference_rrt(start, goal, world, params, seed)
    assert len(nodes) > 1000 and result.iterations == used
    assert np.array_equal(result.parents, parents)
    assert np.allclose(result.nodes_m, nodes, rtol=0, atol=1e-12)
