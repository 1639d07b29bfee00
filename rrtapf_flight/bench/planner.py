"""Benchmark of the planner (RRT, eqs. 1-2, + Catmull-Rom smoothing, eq. 3).

``python -m rrtapf_flight.bench.planner [--repetitions N] [--json]`` prints, with medians and
p95 over N seeds (time.perf_counter around each call):

* RRT + smoothing for each Table III UAV (``missions/table3.yaml``, its own budget), and the
  planner's success rate there, with the mission's goal bias and with none (the paper);
* success rates and times on random 100 x 100 maps drawn from the ``random_layout`` of
  ``missions/paper-low.yaml`` (10 obstacles) and ``paper-high.yaml`` (20, and the same layout
  with 80), step 1, 1000 iterations, goal bias 0 and the mission's (0.1), and RRT-Connect;
* the same problems solved by a plain numpy RRT (what one writes first: the tree as a list,
  ``np.array(nodes)`` and ``np.linalg.norm`` each iteration, sampled collision checks), and by
  OMPL's RRT and RRTConnect with a Python validity checker when ``import ompl`` works (an
  optional comparison, never a dependency; it runs in a child process so that its bindings' exit
  noise stays there). Matched: the same maps, starts and goals, OMPL's range = our step, the
  same goal bias; different: OMPL checks motions by sampling states at its own resolution (1 %
  of the space's extent) where ours tests segments exactly, OMPL's goal region is a circle of
  one step (ours: within one step and the segment to the goal free), and OMPL stops on a time
  limit where ours stops on the iteration budget.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.params.planning import RrtParams
from rrtapf_flight.planning.random_map import random_scenario
from rrtapf_flight.planning.rrt import nearest_by_distance, nearest_by_loop, plan_rrt
from rrtapf_flight.planning.rrt_connect import plan_rrt_connect
from rrtapf_flight.planning.spline import smooth_path
from rrtapf_flight.planning.world import World2D

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
OMPL_TIME_LIMIT_S = 1.0


def _load(name: str) -> Any:
    """``missions/NAME.yaml``; ``NAME@K``: its random layout with K obstacles."""
    from rrtapf_flight.mission import load_mission

    name, _, obstacles = name.partition("@")
    mission = load_mission(str(MISSIONS / f"{name}.yaml"))
    if obstacles:
        mission = replace(
            mission, random_layout=replace(mission.random_layout, obstacles=int(obstacles))
        )
    return mission


CASES = (
    ("table3", "table3"),
    ("paper-low", "random 10 obstacles"),
    ("paper-high", "random 20 obstacles"),
    ("paper-high@80", "random 80 obstacles"),
)
"""(mission, label) of every planner case: Table III at its step, random 100 x 100 maps at
step 1 with 10, 20 and 80 obstacles."""


def problems(
    name: str, repetitions: int
) -> Iterator[tuple[int, str, np.random.Generator, np.ndarray, World2D]]:
    """(seed, robot id, its RNG, start, world) for each seed: the mission's UAVs or a layout.

    Robot k of seed s plans with child k of ``SeedSequence(s)``, as ``plan_paths`` does.
    """
    mission = _load(name)
    for seed in range(repetitions):
        if mission.uavs:
            world = World2D.from_mission(mission)
            children = np.random.SeedSequence(seed).spawn(len(mission.uavs))
            for uav, start, child in zip(
                mission.uavs, mission.starts_m()[:, :2], children, strict=True
            ):
                yield seed, uav.id, np.random.default_rng(child), start, world
        else:
            starts, centers, radii = random_scenario(mission, np.random.default_rng(seed))
            z = mission.zone
            world = World2D(z.x_min_m, z.x_max_m, z.y_min_m, z.y_max_m, centers, radii)
            children = np.random.SeedSequence(seed).spawn(starts.shape[0])
            for k, (start, child) in enumerate(zip(starts, children, strict=True)):
                yield seed, f"r{k + 1}", np.random.default_rng(child), start, world


def _stats(times_s: list[float]) -> tuple[float, float]:
    if not times_s:
        return math.nan, math.nan
    t = np.asarray(times_s) * 1e3
    return float(np.median(t)), float(np.percentile(t, 95))


def naive_rrt(
    start: np.ndarray,
    goal: np.ndarray,
    world: World2D,
    params: RrtParams,
    rng: np.random.Generator,
) -> tuple[bool, int]:
    """The RRT one writes first (for comparison only): same algorithm, no care for speed.

    Segment checks sample the segment every step/10 (not exact). Returns (solved, iterations).
    """
    lo = np.array([world.x_min_m, world.y_min_m])
    hi = np.array([world.x_max_m, world.y_max_m])
    nodes = [np.asarray(start, dtype=float)]
    parents = [-1]
    margin = params.clearance_m

    def free(a: np.ndarray, b: np.ndarray) -> bool:
        for t in np.linspace(0.0, 1.0, 11):
            p = a + t * (b - a)
            if np.min(np.linalg.norm(world.centers_m - p, axis=1) - world.radii_m) < margin:
                return False
        return True

    for it in range(params.max_iterations):
        q = goal if rng.random() < params.goal_bias else lo + rng.random(2) * (hi - lo)
        d = np.linalg.norm(np.array(nodes) - q, axis=1)
        i = int(np.argmin(d))
        if d[i] == 0.0:
            continue
        new = q if d[i] <= params.step_m else nodes[i] + params.step_m * (q - nodes[i]) / d[i]
        if not free(nodes[i], new):
            continue
        nodes.append(new)
        parents.append(i)
        if np.linalg.norm(goal - new) <= params.step_m and free(new, goal):
            return True, it + 1
    return False, params.max_iterations


def _ours(
    name: str, repetitions: int, goal_bias: float | None, smooth: bool, algorithm: str = "rrt"
) -> dict[str, Any]:
    mission = _load(name)
    params = mission.planner if goal_bias is None else replace(mission.planner, goal_bias=goal_bias)
    params = replace(params, algorithm=algorithm)
    planner = plan_rrt_connect if algorithm == "rrt-connect" else plan_rrt
    per_uav: dict[str, dict[str, list[float]]] = {}
    solved = total = 0
    iterations: list[int] = []
    for _seed, uav_id, rng, start, world in problems(name, repetitions):
        rec = per_uav.setdefault(uav_id, {"rrt": [], "smooth": [], "total": []})
        t0 = time.perf_counter()
        result = planner(start, np.asarray(mission.goal_m), world, params, rng)
        t1 = time.perf_counter()
        total += 1
        if not result.solved:
            continue
        solved += 1
        iterations.append(result.iterations)
        rec["rrt"].append(t1 - t0)
        if smooth:
            t2 = time.perf_counter()
            smooth_path(result.path_m, world, mission.smoothing, params.clearance_m)
            t3 = time.perf_counter()
            rec["smooth"].append(t3 - t2)
            rec["total"].append(t3 - t2 + t1 - t0)
    return {
        "per_uav": per_uav,
        "solved": solved,
        "plans": total,
        "goal_bias": params.goal_bias,
        "median_iterations": float(np.median(iterations)) if iterations else math.nan,
        "rrt_times": [t for r in per_uav.values() for t in r["rrt"]],
    }


def _naive(name: str, repetitions: int) -> dict[str, Any]:
    mission = _load(name)
    times: list[float] = []
    solved = total = 0
    for _seed, _uav, rng, start, world in problems(name, repetitions):
        t0 = time.perf_counter()
        ok, _ = naive_rrt(start, np.asarray(mission.goal_m), world, mission.planner, rng)
        dt = time.perf_counter() - t0
        total += 1
        if ok:
            solved += 1
            times.append(dt)
    return {"solved": solved, "plans": total, "times": times}


def _row(
    case: str,
    planner: str,
    bias: float,
    solved: int,
    plans: int,
    times: list[float],
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    med, p95 = _stats(times)
    row = {
        "case": case,
        "planner": planner,
        "goal_bias": bias,
        "plans": plans,
        "solved": solved,
        "success_rate": solved / plans if plans else math.nan,
        "median_ms": med,
        "p95_ms": p95,
    }
    row.update(extra or {})
    return row


def run(repetitions: int = 100, ompl: bool = True, naive: bool = True) -> list[dict[str, Any]]:
    """All benchmark rows (see the module docstring); times in milliseconds."""
    rows: list[dict[str, Any]] = []
    t3 = _ours("table3", repetitions, None, smooth=True)
    for uav_id, rec in t3["per_uav"].items():
        rrt_med, rrt_p95 = _stats(rec["rrt"])
        sm_med, sm_p95 = _stats(rec["smooth"])
        rows.append(
            _row(
                f"table3 {uav_id}",
                "rrt+smoothing",
                t3["goal_bias"],
                len(rec["total"]),
                repetitions,
                rec["total"],
                {
                    "rrt_median_ms": rrt_med,
                    "rrt_p95_ms": rrt_p95,
                    "smoothing_median_ms": sm_med,
                    "smoothing_p95_ms": sm_p95,
                },
            )
        )
    for name, case in CASES:
        for bias in (0.0, None):
            r = (
                t3
                if (name == "table3" and bias is None)
                else _ours(name, repetitions, bias, smooth=False)
            )
            rows.append(
                _row(
                    case,
                    "rrt (ours)",
                    r["goal_bias"],
                    r["solved"],
                    r["plans"],
                    r["rrt_times"],
                    {"median_iterations": r["median_iterations"]},
                )
            )
        r = _ours(name, repetitions, None, smooth=False, algorithm="rrt-connect")
        rows.append(
            _row(
                case,
                "rrt-connect (ours)",
                0.0,
                r["solved"],
                r["plans"],
                r["rrt_times"],
                {"median_iterations": r["median_iterations"]},
            )
        )
        if naive:
            nv = _naive(name, repetitions)
            rows.append(
                _row(
                    case,
                    "plain numpy rrt",
                    _load(name).planner.goal_bias,
                    nv["solved"],
                    nv["plans"],
                    nv["times"],
                )
            )
    if ompl:
        rows.extend(_ompl_rows(repetitions))
    return rows


def _ompl_rows(repetitions: int) -> list[dict[str, Any]]:
    """OMPL's RRT on the same problems, in a child process; [] when OMPL is not installed."""
    try:
        import ompl  # noqa: F401
    except ImportError:
        return []
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "rrtapf_flight.bench.planner",
            "--ompl-worker",
            "--repetitions",
            str(repetitions),
        ],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            return json.loads(line)["rows"]
    raise RuntimeError(f"the OMPL benchmark worker failed: {proc.stderr.strip()[-500:]}")


