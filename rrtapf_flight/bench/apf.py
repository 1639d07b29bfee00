"""Benchmark of one APF step (all robots) against what a user would write instead.

``python -m rrtapf_flight.bench.apf [--json] [--repeat K]`` prints median and p95 per call for
N = 3, 6, 30, 100 robots and M = 10, 20, 200 obstacles: :func:`rrtapf_flight.apf.apf_step`
with its :class:`ApfWorkspace` (as the simulation and the flight loop call it; the median
without one is shown too), a
plain pure-Python loop (:func:`apf_step_python`) and a naive numpy version
(:func:`apf_step_naive_numpy`). The two reference versions compute the same forces (the tests
check it) and exist here for comparison only.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from rrtapf_flight.apf.forces import ApfWorkspace, apf_step, in_box_mask
from rrtapf_flight.params.apf import ApfParams

ROBOTS = (3, 6, 30, 100)
OBSTACLES = (10, 20, 200)
PAPER_PARAMS = ApfParams(
    length_unit_m=1.0,
    influence_m=25.0,
    goal_scale_m=25.0,
    distance_factor_m=2.0,
    lookahead_m=2.0,
    follower_window_m=4.0,
    robot_radius_m=0.5,
    min_distance_m=0.1,
    sensing_range_m=10.0,
    perturbation="never",
)
"""Paper-sim-like parameters (grid units read as metres)."""


def _eq9_python(dx, dy, offset, infl, gain, with_goal, ctx):
    """Eq. 9 (or, without the goal factor, the plain law) for one pair; eq. 10 beyond infl."""
    rg, a2x, a2y, rmin, nn = ctx
    dc = math.hypot(dx, dy)
    if dc == 0.0:
        return 0.0, 0.0
    rho = max(dc - offset, rmin)
    if rho > infl:
        return 0.0, 0.0
    a = 1.0 / rho - 1.0 / infl
    if not with_goal:
        c = gain * a / rho**2
        return c * dx / dc, c * dy / dc
    c1 = gain * a * rg**nn / rho**2
    c2 = 0.5 * nn * gain * a * a * rg ** (nn - 1.0)
    return c1 * dx / dc + c2 * a2x, c1 * dy / dc + c2 * a2y


def apf_step_python(
    positions, local_goals, final_goal, centers, radii, safe, params: ApfParams
) -> tuple[list[tuple[float, float]], list[float]]:
    """Eqs. 4-11 as a plain per-robot Python loop (no perturbation): (forces, unperturbed norms)."""
    u = params.length_unit_m
    k, d = params.k_att, params.distance_factor_m / u
    rho0, rng_r = params.influence_m / u, params.sensing_range_m / u
    rr, rmin, nn = params.robot_radius_m / u, params.min_distance_m / u, params.n
    pts = [(float(x) / u, float(y) / u) for x, y in positions]
    gx, gy = float(final_goal[0]) / u, float(final_goal[1]) / u
    obs = [
        (float(x) / u, float(y) / u, float(r) / u) for (x, y), r in zip(centers, radii, strict=True)
    ]
    forces, norms = [], []
    for i, (x, y) in enumerate(pts):
        lx, ly = float(local_goals[i][0]) / u, float(local_goals[i][1]) / u
        ex, ey = lx - x, ly - y
        dist = math.hypot(ex, ey)
        s = k if dist <= d else k * d / dist
        if safe[i]:
            s *= params.safe_attraction_factor
        fx, fy = s * ex, s * ey
        if params.goal_distance == "local":
            tx, ty, dg = ex, ey, dist
            rg = dg
        else:
            tx, ty = gx - x, gy - y
            dg = math.hypot(tx, ty)
            rg = dg * u / params.goal_scale_m if params.goal_distance == "final_scaled" else dg
        a2x, a2y = (tx / dg, ty / dg) if dg > 0 else (0.0, 0.0)

        ctx = (rg, a2x, a2y, rmin, nn)

        if not safe[i]:
            for ox, oy, r in obs:
                px, py = _eq9_python(x - ox, y - oy, r + rr, rho0, params.eta, True, ctx)
                fx, fy = fx + px, fy + py
        gain = params.eta_robot * (params.safe_robot_repulsion_factor if safe[i] else 1.0)
        for j, (x2, y2) in enumerate(pts):
            if j != i:
                px, py = _eq9_python(
                    x - x2, y - y2, 2 * rr, rng_r, gain, params.robot_repulsion == "eq9", ctx
                )
                fx, fy = fx + px, fy + py
        forces.append((fx, fy))
        norms.append(math.hypot(fx, fy))
    return forces, norms


def apf_step_naive_numpy(
    positions, local_goals, final_goal, centers, radii, safe, params: ApfParams
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. 4-11 written the straightforward numpy way: dense (N, M, 2), np.linalg.norm."""
    u = params.length_unit_m
    p = positions / u
    lg = local_goals / u
    g = np.asarray(final_goal) / u
    c = centers / u
    r = radii / u
    d = params.distance_factor_m / u
    e = lg - p
    dist = np.linalg.norm(e, axis=1)
    s = np.where(dist <= d, params.k_att, params.k_att * d / np.maximum(dist, 1e-12))
    s = np.where(safe, s * params.safe_attraction_factor, s)
    f = s[:, None] * e
    if params.goal_distance == "local":
        t, dg = e, dist
        rg = dg
    else:
        t = g - p
        dg = np.linalg.norm(t, axis=1)
        rg = dg * u / params.goal_scale_m if params.goal_distance == "final_scaled" else dg
    a2 = t / np.maximum(dg, 1e-12)[:, None]
    nn = params.n
    rmin = params.min_distance_m / u
    rr = params.robot_radius_m / u

    def eq9(delta, offset, infl, gain, with_goal, mask):
        dc = np.linalg.norm(delta, axis=2)
        rho = np.maximum(dc - offset, rmin)
        a = np.where((rho <= infl) & mask & (dc > 0), 1.0 / rho - 1.0 / infl, 0.0)
        a1 = delta / np.maximum(dc, 1e-12)[:, :, None]
        if not with_goal:
            return gain[:, None] * np.sum((a / rho**2)[:, :, None] * a1, axis=1)
        c1 = gain[:, None] * a * (rg**nn)[:, None] / rho**2
        c2 = 0.5 * nn * gain[:, None] * a**2 * (rg ** (nn - 1.0))[:, None]
        return np.sum(c1[:, :, None] * a1, axis=1) + np.sum(c2, axis=1)[:, None] * a2

    n = p.shape[0]
    eta = np.full(n, params.eta)
    f = f + eq9(
        p[:, None, :] - c[None, :, :],
        r[None, :] + rr,
        params.influence_m / u,
        eta,
        True,
        ~safe[:, None],
    )
    gain = np.where(safe, params.eta_robot * params.safe_robot_repulsion_factor, params.eta_robot)
    f = f + eq9(
        p[:, None, :] - p[None, :, :],
        2 * rr,
        params.sensing_range_m / u,
        gain,
        params.robot_repulsion == "eq9",
        np.ones((n, n), dtype=bool),
    )
    return f, np.linalg.norm(f, axis=1)


