"""RRT-Connect (``planner.algorithm: rrt-connect``): valid paths, statuses, seeds, and fewer
iterations than the RRT on the same cluttered maps."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planning_worlds import TABLE3_GOAL, TABLE3_RRT, TABLE3_STARTS, random_world, table3_world
from test_planning_rrt import PAPER_RRT, assert_valid_path

from rrtapf_flight.planning.rrt import PlannerStatus, _Tree, plan_rrt
from rrtapf_flight.planning.rrt_connect import _connect, plan_rrt_connect
from rrtapf_flight.planning.world import World2D

CONNECT = replace(PAPER_RRT, algorithm="rrt-connect")


@pytest.mark.parametrize("seed", range(20))
def test_that_every_table3_path_is_collision_free_from_start_to_goal(seed):
    world = table3_world()
    params = replace(TABLE3_RRT, algorithm="rrt-connect")
    for start in TABLE3_STARTS:
        result = plan_rrt_connect(start, TABLE3_GOAL, world, params, np.random.default_rng(seed))
        assert_valid_path(result, world, start, TABLE3_GOAL, params)


def test_that_random_maps_are_solved_in_fewer_iterations_than_the_rrt_needs():
    goal = np.array([85.0, 85.0])
    connect_its, rrt_its, solved = [], [], 0
    for seed in range(12):
        world, starts = random_world(seed)
        for start in starts:
            result = plan_rrt_connect(start, goal, world, CONNECT, np.random.default_rng(seed))
            assert result.status in (PlannerStatus.EXACT_SOLUTION, PlannerStatus.TIMEOUT)
            if not result.solved:
                continue
            solved += 1
            assert_valid_path(result, world, start, goal, CONNECT)
            rrt = plan_rrt(start, goal, world, PAPER_RRT, np.random.default_rng(seed))
            if rrt.solved:
                connect_its.append(result.iterations)
                rrt_its.append(rrt.iterations)
    assert solved >= 30 and len(rrt_its) >= 25
    assert np.median(connect_its) < 0.5 * np.median(rrt_its)


def test_that_the_same_seed_gives_the_same_path_and_another_seed_another():
    world, starts = random_world(3)
    goal = np.array([85.0, 85.0])
    a = plan_rrt_connect(starts[0], goal, world, CONNECT, np.random.default_rng(1))
    b = plan_rrt_connect(starts[0], goal, world, CONNECT, np.random.default_rng(1))
    c = plan_rrt_connect(starts[0], goal, world, CONNECT, np.random.default_rng(2))
    assert np.array_equal(a.path_m, b.path_m) and not np.array_equal(a.path_m, c.path_m)


def test_that_a_blocked_start_or_goal_and_a_walled_goal_get_their_status():
    world = World2D(0.0, 10.0, 0.0, 10.0, np.array([[5.0, 5.0]]), np.array([1.0]))
    params = replace(CONNECT, step_m=0.5, clearance_m=0.2, max_iterations=300)
    rng = np.random.default_rng(0)
    assert (
        plan_rrt_connect((5.0, 5.0), (9, 9), world, params, rng).status
        is PlannerStatus.INVALID_START
    )
    assert (
        plan_rrt_connect((1, 1), (5.5, 5.0), world, params, rng).status
        is PlannerStatus.INVALID_GOAL
    )
    ring = np.array(
        [
            [5 + 2.2 * np.cos(a), 5 + 2.2 * np.sin(a)]
            for a in np.linspace(0, 2 * np.pi, 24, endpoint=False)
        ]
    )
    walled = World2D(0.0, 10.0, 0.0, 10.0, ring, np.full(24, 0.45))
    result = plan_rrt_connect((1, 1), (5.0, 5.0), walled, params, rng)
    assert result.status is PlannerStatus.TIMEOUT and result.iterations == 300


def test_that_a_start_next_to_the_goal_is_one_segment():
    world = table3_world()
    result = plan_rrt_connect(
        np.array([1.68, 1.7]), TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(0)
    )
    assert result.solved and result.iterations == 0
    assert result.path_m.tolist() == [[1.68, 1.7], [1.7, 1.7]]


def test_that_a_mission_can_choose_it(tmp_path):
    from pathlib import Path

    from rrtapf_flight.mission import load_mission
    from rrtapf_flight.planning.plan import plan_mission

    table3 = Path(__file__).resolve().parents[2] / "missions" / "table3.yaml"
    source = table3.read_text().replace("planner: {", "planner: {algorithm: rrt-connect, ")
    path = tmp_path / "connect.yaml"
    path.write_text(source)
    mission = load_mission(str(path))
    assert mission.planner.algorithm == "rrt-connect"
    plans = plan_mission(mission)
    assert all(p.status is PlannerStatus.EXACT_SOLUTION for p in plans)


def _connect_by_steps(tree, qx, qy, step, world, margin):
    """CONNECT as the paper's loop would write it: from the nearest node (brute force), one
    eq. 1 step at a time towards the point, each step tested with the exact segment test."""
    nodes = tree.nodes[: tree.n]
    near = int(np.argmin(np.hypot(nodes[:, 0] - qx, nodes[:, 1] - qy)))
    here = nodes[near].copy()
    target = np.array([qx, qy])
    if np.array_equal(here, target):
        return near
    start, direction = here.copy(), (target - here) / np.linalg.norm(target - here)
    k = 0
    while True:
        k += 1
        nxt = start + k * step * direction
        if np.linalg.norm(nxt - start) >= np.linalg.norm(target - start):
            nxt = target
        if not world.segment_is_free(here, nxt, margin):
            return None
        tree.add(float(nxt[0]), float(nxt[1]), near)
        near, here = tree.n - 1, nxt
        if np.array_equal(nxt, target):
            return near


@pytest.mark.parametrize("count", [3, 20, 80])
def test_that_connect_adds_the_nodes_that_stepping_with_a_test_per_step_adds(count):
    world, _ = random_world(count, obstacles=count)
    margin, step = 1.0, 1.0
    rng = np.random.default_rng(count)
    zone = (world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m)
    outcomes = {"reached": 0, "blocked": 0}
    for _ in range(60):
        free = rng.uniform(0, 100, (40, 2))
        free = free[world.clearance(free) >= margin][:8]
        ours, theirs = _Tree(*free[0]), _Tree(*free[0])
        for x, y in free[1:]:
            ours.add(x, y, 0)
            theirs.add(x, y, 0)
        qx, qy = rng.uniform(0, 100, 2)
        lower = [0.0] * ours.n
        got = _connect(ours, lower, qx, qy, step, zone, world, margin)
        want = _connect_by_steps(theirs, qx, qy, step, world, margin)
        assert (got is None) == (want is None)
        assert ours.n == theirs.n == len(lower)
        np.testing.assert_allclose(ours.nodes[: ours.n], theirs.nodes[: theirs.n], atol=1e-9)
        np.testing.assert_array_equal(ours.parents[: ours.n], theirs.parents[: theirs.n])
        outcomes["blocked" if got is None else "reached"] += 1
    assert min(outcomes.values()) > 0


@pytest.mark.parametrize("size", [1, 24, 25, 600, 4096, 4097, 9000])  # each way it can go
def test_that_the_nearest_node_of_one_query_is_the_brute_force_one(size):
    rng = np.random.default_rng(size)
    points = rng.uniform(0, 100, (size, 2))
    tree = _Tree(*points[0])
    for x, y in points[1:]:
        tree.add(x, y, 0)
    tree.nearest_one(50.0, 50.0)  # a large tree builds its k-d tree here
    later = rng.uniform(0, 100, (300, 2))  # nodes the k-d tree does not hold yet
    for x, y in later:
        tree.add(x, y, 0)
    points = np.vstack((points, later))
    for qx, qy in rng.uniform(-10, 110, (200, 2)):
        want = int(np.argmin(np.hypot(points[:, 0] - qx, points[:, 1] - qy)))
        got = tree.nearest_one(qx, qy)
        assert np.hypot(*(points[got] - (qx, qy))) == pytest.approx(
            np.hypot(*(points[want] - (qx, qy))), abs=1e-12
        )


def test_that_the_nearest_node_benchmark_prints_a_row_per_tree_size():
    from rrtapf_flight.bench.planner import nearest_costs

    lines = nearest_costs(sizes=(4, 40), calls=20).splitlines()
    assert [line.split()[0] for line in lines[1:]] == ["4", "40"]
