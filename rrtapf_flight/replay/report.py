"""The flight report of ``rrtapf replay LOG``: one dict (the ``--json`` document) and its text.

:func:`build_report` reads a :class:`FlightLog` and computes, per UAV and for the swarm, the
metrics docs/replay.md defines; :func:`format_report` prints them for a terminal. Times in the
report are seconds since the start of navigation (the first loop tick), or since the first
record of the log when it holds no tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rrtapf_flight import metrics
from rrtapf_flight.flightlog import FlightLog
from rrtapf_flight.flightlog import channels as ch
from rrtapf_flight.replay import analysis
from rrtapf_flight.replay.analysis import finite_or_none
from rrtapf_flight.replay.series import FlightSeries, flight_series, obstacle_centers_per_tick

DEFAULT_SPACING_M = 0.05
"""25 times the position noise of a Lighthouse (or simulated) pose, about 2 mm."""


@dataclass(frozen=True)
class ReplayOptions:
    collision_distance_m: float | None = None
    """Collision rule threshold (horizontal centre distance); None: the mission's
    ``control.min_separation_m``."""
    smoothness_spacing_m: float = DEFAULT_SPACING_M
    """Spacing of the points path smoothness and distance flown are measured on (pose noise
    would dominate both on raw samples); 0: every sample."""


def time_origin_ns(log: FlightLog, series: FlightSeries) -> int:
    """Navigation start (first tick), else the log's first record, else 0."""
    if series.count:
        return int(series.t_ns[0])
    span = log.time_range_ns()
    return span[0] if span else 0


def build_report(
    log: FlightLog, options: ReplayOptions | None = None, series: FlightSeries | None = None
) -> dict[str, Any]:
    """The flight report of ``log`` as a JSON-ready dict (see docs/replay.md)."""
    options = options or ReplayOptions()
    mission = log.mission()
    series = series if series is not None else flight_series(log)
    origin = time_origin_ns(log, series)
    collision_m = (
        mission.control.min_separation_m
        if options.collision_distance_m is None
        else options.collision_distance_m
    )
    spacing_m = options.smoothness_spacing_m
    ids = series.uav_ids
    t_s = series.t_s
    navigating = (
        np.column_stack([series.navigating(i) for i in range(len(ids))])
        if series.count
        else np.zeros((0, len(ids)), dtype=bool)
    )
    flown = np.where(navigating[..., None], series.position_m, np.nan)
    equilibrium, at_goal = analysis.goal_tests(series)
    per_uav_eq, swarm_eq = analysis.time_to_equilibrium_s(t_s, equilibrium, series.active)
    per_uav_goal, swarm_goal = analysis.time_to_equilibrium_s(t_s, at_goal, series.active)
    horizontal, spatial = analysis.min_pair_distances_m(flown)
    total_collisions, pair_counts = analysis.collisions(flown[..., :2], collision_m)
    outcome = log.outcome()
    uav_outcomes = {u.get("uav_id"): u for u in (outcome or {}).get("uavs", [])}
    centers, radii = mission.obstacle_centers_m(), mission.obstacle_radii_m()
    if mission.tracked_indices() and series.count:
        centers = obstacle_centers_per_tick(log, series)
    goal_xy = np.asarray(mission.goal_m, dtype=float)

    uavs: dict[str, Any] = {}
    for i, uav in enumerate(ids):
        rows = navigating[:, i]
        xy = series.position_m[rows, i, :2]
        ref_rows = series.active[:, i] & np.all(np.isfinite(series.reference_m[:, i, :2]), axis=1)
        ref_xy = series.reference_m[ref_rows, i, :2]
        poses = log.poses(uav)
        others = {
            ids[j]: {
                "horizontal_m": finite_or_none(horizontal[i, j]),
                "distance_3d_m": finite_or_none(spatial[i, j]),
            }
            for j in range(len(ids))
            if j != i
        }
        uavs[uav] = {
            "outcome": uav_outcomes.get(uav),
            "navigating_ticks": int(rows.sum()),
            "distance_flown_m": analysis.path_length_3d_m(
                analysis.decimate_by_distance(poses.position_m, spacing_m)
            ),
            "navigation_distance_m": metrics.path_length_m(
                analysis.decimate_by_distance(xy, spacing_m)
            ),
            "path_smoothness_rad": _smoothness(xy, spacing_m),
            "reference_smoothness_rad": _smoothness(ref_xy, spacing_m),
            "tracking_error": analysis.tracking_error(series.reference_m[rows, i, :2], xy),
            "min_obstacle_clearance_m": [
                finite_or_none(v)
                for v in analysis.min_obstacle_clearances_m(
                    xy, centers[rows] if centers.ndim == 3 else centers, radii
                )
            ],
            "min_distance_to_uavs_m": others,
            "final_distance_to_goal_m": (float(np.hypot(*(xy[-1] - goal_xy))) if len(xy) else None),
            "time_to_equilibrium_s": per_uav_eq[i],
            "time_to_goal_s": per_uav_goal[i],
            "poses": analysis.pose_stats(poses.t_ns),
            "link": _last_link_stats(log, uav),
            "battery": _battery(log, uav),
        }
    pairs = [
        {
            "uavs": [ids[p["pair"][0]], ids[p["pair"][1]]],
            "collisions": p["count"],
            "min_horizontal_m": finite_or_none(horizontal[p["pair"][0], p["pair"][1]]),
            "min_distance_3d_m": finite_or_none(spatial[p["pair"][0], p["pair"][1]]),
        }
        for p in pair_counts
    ]
    span = log.time_range_ns()
    return {
        "log": str(log.path),
        "format_version": log.format_version,
        "truncated": log.truncated,
        "last_record_s": (span[1] - origin) / 1e9 if span else None,
        "run_info": log.run_info,
        "mission": {
            "name": mission.name,
            "source_path": mission.source_path,
            "uavs": len(mission.uavs),
            "obstacles": len(mission.obstacles),
            "obstacle_ids": [o.id for o in mission.obstacles],
            "seed": log.seed,
        },
        "outcome": None
        if outcome is None
        else {
            "status": outcome.get("status"),
            "message": outcome.get("message"),
            "duration_s": outcome.get("duration_s"),
        },
        "navigation": {
            "ticks": series.count,
            "duration_s": float(t_s[-1]) if series.count else None,
            "time_to_equilibrium_s": swarm_eq,
            "time_to_goal_s": swarm_goal,
        },
        "collision_distance_m": collision_m,
        "smoothness_spacing_m": spacing_m,
        "collisions": total_collisions,
        "uavs": uavs,
        "pairs": pairs,
        "loop": analysis.loop_stats(series, mission.control.rate_hz),
        "events": [
            {
                "t_s": (e[ch.TIME_KEY] - origin) / 1e9,
                "kind": e.get("kind"),
                "uav_id": e.get("uav_id"),
                "message": e.get("message"),
                "reaction": e.get("reaction"),
            }
            for e in log.events()
        ],
    }


