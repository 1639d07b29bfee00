"""Benchmark of the 50 Hz flight loop: ``rrtapf fly --sim`` with 3 and 10 UAVs.

Flies ``missions/table3.yaml`` (3 UAVs) and ``missions/swarm10.yaml`` (10 UAVs) against the
simulator in its own process, through real cflib, and prints the loop figures of issue 4:
achieved rate, period error (|period - 20 ms|: p50 / p99 / max), compute per tick (poses read,
monitors, APF, references: p50 / p99), the time to hand the setpoints to cflib, the age of the
pose each tick used, and the pose-to-setpoint latency (pose arrival to its setpoint sent).

It also times one navigator tick (the pure controller: follower, APF, references, setpoints)
for the same missions, in a tight loop and with a 19 ms sleep before each call, as the flight
loop sleeps: the difference is what cold caches cost after a sleep on the machine.

    python -m rrtapf_flight.bench.flight [--missions table3 swarm10] [--in-process] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.mission import load_mission
from rrtapf_flight.planning.plan import plan_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.runner.summary import summarize
from rrtapf_flight.sim import SimServer

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def run_one(mission_name: str, in_process: bool = False) -> dict[str, Any]:
    """One ``--sim`` flight; ``in_process``: the simulator as a thread of this process (what
    ``fly --sim`` avoids), for comparison."""
    mission = load_mission(str(MISSIONS / f"{mission_name}.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        options = FlightOptions(sim=True, status=False, log_path=str(Path(tmp) / "bench.mcap"))
        if in_process:
            with SimServer.from_mission(mission) as sim:
                report = fly_mission(mission, options, sim_server=sim)
        else:
            report = fly_mission(mission, options)
    loop = summarize(report)["loop"]
    if loop is None:
        raise RuntimeError(f"{mission_name}: the flight did not navigate ({report.message})")

    def quantiles(key: str, *names: str) -> list[float]:
        return [loop[key][name] for name in names]

    return {
        "mission": mission_name,
        "uavs": len(mission.uavs),
        "outcome": report.outcome,
        "ticks": loop["ticks"],
        "rate_hz": loop["rate_hz"],
        "period_error_ms": quantiles("period_error_ms", "p50", "p99", "max"),
        "compute_ms": quantiles("compute_ms", "p50", "p99"),
        "send_ms": quantiles("send_ms", "p50", "p99"),
        "pose_age_ms": quantiles("pose_age_ms", "p50", "p99"),
        "pose_to_setpoint_ms": quantiles("pose_to_setpoint_ms", "p50", "p99"),
        "overruns": loop["overruns"],
    }


def navigator_tick_us(mission_name: str, repetitions: int = 300, sleep_s: float = 0.0
                      ) -> list[float]:
    """Median and p95 (microseconds) of one Navigator.tick, perfectly tracked UAVs."""
    mission = load_mission(str(MISSIONS / f"{mission_name}.yaml"))
    navigator = Navigator(mission, [p.smooth_path_m for p in plan_mission(mission)], mission.seed)
    measured = mission.starts_m()[:, :2].copy()
    everyone = np.ones(len(mission.uavs), dtype=bool)
    times = []
    for _ in range(repetitions):
        if sleep_s:
            time.sleep(sleep_s)
        started = time.perf_counter()
        out = navigator.tick(measured, everyone, everyone)
        times.append(time.perf_counter() - started)
        measured = out.references.position_m.copy()
    return [float(np.percentile(times, q) * 1e6) for q in (50, 95)]


def run(missions: tuple[str, ...] = ("table3", "swarm10"), in_process: bool = False
        ) -> list[dict[str, Any]]:
    rows = []
    for name in missions:
        row = run_one(name, in_process)
        row["tick_hot_us"] = navigator_tick_us(name)
        row["tick_after_sleep_us"] = navigator_tick_us(name, sleep_s=0.019)
        rows.append(row)
    return rows


def format_rows(rows: list[dict[str, Any]]) -> str:
    head = (f"{'mission':<9} {'UAVs':>4} {'rate Hz':>8} {'period err ms p50/p99/max':>26} "
            f"{'compute ms p50/p99':>19} {'send ms p50/p99':>16} {'pose age ms p50/p99':>20} "
            f"{'pose->setpoint ms p50/p99':>26} {'overruns':>8}")
    lines = [head]
    for r in rows:
        def pair(values: list[float]) -> str:
            return "/".join(f"{v:.2f}" for v in values)
        lines.append(f"{r['mission']:<9} {r['uavs']:>4} {r['rate_hz']:>8.2f} "
                     f"{pair(r['period_error_ms']):>26} {pair(r['compute_ms']):>19} "
                     f"{pair(r['send_ms']):>16} {pair(r['pose_age_ms']):>20} "
                     f"{pair(r['pose_to_setpoint_ms']):>26} {r['overruns']:>8}")
    lines.append("")
    lines.append("navigator tick alone, us p50/p95: tight loop | after a 19 ms sleep")
    for r in rows:
        hot = "/".join(f"{v:.0f}" for v in r["tick_hot_us"])
        cold = "/".join(f"{v:.0f}" for v in r["tick_after_sleep_us"])
        lines.append(f"  {r['mission']:<9} {r['uavs']:>3} UAVs: {hot} | {cold}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rrtapf_flight.bench.flight",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--missions", nargs="+", default=["table3", "swarm10"])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--in-process", action="store_true",
                        help="run the simulator as a thread of this process (for comparison)")
    args = parser.parse_args(argv)
    rows = run(tuple(args.missions), args.in_process)
    print(json.dumps(rows, indent=2) if args.json else format_rows(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