def _ompl_worker(repetitions: int) -> list[dict[str, Any]]:
    """Runs in the child: OMPL RRT with the same range, goal bias and goal rule as ours.

    Our RRT (the mission's goal bias) runs on the same problem right after each OMPL call, so
    the two are timed under the same machine load ("ours interleaved").
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    rows = []
    for name, case in CASES:
        mission = _load(name)
        p = mission.planner
        for label, rng_range, bias, kind in (
            ("ompl rrt (range = step)", p.step_m, p.goal_bias, "rrt"),
            ("ompl rrt (ompl defaults)", 0.0, 0.05, "rrt"),
            ("ompl rrtconnect (range = step)", p.step_m, 0.0, "rrt-connect"),
        ):
            times: list[float] = []
            ours: list[float] = []
            sizes: list[tuple[int, int, int]] = []  # OMPL vertices, its checker calls, our nodes
            both: list[tuple[float, float]] = []  # (OMPL, ours) seconds where both solved
            solved = total = 0
            mine_params = replace(p, algorithm=kind)
            planner = plan_rrt_connect if kind == "rrt-connect" else plan_rrt
            for _seed, _uav, rng, start, world in problems(name, repetitions):
                ok, dt, vertices, calls = _ompl_solve(
                    ob, og, world, start, mission.goal_m, p, rng_range, bias, kind
                )
                total += 1
                if ok:
                    solved += 1
                    times.append(dt)
                t0 = time.perf_counter()
                mine = planner(start, np.asarray(mission.goal_m), world, mine_params, rng)
                mine_s = time.perf_counter() - t0
                if mine.solved:
                    ours.append(mine_s)
                if ok and mine.solved:
                    sizes.append((vertices, calls, int(mine.nodes_m.shape[0])))
                    both.append((dt, mine_s))
            med, p95 = _stats(ours)
            rows.append(
                _row(
                    case,
                    label,
                    bias,
                    solved,
                    total,
                    times,
                    {
                        "time_limit_s": OMPL_TIME_LIMIT_S,
                        "ours_interleaved_median_ms": med,
                        "ours_interleaved_p95_ms": p95,
                        **_tree_sizes(sizes),
                        **_both_solved(both),
                    },
                )
            )
    return rows


def _ompl_solve(
    ob: Any,
    og: Any,
    world: World2D,
    start: np.ndarray,
    goal: Any,
    p: RrtParams,
    rng_range: float,
    bias: float,
    kind: str = "rrt",
) -> tuple[bool, float, int, int]:
    """(solved, seconds, vertices of OMPL's trees, validity checker calls) of one problem."""
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, world.x_min_m)
    bounds.setHigh(0, world.x_max_m)
    bounds.setLow(1, world.y_min_m)
    bounds.setHigh(1, world.y_max_m)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    circles = [
        (float(c[0]), float(c[1]), float(r) + p.clearance_m)
        for c, r in zip(world.centers_m, world.radii_m, strict=True)
    ]

    calls = [0]

    def valid(state: Any) -> bool:
        calls[0] += 1
        x, y = state[0], state[1]
        for cx, cy, r in circles:
            if (x - cx) ** 2 + (y - cy) ** 2 < r * r:
                return False
        return True

    si.setStateValidityChecker(valid)
    si.setup()
    ss = og.SimpleSetup(si)
    ss.setStateValidityChecker(valid)
    s = space.allocState()
    s[0], s[1] = float(start[0]), float(start[1])
    g = space.allocState()
    g[0], g[1] = float(goal[0]), float(goal[1])
    ss.setStartAndGoalStates(s, g, p.step_m)
    planner = og.RRTConnect(si) if kind == "rrt-connect" else og.RRT(si)
    if rng_range > 0.0:
        planner.setRange(rng_range)
    if kind == "rrt":
        planner.setGoalBias(bias)
    ss.setPlanner(planner)
    ss.setup()
    t0 = time.perf_counter()
    ss.solve(OMPL_TIME_LIMIT_S)
    dt = time.perf_counter() - t0
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    return bool(ss.haveExactSolutionPath()), dt, int(data.numVertices()), calls[0]


