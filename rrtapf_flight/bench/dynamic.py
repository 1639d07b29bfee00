"""The moving-obstacle study of issue 9: a mission with tracked obstacles flown over many seeds.

Each seed is one ``rrtapf fly MISSION --sim --seed S`` (the planner's and the APF's seed; the
obstacles' scripts are the mission's), in a variant:

- ``moving``: as written: the obstacles move, the flight stack sees them through their
  Crazyflies' poses, and re-plans a path they block.
- ``no-brake``: the same with ``control: {moving_obstacle_brake: 0, fixed_obstacle_brake: 0}``:
  no speed cap towards any obstacle (:mod:`rrtapf_flight.controller.braking`), the APF and
  re-planning alone.
- ``no-replan``: the same with ``replan: {enabled: false}``: the APF alone avoids them.
- ``frozen``: the same mission with every ``motion`` removed: the tracked obstacles stand
  where the mission puts them (the baseline: what the fixed layout costs).

Per variant it prints how many runs completed with every UAV at the goal, the collisions by
ground truth (the simulator's), and the smallest distance of a UAV centre to a moving
obstacle's surface by ground truth (per run; median and worst over the runs), with the UAV's
own radius (``safety.uav_radius``, 6.5 cm) still to subtract for its edge. The log of a run
that did not succeed is kept in ``$TMPDIR/rrtapf-dynamic-failed``.

    python -m rrtapf_flight.bench.dynamic [--mission missions/dynamic-crossing.yaml]
        [--seeds 20] [--first-seed 0] [--jobs 2] [--variants moving frozen]
        [--keep-logs DIR] [--json]

``--keep-logs DIR`` keeps every run's log there (made if it does not exist), not only the failed
ones.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.mission import load_mission

VARIANTS = ("moving", "no-brake", "no-replan", "frozen")
AIRBORNE_M = 0.05
"""Ground-truth samples of a UAV below this height are not counted (standing, landed)."""


def variant_file(mission_path: str, variant: str, folder: Path) -> str:
    """The mission file of a variant (``moving``: the file itself)."""
    if variant == "moving":
        return mission_path
    document = yaml.safe_load(Path(mission_path).read_text(encoding="utf-8"))
    if variant == "no-replan":
        document["replan"] = {**(document.get("replan") or {}), "enabled": False}
    elif variant == "no-brake":
        document["control"] = {
            **(document.get("control") or {}),
            "moving_obstacle_brake": 0,
            "fixed_obstacle_brake": 0,
        }
    else:
        for obstacle in document.get("obstacles") or []:
            obstacle.pop("motion", None)
    path = folder / f"{Path(mission_path).stem}-{variant}.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return str(path)


def truth_clearance_m(log: Any) -> float:
    """Smallest ground-truth distance of an airborne UAV centre to a tracked obstacle's
    surface (inf: none recorded). UAV and obstacle truths are written with one timestamp."""
    mission = log.mission()
    tracked = mission.tracked_indices()
    radii = mission.obstacle_radii_m()
    centers_at = {
        m["log_time_ns"]: np.column_stack([m["x_m"], m["y_m"]])
        for m in log.messages("/rrtapf/obstacle_truth")
    }
    best = np.inf
    for m in log.messages("/rrtapf/truth"):
        centers = centers_at.get(m["log_time_ns"])
        if centers is None or m["z_m"] < AIRBORNE_M:
            continue
        gaps = np.hypot(centers[tracked, 0] - m["x_m"], centers[tracked, 1] - m["y_m"])
        best = min(best, float((gaps - radii[tracked]).min()))
    return best


def truth_separation_m(log: Any) -> float:
    """Smallest ground-truth 3-D distance between two airborne UAV centres (inf: none)."""
    by_time: dict[int, list[tuple[float, float, float]]] = {}
    for m in log.messages("/rrtapf/truth"):
        if m["z_m"] >= AIRBORNE_M:
            by_time.setdefault(m["log_time_ns"], []).append((m["x_m"], m["y_m"], m["z_m"]))
    best = np.inf
    for points in by_time.values():
        if len(points) > 1:
            p = np.array(points)
            d = np.linalg.norm(p[:, None] - p[None], axis=2)
            best = min(best, float(d[np.triu_indices(len(p), 1)].min()))
    return best


def _loop_p99_ms(log: Any) -> float:
    periods = np.array([m["period_s"] for m in log.messages("/rrtapf/loop")], dtype=float)
    nominal = 1.0 / log.mission().control.rate_hz
    return (
        float(np.percentile(np.abs(periods[1:] - nominal), 99) * 1e3)
        if len(periods) > 1
        else float("nan")
    )


def fly_seed(
    mission_file: str,
    seed: int,
    folder: Path,
    extra: tuple[str, ...] = (),
    keep_in: Path | None = None,
) -> dict[str, Any]:
    """One ``rrtapf fly --sim`` (``extra``: more of its options, e.g. a fault), summarised;
    ``keep_in``: a directory the log is copied to whatever the outcome."""
    log_path = folder / f"{Path(mission_file).stem}-seed{seed}.mcap"
    command = [
        sys.executable,
        "-m",
        "rrtapf_flight.cli",
        "fly",
        mission_file,
        "--sim",
        "--seed",
        str(seed),
        "--quiet",
        "--json",
        "--log",
        str(log_path),
        *extra,
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    try:
        summary = json.loads(done.stdout)
    except json.JSONDecodeError:
        return {
            "seed": seed,
            "exit": done.returncode,
            "outcome": "error",
            "error": done.stderr.strip().splitlines()[-1:] or ["no output"],
        }
    log = read_flight_log(str(log_path))
    kept = None
    if not summary["success"]:  # the log of a failed run outlives the temporary directory
        folder_kept = Path(tempfile.gettempdir()) / "rrtapf-dynamic-failed"
        folder_kept.mkdir(exist_ok=True)
        kept = str(folder_kept / f"{folder.name}-{log_path.name}")
        shutil.copyfile(log_path, kept)
    if keep_in is not None:
        kept = str(keep_in / f"{folder.name}-{log_path.name}")
        shutil.copyfile(log_path, kept)
    return {
        "seed": seed,
        "exit": done.returncode,
        "outcome": summary["outcome"],
        "message": summary.get("message", ""),
        "log": kept,
        "success": summary["success"],
        "crashed": summary.get("crashed", []),
        "truth_clearance_m": truth_clearance_m(log),
        "replans": sum(1 for m in log.messages("/rrtapf/replan") if m["status"] == "applied"),
        "replan_latency_s": [
            m["latency_s"] for m in log.messages("/rrtapf/replan") if m["status"] == "applied"
        ],
        "loop_p99_ms": _loop_p99_ms(log),
        "min_separation_truth_m": truth_separation_m(log),
    }


def study(
    mission_path: str,
    seeds: int,
    jobs: int,
    variants: list[str],
    first_seed: int = 0,
    keep_in: Path | None = None,
) -> dict[str, Any]:
    load_mission(mission_path)  # a mistake is one line before anything flies
    out: dict[str, Any] = {
        "mission": mission_path,
        "seeds": seeds,
        "first_seed": first_seed,
        "variants": {},
    }
    with tempfile.TemporaryDirectory(prefix="rrtapf-dynamic-") as tmp:
        folder = Path(tmp)
        for variant in variants:
            sub = folder / variant
            sub.mkdir()
            file = variant_file(mission_path, variant, sub)
            with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
                runs = list(
                    pool.map(
                        lambda s, f=file, d=sub: fly_seed(f, s, d, keep_in=keep_in),
                        range(first_seed, first_seed + seeds),
                    )
                )
            out["variants"][variant] = runs
    out["summary"] = {v: summarize(r) for v, r in out["variants"].items()}
    return out


def summarize(runs: list[dict[str, Any]]) -> dict[str, Any]:
    clear = np.array([r.get("truth_clearance_m", np.nan) for r in runs], dtype=float)
    finite = clear[np.isfinite(clear)]
    return {
        "runs": len(runs),
        "succeeded": sum(bool(r.get("success")) for r in runs),
        "runs_with_collisions": sum(bool(r.get("crashed")) for r in runs),
        "errors": sum(r["outcome"] == "error" for r in runs),
        "clearance_median_m": float(np.median(finite)) if len(finite) else None,
        "clearance_worst_m": float(finite.min()) if len(finite) else None,
        "replans_median": float(np.median([r.get("replans", 0) for r in runs])),
        "replan_latency_p50_ms": _percentile_ms(runs, 50),
        "replan_latency_p99_ms": _percentile_ms(runs, 99),
        "loop_p99_ms_median": float(np.nanmedian([r.get("loop_p99_ms", np.nan) for r in runs])),
    }


def _percentile_ms(runs: list[dict[str, Any]], q: float) -> float | None:
    latencies = [v for r in runs for v in r.get("replan_latency_s", [])]
    return float(np.percentile(latencies, q) * 1e3) if latencies else None


def table(result: dict[str, Any]) -> str:
    lines = [
        f"{result['mission']}, {result['seeds']} seeds per variant (seeds "
        f"{result.get('first_seed', 0)}-{result.get('first_seed', 0) + result['seeds'] - 1})",
        "| variant | every UAV at the goal and landed | runs with a collision (ground "
        "truth) | clearance to a moving obstacle, median / worst (m, centre to surface, "
        "ground truth) | re-plans per run (median) | request to new path, p50 / p99 "
        "(ms) | loop period error p99 (ms, median of runs) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for variant, runs in result["variants"].items():
        s = summarize(runs)
        clear = (
            "-"
            if s["clearance_median_m"] is None
            else f"{s['clearance_median_m']:.3f} / {s['clearance_worst_m']:.3f}"
        )
        latency = (
            "-"
            if s["replan_latency_p50_ms"] is None
            else f"{s['replan_latency_p50_ms']:.0f} / {s['replan_latency_p99_ms']:.0f}"
        )
        lines.append(
            f"| {variant} | {s['succeeded']} / {s['runs']} | "
            f"{s['runs_with_collisions']} | {clear} | {s['replans_median']:g} | "
            f"{latency} | {s['loop_p99_ms_median']:.2f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rrtapf_flight.bench.dynamic", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--mission", default="missions/dynamic-crossing.yaml")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument(
        "--keep-logs", type=Path, default=None, help="a directory (made if it does not exist)"
    )
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.keep_logs is not None:
        try:
            args.keep_logs.mkdir(exist_ok=True)
        except OSError as error:
            parser.error(f"--keep-logs {args.keep_logs}: {error.strerror}")
    result = study(
        args.mission, args.seeds, args.jobs, args.variants, args.first_seed, args.keep_logs
    )
    print(json.dumps(result, indent=2) if args.json else table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