def _smoothness(xy_m: np.ndarray, spacing_m: float) -> float | None:
    """Table II's path smoothness on points ``spacing_m`` apart; None without a heading change
    to measure (fewer than three points)."""
    points = analysis.decimate_by_distance(xy_m, spacing_m)
    return metrics.path_smoothness(points) if len(points) >= 3 else None


def _battery(log: FlightLog, uav: str) -> dict[str, Any] | None:
    """First, lowest and last battery voltage of a UAV (None when the log has none)."""
    volts = [
        m["vbat_v"]
        for m in log.messages(ch.BATTERY)
        if m.get("uav_id") == uav and m.get("vbat_v") is not None
    ]
    if not volts:
        return None
    return {"first_v": volts[0], "min_v": min(volts), "last_v": volts[-1], "samples": len(volts)}


def _last_link_stats(log: FlightLog, uav: str) -> dict[str, Any] | None:
    msgs = [m for m in log.messages(ch.LINK_STATS) if m.get("uav_id") == uav]
    if not msgs:
        return None
    last = {k: v for k, v in msgs[-1].items() if k not in ("uav_id", ch.TIME_KEY)}
    last["reports"] = len(msgs)
    return last


def _human(value: Any) -> str:
    """A fact for people: floats to three significant digits (the JSON keeps them whole)."""
    if isinstance(value, float) and not isinstance(value, bool):
        return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.3g}"
    return str(value)


def _num(value: float | None, fmt: str = ".3f", unit: str = "") -> str:
    return "n/a" if value is None else f"{value:{fmt}}{unit}"


def _spread(d: dict[str, float | None], fmt: str = ".3f", unit: str = " m") -> str:
    return (
        f"mean {_num(d['mean'], fmt)} / p95 {_num(d['p95'], fmt)} / max {_num(d['max'], fmt)}{unit}"
    )