def _both_solved(both: list[tuple[float, float]]) -> dict[str, float]:
    """Medians (ms) of OMPL's and our times over the problems both solved: the like-for-like
    figure where our iteration budget leaves hard problems unsolved that OMPL, searching
    until its time limit, solves (their times would only count on OMPL's side)."""
    if not both:
        return {}
    arr = np.asarray(both, dtype=float) * 1e3
    return {
        "both_solved": len(both),
        "ompl_both_solved_median_ms": float(np.median(arr[:, 0])),
        "ours_both_solved_median_ms": float(np.median(arr[:, 1])),
    }


def _tree_sizes(sizes: list[tuple[int, int, int]]) -> dict[str, float]:
    """Medians over the problems both solved: OMPL's tree vertices and validity checker calls,
    and our tree nodes (the same algorithm should grow trees of about the same size)."""
    if not sizes:
        return {}
    arr = np.asarray(sizes, dtype=float)
    return {
        "ompl_median_vertices": float(np.median(arr[:, 0])),
        "ompl_median_validity_calls": float(np.median(arr[:, 1])),
        "ours_median_nodes": float(np.median(arr[:, 2])),
    }


def format_rows(rows: list[dict[str, Any]]) -> str:
    head = (
        f"{'case':<22}{'planner':<26}{'bias':>5}{'success':>15}{'median':>10}{'p95':>9}"
        "   (ms; time to a path)"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        success = f"{r['solved']}/{r['plans']} {100 * r['success_rate']:.1f}%"
        line = (
            f"{r['case']:<22}{r['planner']:<26}{r['goal_bias']:>5.2f}{success:>15}"
            f"{r['median_ms']:>10.2f}{r['p95_ms']:>9.2f}"
        )
        if "rrt_median_ms" in r:
            line += (
                f"   rrt {r['rrt_median_ms']:.2f}/{r['rrt_p95_ms']:.2f}, smoothing "
                f"{r['smoothing_median_ms']:.2f}/{r['smoothing_p95_ms']:.2f}"
            )
        if "ours_interleaved_median_ms" in r:
            line += (
                f"   ours interleaved {r['ours_interleaved_median_ms']:.2f}/"
                f"{r['ours_interleaved_p95_ms']:.2f}"
            )
        if "ompl_median_vertices" in r:
            line += (
                f"; vertices {r['ompl_median_vertices']:.0f} (ours {r['ours_median_nodes']:.0f}),"
                f" validity calls {r['ompl_median_validity_calls']:.0f}"
            )
        if "both_solved" in r and r["both_solved"] < r["plans"]:
            line += (
                f"; where both solved ({r['both_solved']}): OMPL "
                f"{r['ompl_both_solved_median_ms']:.2f}, ours {r['ours_both_solved_median_ms']:.2f}"
            )
        if "median_iterations" in r:
            line += f"   median iterations {r['median_iterations']:.0f}"
        lines.append(line)
    return "\n".join(lines)


def nearest_costs(
    sizes: tuple[int, ...] = (8, 16, 32, 64, 1024, 4096, 16384), calls: int = 2000
) -> str:
    """Median / p95 (us) of one nearest-node query (eq. 2) by each way ``_Tree.nearest_one``
    can take, per tree size: the Python loop, one numpy distance over the complex nodes, and a
    scipy k-d tree query (the thresholds ``_NEAREST_LOOP_MAX`` / ``_NEAREST_NUMPY_MAX``)."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(0)
    lines = [f"{'nodes':>6} {'python loop':>16} {'numpy distance':>16} {'k-d tree query':>16}"]
    for n in sizes:
        nodes = rng.uniform(0.0, 100.0, (n, 2))
        xs, ys = nodes[:, 0].tolist(), nodes[:, 1].tolist()
        zs = nodes[:, 0] + 1j * nodes[:, 1]
        kd = cKDTree(nodes)
        queries = rng.uniform(0.0, 100.0, (calls, 2)).tolist()

        def loop(qx: float, qy: float, xs: list = xs, ys: list = ys) -> int:
            return nearest_by_loop(xs, ys, qx, qy)

        def distance(qx: float, qy: float, zs: np.ndarray = zs) -> int:
            return nearest_by_distance(zs, qx, qy)

        def kd_query(qx: float, qy: float, kd: cKDTree = kd) -> int:
            return int(kd.query((qx, qy))[1])

        cells = []
        for fn in (loop, distance, kd_query):
            times = []
            for qx, qy in queries:
                t0 = time.perf_counter()
                fn(qx, qy)
                times.append(time.perf_counter() - t0)
            t = np.asarray(times) * 1e6
            cells.append(f"{np.median(t):7.2f} / {np.percentile(t, 95):6.2f}")
        lines.append(f"{n:>6} " + " ".join(f"{c:>16}" for c in cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rrtapf_flight.bench.planner")
    parser.add_argument("--repetitions", type=int, default=100, help="seeds per case")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-ompl", action="store_true", help="skip the OMPL comparison")
    parser.add_argument("--no-naive", action="store_true", help="skip the plain numpy RRT")
    parser.add_argument(
        "--nearest", action="store_true", help="only the nearest-node query's cost by tree size"
    )
    parser.add_argument("--ompl-worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.nearest:
        print("one nearest-node query, median / p95 (us)")
        print(nearest_costs())
        return 0
    if args.ompl_worker:
        sys.stdout.write(json.dumps({"rows": _ompl_worker(args.repetitions)}) + "\n")
        sys.stdout.flush()
        os._exit(0)  # skip interpreter teardown: OMPL's bindings report leaks there
    rows = run(args.repetitions, ompl=not args.no_ompl, naive=not args.no_naive)
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(format_rows(rows))
        if not args.no_ompl and not any(r["planner"].startswith("ompl") for r in rows):
            print("OMPL is not installed (pip install ompl): no OMPL comparison")
    return 0


if __name__ == "__main__":
    sys.exit(main())
