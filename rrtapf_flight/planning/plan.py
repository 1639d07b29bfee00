"""Plan every UAV of a mission: RRT (eqs. 1-2), then Catmull-Rom smoothing (eq. 3).

Deterministic for a seed: the seed's ``np.random.SeedSequence`` is spawned into one child per
UAV (in the mission's UAV order), so each UAV's path depends only on the seed and its position
in the list, never on the other UAVs. Only ``planning_time_s`` (perf_counter around the pure
calls, for reporting) differs between two runs.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rrtapf_flight.errors import PlanningError
from rrtapf_flight.params.planning import RrtParams, SmoothingParams
from rrtapf_flight.planning.reachability import cut_off
from rrtapf_flight.planning.rrt import PlannerStatus, RrtResult, plan_rrt
from rrtapf_flight.planning.rrt_connect import plan_rrt_connect
from rrtapf_flight.planning.spline import path_length, smooth_path
from rrtapf_flight.planning.world import World2D


@dataclass(frozen=True, eq=False)
class UavPlan:
    """One UAV's planned (raw RRT) and smoothed path, with the figures ``rrtapf plan`` prints."""

    uav_id: str
    status: PlannerStatus
    raw_path_m: np.ndarray
    """(K, 2) RRT path, start first, goal last."""
    smooth_path_m: np.ndarray
    """(P, 2) smoothed, arc-length resampled path, start first, goal last."""
    nodes_m: np.ndarray
    """(n, 2) RRT tree nodes."""
    parents: np.ndarray
    """(n,) parent index of each tree node (-1: the root)."""
    iterations: int
    raw_length_m: float
    smooth_length_m: float
    min_clearance_m: float
    """Smallest distance of the smoothed polyline (segments included) to an obstacle surface;
    ``inf`` when there are no obstacles."""
    planning_time_s: float
    """Wall-clock time of RRT + smoothing (perf_counter); the only non-deterministic field."""


def plan_one(
    uav_id: str,
    start_m: np.ndarray,
    goal_m: np.ndarray,
    world: World2D,
    rrt: RrtParams,
    smoothing: SmoothingParams,
    rng: np.random.Generator,
) -> UavPlan:
    """RRT + smoothing for one UAV; raises :class:`PlanningError` naming the UAV on failure."""
    t0 = time.perf_counter()
    ends_free = world.is_free(start_m, rrt.clearance_m) and world.is_free(goal_m, rrt.clearance_m)
    if ends_free and cut_off(world, start_m, goal_m, rrt.clearance_m):
        raise PlanningError(
            f"{uav_id}: no path can join the start {_fmt(start_m)} to the goal {_fmt(goal_m)}: "
            f"the obstacles, grown by the clearance {rrt.clearance_m:g} m, cut them apart "
            "(found on a grid before planning)"
        )
    planner = plan_rrt_connect if rrt.algorithm == "rrt-connect" else plan_rrt
    result = planner(start_m, goal_m, world, rrt, rng)
    if result.status is not PlannerStatus.EXACT_SOLUTION:
        raise PlanningError(_failure_message(uav_id, result, start_m, goal_m, rrt))
    smooth = smooth_path(result.path_m, world, smoothing, rrt.clearance_m)
    elapsed = time.perf_counter() - t0
    return UavPlan(
        uav_id=uav_id,
        status=result.status,
        raw_path_m=result.path_m,
        smooth_path_m=smooth,
        nodes_m=result.nodes_m,
        parents=result.parents,
        iterations=result.iterations,
        raw_length_m=path_length(result.path_m),
        smooth_length_m=path_length(smooth),
        min_clearance_m=world.path_clearance(smooth),
        planning_time_s=elapsed,
    )


def plan_paths(
    uav_ids: Sequence[str],
    starts_m: np.ndarray,
    goal_m: np.ndarray,
    world: World2D,
    rrt: RrtParams,
    smoothing: SmoothingParams,
    seed: int,
) -> list[UavPlan]:
    """Plan each UAV from its start (row of the (N, 2) ``starts_m``) to the shared goal.

    UAV i draws from child i of ``np.random.SeedSequence(seed)``. Raises
    :class:`PlanningError` for the first UAV without a path, naming it.
    """
    starts = np.atleast_2d(np.asarray(starts_m, dtype=float))[:, :2]
    if starts.shape[0] != len(uav_ids):
        raise ValueError(f"{len(uav_ids)} UAV ids but {starts.shape[0]} start points")
    goal = np.asarray(goal_m, dtype=float).reshape(-1)[:2]
    children = np.random.SeedSequence(int(seed)).spawn(len(uav_ids))
    return [
        plan_one(uav_id, start, goal, world, rrt, smoothing, np.random.default_rng(child))
        for uav_id, start, child in zip(uav_ids, starts, children, strict=True)
    ]


def plan_mission(mission: Any, seed: int | None = None) -> list[UavPlan]:
    """Plan all UAVs of a loaded mission (seed: the argument, else the mission's own)."""
    return plan_paths(
        [u.id for u in mission.uavs],
        mission.starts_m()[:, :2],
        np.asarray(mission.goal_m, dtype=float),
        World2D.from_mission(mission),
        mission.planner,
        mission.smoothing,
        mission.seed if seed is None else seed,
    )


def _failure_message(
    uav_id: str, result: RrtResult, start_m: np.ndarray, goal_m: np.ndarray, rrt: RrtParams
) -> str:
    start = _fmt(start_m)
    goal = _fmt(goal_m)
    clearance = f"{rrt.clearance_m:g} m"
    if result.status is PlannerStatus.INVALID_START:
        return (
            f"{uav_id}: start {start} is outside the zone or within the clearance {clearance} "
            "of an obstacle"
        )
    if result.status is PlannerStatus.INVALID_GOAL:
        return (
            f"{uav_id}: goal {goal} is outside the zone or within the clearance {clearance} "
            "of an obstacle"
        )
    return (
        f"{uav_id}: no path to the goal within {result.iterations} iterations "
        f"(start {start}, goal {goal}, step {rrt.step_m:g} m, clearance {clearance}, "
        f"goal bias {rrt.goal_bias:g}; {result.nodes_m.shape[0]} tree nodes); "
        "try more iterations, a larger step or another seed"
    )


def _fmt(point: np.ndarray) -> str:
    p = np.asarray(point, dtype=float).reshape(-1)
    return "(" + ", ".join(f"{v:g}" for v in p[:2]) + ") m"
