"""The 50 Hz navigation loop: poses -> monitors -> one APF tick for all UAVs -> setpoints.

Each tick, on an absolute schedule (:class:`RateSchedule`): read the latest pose of every UAV
(kept by the links' log callbacks), run the safety monitors and apply their reactions, run one
:class:`Navigator` tick, send a position setpoint to every flying UAV, and log the inputs,
forces, references, setpoints and loop timing. The loop ends on force equilibrium of every
flying UAV inside the safe zone (held for ``GOAL_DWELL_S``), on the time limit, on Ctrl-C, on a
``land_all`` reaction, or when no UAV is left flying; the caller lands whatever still flies.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.metrics import obstacle_clearances_m
from rrtapf_flight.runner import monitors
from rrtapf_flight.runner.board import TelemetryBoard
from rrtapf_flight.runner.crew import Crew, Phase, now_ns
from rrtapf_flight.runner.interrupts import FlightInterrupts
from rrtapf_flight.runner.schedule import MonotonicClock, RateSchedule
from rrtapf_flight.runner.status import StatusPrinter

LINK_STATS_EVERY = 50
"""Ticks between two /rrtapf/link_stats records per UAV (1 s at 50 Hz)."""
GOAL_DWELL_S = 0.5
"""Every flying UAV must stay at equilibrium in the safe zone this long to end the mission."""


@dataclass
class NavigationResult:
    reason: str
    """completed, time_limit, interrupted, land_all, no_uav_flying."""
    message: str
    ticks: int
    duration_s: float
    nominal_period_s: float = 0.02
    min_separation_m: float = math.inf
    """Smallest 3-D distance between two measured UAV poses during navigation."""
    min_clearance_m: float = math.inf
    """Smallest horizontal distance of a measured pose to an obstacle surface."""
    periods_s: list[float] = field(default_factory=list)
    compute_s: list[float] = field(default_factory=list)
    """Per tick: poses read, monitors, navigator tick (everything before the first send)."""
    send_s: list[float] = field(default_factory=list)
    """Per tick: handing the setpoints to cflib (socket or radio writes)."""
    pose_ages_s: list[float] = field(default_factory=list)
    """Per tick and flying UAV: age of the pose the tick used, at the start of the tick."""
    latency_s: list[float] = field(default_factory=list)
    """Per tick and flying UAV: from the pose's arrival to its setpoint handed to cflib."""
    overruns: int = 0


