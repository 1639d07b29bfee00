"""``rrtapf plan MISSION [--seed N] [--json] [--plot FILE.png]``: plan and smooth every UAV's path.

Prints, per UAV, the RRT node count, the iterations used, the raw and smoothed path lengths, the
smallest clearance of the smoothed path and the planning time. ``--json`` prints the same as one
JSON document, with the raw and smoothed path points in metres. For a random-layout scenario
(``missions/paper-low.yaml``: no UAVs, a ``random_layout``) the seed first draws the robots and
obstacles, as in the paper's Section III-A.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from rrtapf_flight.commands import args as arg_types
from rrtapf_flight.errors import UsageError
from rrtapf_flight.planning.plan import UavPlan, plan_paths
from rrtapf_flight.planning.random_map import random_scenario
from rrtapf_flight.planning.world import World2D


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "plan",
        help="plan and smooth each UAV's path (RRT + Catmull-Rom), print figures",
        description="Plan each UAV's path with RRT (eqs. 1-2), smooth it with Catmull-Rom "
        "(eq. 3) keeping the clearance, and print per UAV the tree size, iterations, lengths, "
        "minimum clearance and planning time.",
    )
    parser.add_argument("mission", metavar="MISSION", help="mission YAML file")
    parser.add_argument(
        "--seed",
        type=arg_types.non_negative_int,
        default=None,
        help="random seed (default: the mission's seed)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        type=arg_types.image_file,
        help="draw zone, obstacles, trees and paths to this PNG (matplotlib)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rrtapf_flight.mission import load_mission

    if args.plot is not None:
        from rrtapf_flight.plots.plan_plot import require_matplotlib

        if not args.plot.lower().endswith(".png"):
            raise UsageError(f"--plot {args.plot}: the figure is written as PNG, name it *.png")
        require_matplotlib()
    mission = load_mission(args.mission)
    seed = mission.seed if args.seed is None else int(args.seed)
    ids, starts, world = planning_problem(mission, seed)
    plans = plan_paths(
        ids,
        starts,
        np.asarray(mission.goal_m, dtype=float),
        world,
        mission.planner,
        mission.smoothing,
        seed,
    )
    if args.plot is not None:
        from rrtapf_flight.plots.plan_plot import plot_plans

        plot_plans(
            args.plot,
            world,
            mission.goal_m,
            plans,
            mission.planner.clearance_m,
            safe_zone=mission.safe_zone,
            title=f"{mission.name}, seed {seed}",
        )
    loads = _radio_budget(mission)
    if args.json:
        document = report(mission, seed, plans, args.plot)
        document["radio_budget"] = [load.as_dict() for load in loads]
        json.dump(document, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(format_table(mission, seed, plans, args.plot))
        for load in loads:
            sys.stdout.write(f"radio budget: {load.line()}\n")
    return 0


def _radio_budget(mission: Any) -> list[Any]:
    from rrtapf_flight.runner.flight import radio_budget

    return radio_budget(mission, [u.uri for u in mission.uavs]) if mission.uavs else []


def planning_problem(mission: Any, seed: int) -> tuple[list[str], np.ndarray, World2D]:
    """UAV ids, (N, 2) starts and the world: the mission's own, or a draw of its random layout."""
    if mission.uavs or mission.random_layout is None:
        return (
            [u.id for u in mission.uavs],
            mission.starts_m()[:, :2],
            World2D.from_mission(mission),
        )
    starts, centers, radii = random_scenario(mission, np.random.default_rng(seed))
    zone = mission.zone
    world = World2D(zone.x_min_m, zone.x_max_m, zone.y_min_m, zone.y_max_m, centers, radii)
    return [f"r{k + 1}" for k in range(starts.shape[0])], starts, world


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def plan_record(plan: UavPlan) -> dict[str, Any]:
    """One UAV's figures and paths, JSON-ready (metres, seconds)."""
    return {
        "id": plan.uav_id,
        "status": plan.status.name.lower(),
        "nodes": int(plan.nodes_m.shape[0]),
        "iterations": int(plan.iterations),
        "raw_length_m": float(plan.raw_length_m),
        "smooth_length_m": float(plan.smooth_length_m),
        "min_clearance_m": _finite(plan.min_clearance_m),
        "planning_time_s": float(plan.planning_time_s),
        "raw_path_m": np.asarray(plan.raw_path_m, dtype=float).tolist(),
        "smooth_path_m": np.asarray(plan.smooth_path_m, dtype=float).tolist(),
    }


def report(mission: Any, seed: int, plans: list[UavPlan], plot: str | None) -> dict[str, Any]:
    """The ``--json`` document."""
    p = mission.planner
    return {
        "mission": mission.name,
        "source": mission.source_path,
        "seed": seed,
        "planner": {
            "step_m": p.step_m,
            "max_iterations": p.max_iterations,
            "goal_bias": p.goal_bias,
            "clearance_m": p.clearance_m,
        },
        "spacing_m": mission.smoothing.spacing_m,
        "plot": plot,
        "uavs": [plan_record(plan) for plan in plans],
    }


def format_table(mission: Any, seed: int, plans: list[UavPlan], plot: str | None) -> str:
    """The human-readable report: one row per UAV, lengths in metres."""
    p = mission.planner
    lines = [
        f"mission {mission.name} ({mission.source_path}), seed {seed}: step {p.step_m:g} m, "
        f"budget {p.max_iterations} iterations, goal bias {p.goal_bias:g}, "
        f"clearance {p.clearance_m:g} m",
        f"{'uav':<8}{'nodes':>7}{'iterations':>12}{'raw length':>13}{'smoothed':>11}"
        f"{'min clearance':>15}{'time':>10}",
    ]
    for plan in plans:
        clearance = (
            f"{plan.min_clearance_m:.3f} m"
            if math.isfinite(plan.min_clearance_m)
            else "no obstacles"
        )
        lines.append(
            f"{plan.uav_id:<8}{plan.nodes_m.shape[0]:>7}{plan.iterations:>12}"
            f"{plan.raw_length_m:>11.3f} m{plan.smooth_length_m:>9.3f} m{clearance:>15}"
            f"{plan.planning_time_s * 1e3:>7.2f} ms"
        )
    if not plans:
        lines.append("(the mission has no UAVs)")
    if plot is not None:
        lines.append(f"plot written to {plot}")
    return "\n".join(lines) + "\n"