def random_inputs(rng: np.random.Generator, n: int, m: int) -> tuple:
    """A paper-like 100 x 100 scene: robots, local goals 2 units ahead, obstacles, goal."""
    positions = rng.uniform(0.0, 100.0, (n, 2))
    heading = rng.uniform(0.0, 2 * np.pi, n)
    local_goals = positions + 2.0 * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    centers = rng.uniform(0.0, 100.0, (m, 2))
    radii = rng.uniform(2.0, 4.0, m)
    goal = np.array([85.0, 85.0])
    safe = in_box_mask(positions, 70.0, 100.0, 70.0, 100.0)
    return positions, local_goals, goal, centers, radii, safe


def _time_calls(fn, repeat: int) -> tuple[float, float]:
    times = np.empty(repeat)
    for k in range(repeat):
        t0 = time.perf_counter()
        fn()
        times[k] = time.perf_counter() - t0
    return float(np.median(times)) * 1e6, float(np.percentile(times, 95)) * 1e6


def run(repeat: int = 2000, seed: int = 0, params: ApfParams = PAPER_PARAMS) -> list[dict]:
    """Median and p95 (microseconds) of one APF step per (N, M) for the three implementations."""
    rows = []
    for n in ROBOTS:
        for m in OBSTACLES:
            rng = np.random.default_rng(seed)
            args = random_inputs(rng, n, m)
            reps = max(20, repeat // max(1, n * m // 600)) if n * m > 600 else repeat
            ws = ApfWorkspace(n, args[4], params)
            fast = _time_calls(lambda a=args, w=ws: apf_step(*a, params, None, w), repeat)
            cold = _time_calls(lambda a=args: apf_step(*a, params), reps)
            naive = _time_calls(lambda a=args: apf_step_naive_numpy(*a, params), reps)
            py_reps = max(5, min(repeat, 200000 // (n * (n + m))))
            loop = _time_calls(lambda a=args: apf_step_python(*a, params), py_reps)
            rows.append(
                {
                    "robots": n,
                    "obstacles": m,
                    "apf_step_median_us": fast[0],
                    "apf_step_p95_us": fast[1],
                    "apf_step_no_workspace_median_us": cold[0],
                    "naive_numpy_median_us": naive[0],
                    "naive_numpy_p95_us": naive[1],
                    "python_loop_median_us": loop[0],
                    "python_loop_p95_us": loop[1],
                }
            )
    return rows


CURVE_ROBOTS = (1, 2, 3, 5, 8, 12, 20, 30, 50, 100, 200, 300)
CURVE_OBSTACLES = 10


def curve(repeat: int = 1000, seed: int = 0, params: ApfParams = PAPER_PARAMS) -> list[dict]:
    """apf_step (with its workspace) against the faster of the two references at every N
    (``CURVE_OBSTACLES`` obstacles), and the path the step took. The three are timed in turn
    within each repetition, so that a change of the machine's load hits all three alike."""
    rows = []
    for n in CURVE_ROBOTS:
        args = random_inputs(np.random.default_rng(seed + n), n, CURVE_OBSTACLES)
        ws = ApfWorkspace(n, args[4], params)
        reps = max(30, min(repeat, 200000 // (n * (n + CURVE_OBSTACLES))))
        calls = (
            lambda a=args, w=ws: apf_step(*a, params, None, w),
            lambda a=args: apf_step_naive_numpy(*a, params),
            lambda a=args: apf_step_python(*a, params),
        )
        times = np.empty((reps, len(calls)))
        for k in range(reps):
            for j, call in enumerate(calls):
                t0 = time.perf_counter()
                call()
                times[k, j] = time.perf_counter() - t0
        ours, naive, loop = (np.median(times, axis=0) * 1e6).tolist()
        rows.append(
            {
                "robots": n,
                "obstacles": CURVE_OBSTACLES,
                "path": ws.path,
                "apf_step_median_us": ours,
                "naive_numpy_median_us": naive,
                "python_loop_median_us": loop,
                "ratio_to_best": ours / min(naive, loop),
            }
        )
    return rows


def format_curve(rows: list[dict]) -> str:
    lines = [
        "",
        f"APF step by N ({CURVE_OBSTACLES} obstacles), median us: ours (path) | naive "
        "numpy | Python loop | ours / faster reference",
    ]
    for r in rows:
        lines.append(
            f"  N {r['robots']:>3}: {r['apf_step_median_us']:>8.1f} ({r['path']:<6}) | "
            f"{r['naive_numpy_median_us']:>8.1f} | {r['python_loop_median_us']:>9.1f} "
            f"| {r['ratio_to_best']:.2f}"
        )
    return "\n".join(lines)


def format_rows(rows: list[dict]) -> str:
    head = (
        f"{'N':>4} {'M':>4} | {'apf_step med':>12} {'p95':>8} | {'no ws med':>9} "
        f"| {'naive np med':>12} {'p95':>8} | {'py loop med':>11} {'p95':>9}"
        "   (microseconds per step)"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['robots']:>4} {r['obstacles']:>4} | {r['apf_step_median_us']:>12.1f} "
            f"{r['apf_step_p95_us']:>8.1f} | {r['apf_step_no_workspace_median_us']:>9.1f} "
            f"| {r['naive_numpy_median_us']:>12.1f} "
            f"{r['naive_numpy_p95_us']:>8.1f} | {r['python_loop_median_us']:>11.1f} "
            f"{r['python_loop_p95_us']:>9.1f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rrtapf_flight.bench.apf")
    parser.add_argument("--repeat", type=int, default=2000)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = run(repeat=args.repeat)
    by_n = curve(repeat=args.repeat)
    if args.json:
        json.dump({"scenes": rows, "curve": by_n}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(format_rows(rows) + "\n" + format_curve(by_n))
    return 0


if __name__ == "__main__":
    sys.exit(main())