def navigate(
    crew: Crew,
    board: TelemetryBoard,
    navigator: Navigator,
    interrupts: FlightInterrupts,
    status: StatusPrinter | None,
    time_limit_s: float,
    on_tick: Callable[[int], None] | None = None,
) -> NavigationResult:
    """Run the loop until one of its end conditions; ``on_tick(tick)`` runs after each tick's
    work (the ``--sim`` ground-truth recorder, and hooks of the caller)."""
    mission = crew.mission
    log = crew.log
    n = len(crew)
    ids = crew.ids
    schedule = RateSchedule(mission.control.rate_hz, MonotonicClock())
    centers = mission.obstacle_centers_m()
    radii = mission.obstacle_radii_m()
    heights = np.array([o.height_m if o.height_m is not None else math.inf
                        for o in mission.obstacles])
    conditions: frozenset = frozenset()
    """The monitor conditions in force (each is reported when it starts)."""
    result = NavigationResult("time_limit", "", 0, 0.0, schedule.period_s)
    consecutive_overruns = 0
    blind: set[int] = set()
    """UAVs that lost their positioning (they land on a drifting estimate)."""
    goal_since: float | None = None
    started = time.monotonic()
    while True:
        timing = schedule.wait()
        t0 = time.perf_counter()
        now = time.monotonic()
        t_ns = now_ns()
        tick = timing.tick
        telemetry = board.snapshot()
        position, velocity = telemetry.position_m, telemetry.velocity_mps
        received = np.isfinite(telemetry.receive_s)
        ages = np.where(received, now - telemetry.receive_s, np.inf)
        battery = telemetry.battery_v
        link_up = np.array([link.is_connected for link in crew.links])
        crew.update_landing(now, position, ages)
        land_all_reason = None
        for i in np.nonzero(crew.mask(Phase.LANDING) & ~link_up)[0]:
            reaction = "land_all" if mission.safety.on_link_loss == "land_all" else "none"
            crew.set_phase(i, Phase.LOST, "link lost while landing; left to the firmware")
            crew.event("link_lost", ids[i], "link lost while landing; the UAV is left to its "
                       "firmware watchdog", reaction)
            if reaction == "land_all":
                land_all_reason = ("land_all", f"link_lost: {ids[i]}")
        flying = crew.mask(Phase.FLYING)
        in_air = crew.in_the_air(now)
        overran = timing.overrun
        consecutive_overruns = consecutive_overruns + 1 if overran else 0
        snapshot = monitors.TickSnapshot(ids, flying, position, ages, battery, link_up,
                                         consecutive_overruns, telemetry.positioning_ok,
                                         in_air)
        events, conditions = monitors.check(
            snapshot, mission.safety, mission.control.min_separation_m, mission.zone, centers,
            radii, heights, conditions)
        stop_reason = land_all_reason
        for event in events:
            crew.event(event.kind, event.uav_id, event.message, event.reaction)
            index = ids.index(event.uav_id) if event.uav_id in ids else None
            if event.kind == "positioning_lost" and index is not None:
                blind.add(index)
            if event.kind == "link_lost" and index is not None:
                crew.set_phase(index, Phase.LOST, "link lost; left to the firmware watchdog")
            if event.reaction == "land_uav" and index is not None:
                crew.land(index, event.kind)
            elif event.reaction == "land_all":
                stop_reason = ("land_all", f"{event.kind}: {event.message}")
        holding = {ids.index(uav) for kind, uav in conditions
                   if kind == "stale_pose_hold" and uav in ids}
        landing = crew.mask(Phase.LANDING)
        if any(landing[i] for i in blind):
            # a UAV without positioning lands where its drifting estimate says: the others
            # hold their positions until it is down, rather than fly past it
            holding.update(np.nonzero(crew.mask(Phase.FLYING))[0].tolist())

        measured_xy = position[:, :2].copy()
        for i in holding:
            measured_xy[i] = np.nan  # the reference waits for a UAV we cannot see
        flying = crew.mask(Phase.FLYING)
        present = in_air  # this tick's events only move UAVs between phases in the air
        out = navigator.tick(measured_xy, flying, present)
        compute = time.perf_counter() - t0
        for i in np.nonzero(flying)[0]:
            state = crew.states[i]
            target = out.setpoints_m[i]
            x, y, z = (float(v) for v in target)
            yaw = state.yaw_deg
            if crew.command(i, "send_position_setpoint",
                            lambda link, x=x, y=y, z=z, yaw=yaw: link.send_position_setpoint(
                                x, y, z, yaw)):
                if received[i]:
                    result.latency_s.append(time.monotonic() - telemetry.receive_s[i])
        send = time.perf_counter() - t0 - compute
        for i in np.nonzero(flying & crew.mask(Phase.LOST))[0]:  # the link went while sending
            reaction = "land_all" if mission.safety.on_link_loss == "land_all" else "none"
            crew.event("link_lost", ids[i], "link lost while sending its setpoint; the UAV is "
                       "left to its firmware watchdog", reaction)
            if reaction == "land_all" and stop_reason is None:
                stop_reason = ("land_all", f"link_lost: {ids[i]}")

        used = np.column_stack([measured_xy, position[:, 2]])
        receive_ns = [int(t * 1e9) if ok else None for t, ok in zip(telemetry.receive_s,
                                                                     received, strict=True)]
        estimator_ms = [int(ts) if ts >= 0 else None for ts in telemetry.timestamp_ms]
        log.tick_input(t_ns, tick, ids, used, velocity, np.zeros(n), receive_ns, estimator_ms,
                       flying, present)
        forces = out.forces
        log.apf_forces(t_ns, tick, ids, forces, in_safe_zone=out.in_safe_zone,
                       at_goal=out.at_goal)
        refs = out.references
        log.references(t_ns, tick, ids, np.column_stack([refs.position_m, navigator.altitudes_m]),
                       np.column_stack([refs.velocity_mps, np.zeros(n)]), waiting=refs.waiting)
        sent = np.nonzero(flying)[0]
        log.setpoints(t_ns, tick, [ids[i] for i in sent], out.setpoints_m[sent])
        seen_ages = ages[flying & np.isfinite(ages)]
        max_age = float(seen_ages.max()) if len(seen_ages) else None
        log.loop(t_ns, tick, timing.period_s, compute, overran,
                 lateness_s=timing.start_s - timing.due_s, max_pose_age_s=max_age)
        log.flush()
        if log.failure is not None and stop_reason is None:
            stop_reason = ("land_all", f"the flight log failed: {log.failure}")

        result.ticks = tick + 1
        result.periods_s.append(timing.period_s)
        result.compute_s.append(compute)
        result.send_s.append(send)
        result.pose_ages_s.extend(seen_ages.tolist())
        _update_minima(result, position, flying, centers, radii)
        if tick % LINK_STATS_EVERY == 0:
            _log_link_stats(crew, t_ns)
        if on_tick is not None:
            on_tick(tick)
        if status is not None:
            status.update(now - started, crew, position, velocity, battery, refs.position_m,
                          mission.goal_m, 1.0 / timing.period_s if timing.period_s > 0 else 0.0)

        if interrupts.count:
            return _finish(result, "interrupted", "Ctrl-C: landing every UAV", started,
                           schedule)
        if stop_reason is not None:
            return _finish(result, *stop_reason, started, schedule)
        flying = crew.mask(Phase.FLYING)
        if not flying.any():
            return _finish(result, "no_uav_flying", "no UAV is left flying", started, schedule)
        if np.all(out.at_goal[flying]):
            goal_since = now if goal_since is None else goal_since
            if now - goal_since >= GOAL_DWELL_S:
                return _finish(result, "completed", "every UAV at equilibrium (or settled) "
                               "in the safe zone", started, schedule)
        else:
            goal_since = None
        if now - started > time_limit_s:
            return _finish(result, "time_limit", f"time limit of {time_limit_s:g} s", started,
                           schedule)


