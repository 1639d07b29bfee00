"""plan_paths / plan_mission: determinism per seed, one child RNG per UAV, errors naming the UAV."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planning_worlds import TABLE3_GOAL, TABLE3_RRT, TABLE3_STARTS, table3_world

from rrtapf_flight.errors import PlanningError
from rrtapf_flight.mission import Box, Mission, Obstacle, Uav
from rrtapf_flight.params.planning import SmoothingParams
from rrtapf_flight.planning.plan import plan_mission, plan_paths
from rrtapf_flight.planning.rrt import PlannerStatus, plan_rrt
from rrtapf_flight.planning.spline import path_length

IDS = ["cf1", "cf2", "cf3"]
SMOOTH = SmoothingParams(spacing_m=0.01)


def table3_mission(**changes) -> Mission:
    mission = Mission(
        name="table3",
        source_path="table3.yaml",
        zone=Box(0, 2, 0, 2, 0, 1.5),
        goal_m=(1.7, 1.7),
        safe_zone=Box(1.45, 1.95, 1.45, 1.95),
        uavs=tuple(
            Uav(i, f"udp://127.0.0.1:{19850 + k}", (*TABLE3_STARTS[k], 0.2 + 0.25 * k))
            for k, i in enumerate(IDS)
        ),
        obstacles=tuple(
            Obstacle((x, y), 0.1, 1.5) for x, y in [(0.8, 0.8), (1.0, 1.2), (1.3, 1.0)]
        ),
        planner=TABLE3_RRT,
        smoothing=SMOOTH,
        seed=1,
        units="cm",
    )
    return replace(mission, **changes)


def plans_equal(a, b) -> bool:
    return all(
        x.uav_id == y.uav_id
        and np.array_equal(x.raw_path_m, y.raw_path_m)
        and np.array_equal(x.smooth_path_m, y.smooth_path_m)
        and x.iterations == y.iterations
        and np.array_equal(x.nodes_m, y.nodes_m)
        for x, y in zip(a, b, strict=True)
    )


def test_that_the_same_seed_gives_the_same_plans_and_another_seed_other_plans():
    world = table3_world()
    a = plan_paths(IDS, TABLE3_STARTS, TABLE3_GOAL, world, TABLE3_RRT, SMOOTH, 7)
    b = plan_paths(IDS, TABLE3_STARTS, TABLE3_GOAL, world, TABLE3_RRT, SMOOTH, 7)
    c = plan_paths(IDS, TABLE3_STARTS, TABLE3_GOAL, world, TABLE3_RRT, SMOOTH, 8)
    assert plans_equal(a, b)
    assert not plans_equal(a, c)


def test_that_each_uav_draws_from_its_own_child_of_the_seed_sequence():
    world = table3_world()
    plans = plan_paths(IDS, TABLE3_STARTS, TABLE3_GOAL, world, TABLE3_RRT, SMOOTH, 5)
    children = np.random.SeedSequence(5).spawn(3)
    for k, plan in enumerate(plans):
        alone = plan_rrt(
            TABLE3_STARTS[k], TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(children[k])
        )
        assert np.array_equal(plan.raw_path_m, alone.path_m)
    # Different children, different paths, even from nearby starts.
    assert not np.array_equal(plans[0].raw_path_m, plans[1].raw_path_m)


def test_that_a_plan_reports_its_figures_consistently():
    plans = plan_mission(table3_mission())
    assert [p.uav_id for p in plans] == IDS
    for plan in plans:
        assert plan.status is PlannerStatus.EXACT_SOLUTION
        assert plan.raw_length_m == pytest.approx(path_length(plan.raw_path_m))
        assert plan.smooth_length_m == pytest.approx(path_length(plan.smooth_path_m))
        assert plan.smooth_length_m <= plan.raw_length_m
        assert plan.min_clearance_m >= TABLE3_RRT.clearance_m - 1e-12
        assert plan.nodes_m.shape[0] == plan.parents.shape[0]
        assert plan.planning_time_s > 0


def test_that_plan_mission_uses_the_mission_seed_unless_given_one():
    mission = table3_mission(seed=3)
    assert plans_equal(plan_mission(mission), plan_mission(mission, seed=3))
    assert not plans_equal(plan_mission(mission), plan_mission(mission, seed=4))


def test_that_a_uav_without_a_path_is_named_in_the_planning_error():
    mission = table3_mission(planner=replace(TABLE3_RRT, max_iterations=5))
    with pytest.raises(PlanningError, match=r"^cf1: no path to the goal within 5 iterations \("):
        plan_mission(mission)


def test_that_the_error_names_the_uav_that_failed_not_the_first_one():
    world = table3_world()
    starts = TABLE3_STARTS.copy()
    starts[1] = (0.8, 0.95)  # 5 cm from the surface of the pole at (0.8, 0.8): inside clearance
    with pytest.raises(
        PlanningError,
        match=r"^cf2: start \(0.8, 0.95\) m is outside the zone or "
        r"within the clearance 0.08 m",
    ):
        plan_paths(IDS, starts, TABLE3_GOAL, world, TABLE3_RRT, SMOOTH, 1)
