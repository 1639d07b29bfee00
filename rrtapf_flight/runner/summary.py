"""The summary of a flight, as JSON-ready facts and as the lines ``rrtapf fly`` prints.

It says no more than the measurements show: a UAV is "at the goal" only when the navigator's
goal test held for it as the mission ended; distances are the drone's own estimate, labelled so
(and "unreliable" once its positioning was lost); in ``--sim`` runs the simulator's ground truth
is printed beside every estimate.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rrtapf_flight.runner.flight import FlightReport, UavOutcome


def _percentiles_ms(values: list[float], reference: float = 0.0) -> dict[str, float] | None:
    if not values:
        return None
    arr = (np.asarray(values) - reference) * 1e3
    if reference:
        arr = np.abs(arr)
    return {
        "p50": float(np.percentile(arr, 50)),
        "p99": float(np.percentile(arr, 99)),
        "max": float(arr.max()),
    }


def _finite(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def loop_summary(report: FlightReport) -> dict[str, Any] | None:
    """Rate, period error, compute, posting time, pose age and latency of the 50 Hz loop."""
    nav = report.navigation
    if nav is None or nav.ticks <= 1:
        return None
    periods = nav.periods_s[1:]
    setpoint_periods = [
        float(b - a)
        for times in nav.setpoint_sent_s.values()
        for a, b in zip(times, times[1:], strict=False)
    ]
    return {
        "ticks": nav.ticks,
        "rate_hz": (nav.ticks - 1) / sum(periods) if sum(periods) > 0 else None,
        "period_error_ms": _percentiles_ms(periods, reference=nav.nominal_period_s),
        "compute_ms": _percentiles_ms(nav.compute_s),
        "send_ms": _percentiles_ms(nav.send_s),
        "pose_age_ms": _percentiles_ms(nav.pose_ages_s),
        "pose_to_setpoint_ms": _percentiles_ms(nav.latency_s),
        "setpoint_period_error_ms": _percentiles_ms(
            setpoint_periods, reference=nav.nominal_period_s
        ),
        "overruns": nav.overruns,
    }


def summarize(report: FlightReport) -> dict[str, Any]:
    nav = report.navigation
    return {
        "outcome": report.outcome,
        "message": report.message,
        "success": report.success,
        "signal": report.signal_name,
        "duration_s": nav.duration_s if nav else None,
        "uavs": {uav: facts.as_dict() for uav, facts in report.uavs.items()},
        "min_separation_m": _finite(nav.min_separation_m) if nav else None,
        "min_clearance_m": _finite(nav.min_clearance_m) if nav else None,
        "truth_min_separation_m": _finite(report.truth_min_separation_m),
        "truth_min_clearance_m": _finite(report.truth_min_clearance_m),
        "crashed": report.crashed,
        "loop": loop_summary(report),
        "notes": report.notes,
        "log": report.log_path,
    }


def uav_line(uav: str, facts: dict[str, Any]) -> str:
    """One UAV's line: where it ended, how far from the goal, and how that is known."""
    if facts["reached_goal"]:
        what = "landed at the goal"
    elif facts["phase"] == "landed":
        what = f"landed en route ({facts['landing_reason']})"
    else:
        what = facts["phase"]
    distance = facts["distance_to_goal_m"]
    if distance is None:
        where = ", never seen"
    else:
        source = (
            "estimate"
            if facts["estimate_reliable"]
            else ("estimate after its positioning was lost: unreliable")
        )
        truth = facts["truth_distance_to_goal_m"]
        beside = f"; ground truth {truth:.2f} m" if truth is not None else ""
        where = f", {distance:.2f} m from the goal ({source}{beside})"
    crashed = ", CRASHED" if facts["crashed"] else ""
    return f"  {uav}: {what}{where}{crashed}"


def format_summary(summary: dict[str, Any]) -> str:
    lines = [
        f"outcome: {summary['outcome']} ({summary['message']})"
        + (f" after {summary['duration_s']:.1f} s" if summary["duration_s"] else "")
    ]
    lines += [uav_line(uav, facts) for uav, facts in summary["uavs"].items()]

    def metres(value: float | None) -> str:
        return f"{value:.3f} m" if value is not None else "n/a"

    truth_sep = summary["truth_min_separation_m"]
    truth_clear = summary["truth_min_clearance_m"]
    lines.append(
        f"min separation {metres(summary['min_separation_m'])} (estimate"
        + (f"; ground truth {metres(truth_sep)})" if truth_sep is not None else ")")
        + f"; min centre-to-obstacle distance {metres(summary['min_clearance_m'])} (estimate"
        + (f"; ground truth {metres(truth_clear)})" if truth_clear is not None else ")")
    )
    if summary["crashed"]:
        lines.append(f"CRASHED (ground truth): {', '.join(summary['crashed'])}")
    loop = summary["loop"]
    if loop:
        err, cpu, age = loop["period_error_ms"], loop["compute_ms"], loop["pose_age_ms"]
        send = loop["send_ms"]
        text = (
            f"loop: {loop['rate_hz']:.2f} Hz over {loop['ticks']} ticks, period error "
            f"p50 {err['p50']:.2f} / p99 {err['p99']:.2f} / max {err['max']:.2f} ms, compute "
            f"p50 {cpu['p50']:.2f} / p99 {cpu['p99']:.2f} ms, posting p50 {send['p50']:.2f} "
            f"/ p99 {send['p99']:.2f} ms"
        )
        if age:
            text += f", pose age p50 {age['p50']:.1f} / p99 {age['p99']:.1f} ms"
        lines.append(text + f", {loop['overruns']} overruns")
        sent = loop["setpoint_period_error_ms"]
        if sent:
            lines.append(
                f"setpoints handed to cflib, per UAV: period error p50 "
                f"{sent['p50']:.2f} / p99 {sent['p99']:.2f} / max {sent['max']:.2f} ms"
            )
    lines += [f"note: {note}" for note in summary["notes"]]
    lines.append(f"log: {summary['log']}")
    return "\n".join(lines)


__all__ = ["UavOutcome", "format_summary", "loop_summary", "summarize", "uav_line"]