def _log_link_stats(crew: Crew, t_ns: int) -> None:
    for link, uav, state in zip(crew.links, crew.ids, crew.states, strict=True):
        stats = link.stats()
        previous = state.pose_samples_logged
        state.pose_samples_logged = stats.pose_samples
        rate = None
        if previous is not None:
            window_s = LINK_STATS_EVERY / crew.mission.control.rate_hz
            rate = (stats.pose_samples - previous) / window_s
        crew.log.link_stats(t_ns, uav, connected=link.is_connected, pose_rate_hz=rate,
                            rx_packets=stats.packets_received,
                            link_quality=stats.link_quality_pct, latency_ms=stats.latency_p95_ms)


def _finish(result: NavigationResult, reason: str, message: str, started: float,
            schedule: RateSchedule) -> NavigationResult:
    result.reason = reason
    result.message = message
    result.duration_s = time.monotonic() - started
    result.overruns = schedule.overruns
    return result


def closest_approach_m(points_m: np.ndarray, centers_m: np.ndarray, radii_m: np.ndarray
                       ) -> tuple[float, float]:
    """(smallest 3-D distance between two of the (K, 3) points, smallest horizontal distance
    of a point to an obstacle surface); inf where there is nothing to measure."""
    separation = clearance = math.inf
    if len(points_m) > 1:
        delta = points_m[:, None, :] - points_m[None, :, :]
        distance = np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))
        separation = float(distance[np.triu_indices(len(points_m), k=1)].min())
    if len(points_m) and len(radii_m):
        clearance = float(obstacle_clearances_m(points_m[None, :, :2], centers_m, radii_m).min())
    return separation, clearance


def _update_minima(result: NavigationResult, position: np.ndarray, flying: np.ndarray,
                   centers: np.ndarray, radii: np.ndarray) -> None:
    seen = position[flying & np.all(np.isfinite(position), axis=1)]
    separation, clearance = closest_approach_m(seen, centers, radii)
    result.min_separation_m = min(result.min_separation_m, separation)
    result.min_clearance_m = min(result.min_clearance_m, clearance)
