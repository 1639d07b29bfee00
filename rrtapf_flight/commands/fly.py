"""``rrtapf fly MISSION [--sim]``: fly a mission on real Crazyflies, or on the simulated ones.

Plans before connecting (a mission that does not validate or plan never flies), connects all
UAVs in parallel, runs the preflight checks, takes off, navigates at 50 Hz and lands. Prints a
live status on stderr and a summary on stdout; every run writes a flight log (MCAP).
Exit status: 0 when every UAV reached the goal and landed, 1 otherwise, 130 after Ctrl-C,
2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np

from rrtapf_flight.errors import UsageError
from rrtapf_flight.runner.flight import FlightOptions, FlightReport, fly_mission


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "fly",
        help="fly a mission (real Crazyflies, or --sim for the simulated ones)",
        description="Plan, connect, preflight, take off, navigate with the improved APF at "
        "50 Hz and land. Ctrl-C once: land every UAV; twice: stop every motor.",
    )
    parser.add_argument("mission", metavar="MISSION", help="mission YAML file")
    parser.add_argument("--sim", action="store_true",
                        help="fly simulated Crazyflies (started here, at the start points)")
    parser.add_argument("--uri", action="append", default=[], metavar="ID=URI",
                        help="override one UAV's URI, e.g. cf1=radio://0/80/2M/E7E7E7E701")
    parser.add_argument("--log", metavar="FILE.mcap", default=None,
                        help="flight log path (default: logs/<mission>-<UTC time>.mcap)")
    parser.add_argument("--seed", type=int, default=None, help="default: the mission's seed")
    parser.add_argument("--time-limit", type=float, default=None, metavar="S",
                        help="navigation time limit in seconds (default: the mission's)")
    parser.add_argument("--connect-timeout", type=float, default=10.0, metavar="S")
    parser.add_argument("--sim-fault", action="append", default=[],
                        metavar="INDEX:KIND[=VALUE][@S]",
                        help="--sim only: inject a fault into simulated UAV INDEX, S seconds into "
                        "the navigation (default 0), e.g. 1:drop@3, 0:loss=0.5@2, "
                        "2:lighthouse-loss@4, 0:low-battery=3.0 (kinds as for rrtapf sim)")
    parser.add_argument("--quiet", action="store_true", help="no live status")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rrtapf_flight.mission import load_mission

    mission = load_mission(args.mission)
    overrides = {}
    known = {u.id for u in mission.uavs}
    for item in args.uri:
        uav_id, sep, uri = item.partition("=")
        if not sep or uav_id not in known:
            raise UsageError(f"--uri {item}: expected ID=URI with ID one of {sorted(known)}")
        overrides[uav_id] = uri
    if args.sim and overrides:
        raise UsageError("--uri and --sim exclude each other")
    if args.time_limit is not None and not args.time_limit > 0:
        raise UsageError("--time-limit must be > 0")
    faults = tuple(_sim_fault(text, mission) for text in args.sim_fault)
    if faults and not args.sim:
        raise UsageError("--sim-fault needs --sim")
    options = FlightOptions(sim=args.sim, uri_overrides=overrides, log_path=args.log,
                            seed=args.seed, time_limit_s=args.time_limit,
                            connect_timeout_s=args.connect_timeout, status=not args.quiet,
                            sim_faults=faults)
    report = fly_mission(mission, options)
    summary = summarize(report)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
    if report.outcome == "interrupted":
        return 130
    return 0 if report.success else 1


def _sim_fault(text: str, mission: Any) -> tuple[int, int, Any]:
    """``INDEX:KIND[=VALUE][@S]`` -> (navigation tick, index, fault)."""
    from rrtapf_flight.commands.sim import parse_fault

    spec, _, at = text.partition("@")
    try:
        at_s = float(at) if at else 0.0
    except ValueError:
        raise UsageError(f"--sim-fault {text}: @S must be seconds, not {at!r}") from None
    if at_s < 0:
        raise UsageError(f"--sim-fault {text}: @S must be >= 0")
    index, fault = parse_fault(spec, len(mission.uavs), option="--sim-fault")
    return int(round(at_s * mission.control.rate_hz)), index, fault


def _percentiles_ms(values: list[float], reference: float = 0.0) -> dict[str, float] | None:
    if not values:
        return None
    arr = (np.asarray(values) - reference) * 1e3
    if reference:
        arr = np.abs(arr)
    return {"p50": float(np.percentile(arr, 50)), "p99": float(np.percentile(arr, 99)),
            "max": float(arr.max())}


def summarize(report: FlightReport) -> dict[str, Any]:
    nav = report.navigation
    loop: dict[str, Any] | None = None
    if nav is not None and nav.ticks > 1:
        periods = nav.periods_s[1:]
        nominal = nav.nominal_period_s
        loop = {
            "ticks": nav.ticks,
            "rate_hz": (nav.ticks - 1) / sum(periods) if sum(periods) > 0 else None,
            "period_error_ms": _percentiles_ms(periods, reference=nominal),
            "compute_ms": _percentiles_ms(nav.compute_s),
            "send_ms": _percentiles_ms(nav.send_s),
            "pose_age_ms": _percentiles_ms(nav.pose_ages_s),
            "pose_to_setpoint_ms": _percentiles_ms(nav.latency_s),
            "overruns": nav.overruns,
        }

    def finite(value: float | None) -> float | None:
        return value if value is not None and math.isfinite(value) else None

    return {
        "outcome": report.outcome,
        "message": report.message,
        "success": report.success,
        "duration_s": nav.duration_s if nav else None,
        "uavs": {uav: {"phase": phase,
                       "distance_to_goal_m": report.final_distance_to_goal_m.get(uav)}
                 for uav, phase in report.phases.items()},
        "min_separation_m": finite(nav.min_separation_m) if nav else None,
        "min_clearance_m": finite(nav.min_clearance_m) if nav else None,
        "truth_min_separation_m": finite(report.truth_min_separation_m),
        "truth_min_clearance_m": finite(report.truth_min_clearance_m),
        "crashed": report.crashed,
        "loop": loop,
        "log": report.log_path,
    }


def format_summary(summary: dict[str, Any]) -> str:
    lines = [f"outcome: {summary['outcome']} ({summary['message']})"
             + (f" after {summary['duration_s']:.1f} s" if summary["duration_s"] else "")]
    for uav, facts in summary["uavs"].items():
        distance = facts["distance_to_goal_m"]
        where = f", {distance:.2f} m from the goal" if distance is not None else ""
        lines.append(f"  {uav}: {facts['phase']}{where}")

    def metres(value: float | None) -> str:
        return f"{value:.3f} m" if value is not None else "n/a"

    truth_sep = summary["truth_min_separation_m"]
    truth_clear = summary["truth_min_clearance_m"]
    lines.append(
        f"min separation {metres(summary['min_separation_m'])}"
        + (f" (ground truth {metres(truth_sep)})" if truth_sep is not None else "")
        + f"; min obstacle clearance {metres(summary['min_clearance_m'])}"
        + (f" (ground truth {metres(truth_clear)})" if truth_clear is not None else ""))
    if summary["crashed"]:
        lines.append(f"CRASHED: {', '.join(summary['crashed'])}")
    loop = summary["loop"]
    if loop:
        err, cpu, age = loop["period_error_ms"], loop["compute_ms"], loop["pose_age_ms"]
        send = loop["send_ms"]
        text = (f"loop: {loop['rate_hz']:.2f} Hz over {loop['ticks']} ticks, period error "
                f"p50 {err['p50']:.2f} / p99 {err['p99']:.2f} / max {err['max']:.2f} ms, compute "
                f"p50 {cpu['p50']:.2f} / p99 {cpu['p99']:.2f} ms, sending p50 {send['p50']:.2f} "
                f"/ p99 {send['p99']:.2f} ms")
        if age:
            text += f", pose age p50 {age['p50']:.1f} / p99 {age['p99']:.1f} ms"
        lines.append(text + f", {loop['overruns']} overruns")
    lines.append(f"log: {summary['log']}")
    return "\n".join(lines)