def _navigation_lines(report: dict[str, Any], u: dict[str, Any]) -> list[str]:
    """The lines of one UAV that navigated."""
    lines = []
    lines.append(
        f"  distance flown {u['distance_flown_m']:.2f} m (navigation "
        f"{u['navigation_distance_m']:.2f} m horizontal; points "
        f"{report['smoothness_spacing_m']:g} m apart), final distance to goal "
        f"{_num(u['final_distance_to_goal_m'], '.3f', ' m')}"
    )
    lines.append(
        f"  path smoothness {_num(u['path_smoothness_rad'], '.4f', ' rad')} (reference "
        f"{_num(u['reference_smoothness_rad'], '.4f', ' rad')})"
    )
    te = u["tracking_error"]
    lines.append(
        f"  tracking error |reference - pose| {_spread(te['norm_m'])}; "
        f"x {_spread(te['x_m'], unit='')}; y {_spread(te['y_m'], unit='')}"
    )
    clear = (
        ", ".join(
            f"{name} {_num(v)}"
            for name, v in zip(
                report["mission"].get("obstacle_ids")
                or [f"#{k + 1}" for k in range(len(u["min_obstacle_clearance_m"]))],
                u["min_obstacle_clearance_m"],
                strict=True,
            )
        )
        or "no obstacles"
    )
    lines.append(f"  min clearance to obstacle surfaces (m): {clear}")
    near = (
        ", ".join(
            f"{o} {_num(d['horizontal_m'])} (3-D {_num(d['distance_3d_m'])})"
            for o, d in u["min_distance_to_uavs_m"].items()
        )
        or "no other UAV"
    )
    lines.append(f"  min distance to UAVs (m, horizontal): {near}")
    lines.append(
        "  at force equilibrium in the safe zone from "
        f"{_num(u['time_to_equilibrium_s'], '.2f', ' s')}, at the goal from "
        f"{_num(u['time_to_goal_s'], '.2f', ' s')}"
    )
    return lines


def format_report(report: dict[str, Any]) -> str:
    """The report for a terminal, one fact per line."""
    lines = []
    info = report["run_info"] or {}
    kind = "sim" if info.get("sim") else "real"
    lines.append(f"flight log {report['log']} (format {report['format_version']}, {kind} flight)")
    if report["truncated"]:
        lines.append(
            "TRUNCATED: the log ends without its summary (the writer did not close it); "
            f"replayed up to its last complete record, "
            f"t = {_num(report['last_record_s'], '.2f', ' s')}"
        )
    started = info.get("start_time_utc")
    lines.append(
        "times: seconds from the start of navigation"
        + (
            f"; the flight started {started} on {info.get('host', 'an unnamed host')}"
            if started
            else ""
        )
    )
    m = report["mission"]
    lines.append(
        f"mission {m['name']} ({m['source_path']}): {m['uavs']} UAVs, "
        f"{m['obstacles']} obstacles, seed {m['seed']}"
    )
    out = report["outcome"]
    if out is None:
        lines.append("outcome: not recorded")
    else:
        lines.append(
            f"outcome: {out['status']} ({out['message']}), duration "
            f"{_num(out['duration_s'], '.2f', ' s')}"
        )
    nav = report["navigation"]
    lines.append(
        f"navigation: {nav['ticks']} ticks over {_num(nav['duration_s'], '.2f', ' s')}; "
        "swarm at force equilibrium in the safe zone from "
        f"{_num(nav['time_to_equilibrium_s'], '.2f', ' s')}, at the goal (equilibrium "
        f"or settled) from {_num(nav['time_to_goal_s'], '.2f', ' s')}"
    )
    lines.append(
        f"collisions (horizontal centre distance < {report['collision_distance_m']:g} m, "
        f"the paper's rule): {report['collisions']}"
    )
    for uav, u in report["uavs"].items():
        facts = u["outcome"] or {}
        state = ", ".join(
            f"{k} {_human(v)}" for k, v in facts.items() if k not in ("uav_id", "message")
        )
        lines.append(f"{uav}: {state or 'no outcome'}")
        if u["navigating_ticks"]:
            lines += _navigation_lines(report, u)
        else:
            lines.append("  did not navigate")
        p = u["poses"]
        text = (
            f"  poses {p['poses']} at {_num(p['rate_hz'], '.1f', ' Hz')}, longest gap "
            f"{_num(p['max_gap_s'], '.3f', ' s')}"
        )
        battery = u["battery"]
        if battery:
            text += (
                f"; battery {battery['first_v']:.2f} V -> {battery['last_v']:.2f} V "
                f"(min {battery['min_v']:.2f} V)"
            )
        link = u["link"]
        if link:
            text += "; link " + ", ".join(
                f"{k} {_human(v)}" for k, v in link.items() if v is not None
            )
        lines.append(text)
    loop = report["loop"]
    lines.append(
        f"loop: {_num(loop['rate_hz'], '.2f', ' Hz')} (nominal {loop['nominal_rate_hz']:g}), "
        f"{loop['ticks']} ticks, {loop['overruns']} overruns; jitter "
        f"{_spread(loop['jitter_ms'], '.2f', ' ms')}; compute "
        f"{_spread(loop['compute_ms'], '.2f', ' ms')}; pose age "
        f"{_spread(loop['pose_age_ms'], '.1f', ' ms')}"
    )
    events = report["events"]
    lines.append(f"safety events: {len(events)}")
    for e in events:
        lines.append(
            f"  {e['t_s']:+8.2f} s  {e['kind']}  {e['uav_id'] or 'swarm'}: "
            f"{e['message']} -> {e['reaction']}"
        )
    return "\n".join(lines)
