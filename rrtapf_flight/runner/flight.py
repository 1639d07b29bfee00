"""Fly a mission: plan -> connect -> preflight -> take off -> navigate -> land.

:func:`fly_mission` is the mission state machine of ``rrtapf fly``. Real and simulated drones
take the same path: ``--sim`` only starts the simulator in-process and uses its ``udp://`` URIs.
Every way out after takeoff goes through the landing phase (the ``finally`` of
:func:`_flight`): flying UAVs are landed with the high-level commander, a second Ctrl-C stops
every motor, and a UAV whose link is gone is left to its firmware watchdog (the log says so).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from rrtapf_flight import __version__
from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.controller.reference import zone_limits
from rrtapf_flight.errors import LinkError, PreflightError, RrtapfError
from rrtapf_flight.flightlog import FlightLogWriter
from rrtapf_flight.link import PreflightParams, SwarmLinks
from rrtapf_flight.mission.model import Mission
from rrtapf_flight.planning.plan import UavPlan, plan_mission
from rrtapf_flight.runner.board import TelemetryBoard
from rrtapf_flight.runner.crew import AIRBORNE, Crew, Phase, now_ns
from rrtapf_flight.runner.guarded_log import GuardedLog
from rrtapf_flight.runner.interrupts import FlightInterrupts
from rrtapf_flight.runner.navigate import NavigationResult, closest_approach_m, navigate
from rrtapf_flight.runner.status import StatusPrinter

TAKEOFF_MARGIN_S = 3.0
"""Takeoff (and landing) may take this much longer than its commanded duration."""


@dataclass(frozen=True)
class FlightOptions:
    sim: bool = False
    """Fly the simulated Crazyflies (started in-process at the mission's start points)."""
    uri_overrides: dict[str, str] = field(default_factory=dict)
    log_path: str | None = None
    """Default: logs/<mission>-<UTC time>.mcap."""
    seed: int | None = None
    time_limit_s: float | None = None
    connect_timeout_s: float = 10.0
    toc_cache_dir: str | None = field(
        default_factory=lambda: str(Path.home() / ".cache" / "rrtapf" / "toc"))
    """cflib's TOC cache (keyed by the TOC's CRC): a radio link skips the TOC download after
    the first connect. None: no cache."""
    status: bool = True
    """Print the live status on stderr."""
    sim_options: dict[str, Any] = field(default_factory=dict)
    """Keyword options for :class:`SimServer` (noise, dynamics, ...) in ``--sim`` runs."""
    on_tick: Callable[[int], None] | None = None
    """Called after every navigation tick with its number (a hook for tools and tests)."""
    sim_faults: tuple[tuple[int, int, Any], ...] = ()
    """``--sim`` only: (navigation tick, UAV index, fault) to inject into the simulator."""


@dataclass
class FlightReport:
    outcome: str
    """completed, time_limit, interrupted, aborted, land_all, no_uav_flying, error."""
    message: str
    log_path: str
    phases: dict[str, str]
    """Final phase of every UAV (landed, lost, stopped, ground, ...)."""
    navigation: NavigationResult | None = None
    final_distance_to_goal_m: dict[str, float] = field(default_factory=dict)
    truth_min_separation_m: float | None = None
    truth_min_clearance_m: float | None = None
    crashed: list[str] = field(default_factory=list)

    @property
    def success(self) -> bool:
        every_uav_down = all(p in ("landed", "ground") for p in self.phases.values())
        return self.outcome == "completed" and every_uav_down and not self.crashed


def default_log_path(mission: Mission) -> str:
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    return str(Path("logs") / f"{mission.name}-{stamp}.mcap")


def fly_mission(mission: Mission, options: FlightOptions, *, sim_server: Any = None,
                stream: TextIO | None = None) -> FlightReport:
    """Fly ``mission``; raises for what stops it before takeoff (planning, links, preflight).

    ``sim_server``: an already started :class:`SimServer` (or :class:`SimProcess`) to fly
    against (tests inject faults into it); with ``options.sim`` and no server, a
    :class:`SimProcess` is started here, so that the simulator does not share the loop's
    interpreter.
    """
    seed = mission.seed if options.seed is None else options.seed
    plans = plan_mission(mission, seed)
    log_path = options.log_path or default_log_path(mission)
    with ExitStack() as stack:
        sim = sim_server
        if sim is None and options.sim:
            from rrtapf_flight.sim import SimProcess

            sim = stack.enter_context(SimProcess.from_mission(mission, **options.sim_options))
        default_uris = sim.uris if sim is not None else [u.uri for u in mission.uavs]
        uris = [options.uri_overrides.get(u.id, uri)
                for u, uri in zip(mission.uavs, default_uris, strict=True)]
        run_info = {"command": "fly", "version": __version__, "sim": sim is not None,
                    "uris": uris, "seed": seed, "mission_file": mission.source_path}
        writer = FlightLogWriter(log_path, run_info=run_info)
        log = GuardedLog(writer, stream)
        stack.callback(_close_log, writer, log)
        log.mission(mission, seed=seed)
        for plan in plans:
            log.plan(plan.uav_id, plan.raw_path_m, plan.smooth_path_m,
                     iterations=plan.iterations, nodes=len(plan.nodes_m),
                     planning_time_s=plan.planning_time_s, min_clearance_m=plan.min_clearance_m)
        try:
            return _flight(mission, options, plans, uris, log, log_path, sim, seed, stream)
        except RrtapfError as err:
            log.outcome("aborted", str(err), t_ns=now_ns())
            raise
        except KeyboardInterrupt:
            log.outcome("interrupted", "Ctrl-C before takeoff: nothing flew", t_ns=now_ns())
            raise


def _close_log(writer: FlightLogWriter, log: GuardedLog) -> None:
    """Finish the log; after a failure already reported, a failing close is not news."""
    try:
        writer.close()
    except RrtapfError:
        if log.failure is None:
            raise


def _flight(mission: Mission, options: FlightOptions, plans: list[UavPlan], uris: list[str],
            log: GuardedLog, log_path: str, sim: Any, seed: int,
            stream: TextIO | None) -> FlightReport:
    ids = [u.id for u in mission.uavs]
    log.phase("connect", t_ns=now_ns())
    try:
        cache = options.toc_cache_dir
        if cache is not None:
            try:
                Path(cache).mkdir(parents=True, exist_ok=True)
            except OSError:
                cache = None  # not writable: connect without the cache
        swarm = SwarmLinks.open(zip(ids, uris, strict=True), timeout_s=options.connect_timeout_s,
                                toc_cache_dir=cache)
    except LinkError as err:
        log.event(now_ns(), "connect_failed", None, str(err), "abort")
        raise
    with swarm:
        board = TelemetryBoard(len(ids))
        for index, link in enumerate(swarm):
            link.add_pose_listener(board.pose_listener(index, log, link.uav_id))
            link.add_status_listener(board.status_listener(index, log, link.uav_id))
        _preflight(mission, swarm, log)
        crew = Crew(mission, list(swarm.links), log)
        for state, link in zip(crew.states, crew.links, strict=True):
            status = link.latest_status()
            state.yaw_deg = math.degrees(status.yaw_rad) if status is not None else 0.0
        navigator = Navigator(mission, [p.smooth_path_m for p in plans], seed)
        printer = StatusPrinter(stream) if options.status else None
        time_limit = options.time_limit_s or mission.control.time_limit_s
        result: NavigationResult | None = None
        outcome, message = "error", "the flight ended before navigation"
        truth = _TruthRecorder(sim, log, ids, mission)
        with FlightInterrupts() as interrupts:
            try:
                log.phase("takeoff", t_ns=now_ns())
                if _take_off(crew, board, interrupts, truth):
                    log.phase("navigate", t_ns=now_ns())
                    result = navigate(crew, board, navigator, interrupts, printer, time_limit,
                                      on_tick=_tick_hooks(truth, options, sim))
                    outcome, message = result.reason, result.message
                else:
                    outcome, message = "aborted", "takeoff did not complete"
            except BaseException as exc:
                outcome, message = "error", f"{type(exc).__name__}: {exc}"
                crew.event("runner_error", None, message, "land_all")
                raise
            finally:
                log.phase("land", t_ns=now_ns())
                crew.land_all(outcome)
                _wait_landed(crew, board, interrupts, truth)
        report = FlightReport(outcome, message, log_path,
                              {s.uav_id: s.phase.value for s in crew.states}, result)
        positions = board.snapshot().position_m
        for i, uav in enumerate(ids):
            if math.isfinite(positions[i, 0]):
                report.final_distance_to_goal_m[uav] = math.dist(positions[i, :2], mission.goal_m)
        truth.fill(report)
        log.outcome(outcome, message, duration_s=result.duration_s if result else None,
                    uavs={s.uav_id: {"phase": s.phase.value,
                                     "landed": s.phase is Phase.LANDED} for s in crew.states},
                    t_ns=now_ns())
        return report


def _tick_hooks(truth: _TruthRecorder, options: FlightOptions, sim: Any
                ) -> Callable[[int], None]:
    faults: dict[int, list[tuple[int, Any]]] = {}
    for tick, index, fault in options.sim_faults if sim is not None else ():
        faults.setdefault(tick, []).append((index, fault))

    def hooks(tick: int) -> None:
        truth.record()
        for index, fault in faults.get(tick, ()):
            sim.inject(index, fault)
            truth.log.event(now_ns(), "sim_fault", truth.ids[index],
                            f"injected {fault} into the simulator", "none")
        if options.on_tick is not None:
            options.on_tick(tick)
    return hooks


def _preflight(mission: Mission, swarm: SwarmLinks, log: GuardedLog) -> None:
    log.phase("preflight", t_ns=now_ns())
    params = PreflightParams(min_battery_v=mission.safety.min_battery_preflight_v,
                             start_tolerance_m=mission.safety.start_tolerance_m)
    starts = {u.id: u.start_m for u in mission.uavs}
    results = swarm.preflight(starts, mission.zone, params)
    failures = []
    for uav_id, checks in results.items():
        for check in checks:
            value = check.value if isinstance(check.value, (int, float)) else None
            log.preflight(uav_id, check.check, check.ok, value, check.message, t_ns=now_ns())
            if not check.ok and not check.message.startswith("not run"):
                failures.append(check)
    if failures:
        first = failures[0]
        others = f" (and {len(failures) - 1} more failed checks)" if len(failures) > 1 else ""
        raise PreflightError(first.uav_id, f"{first.check}: {first.message}{others}")


def _take_off(crew: Crew, board: TelemetryBoard, interrupts: FlightInterrupts,
              truth: _TruthRecorder) -> bool:
    """High-level takeoff of every UAV to its start altitude; True when all are airborne."""
    control = crew.mission.control
    low, high = zone_limits(crew.mission.zone, control.zone_margin_m)
    altitudes = np.clip(crew.mission.starts_m()[:, 2], low[2], high[2])  # the geofence
    for i in range(len(crew)):
        crew.set_phase(i, Phase.TAKING_OFF, f"to {altitudes[i]:.2f} m")
        yaw_rad = math.radians(crew.states[i].yaw_deg)
        crew.command(i, "takeoff",
                     lambda link, h=float(altitudes[i]), y=yaw_rad: link.takeoff(
                         h, control.takeoff_duration_s, yaw_rad=y))
    deadline = time.monotonic() + control.takeoff_duration_s + TAKEOFF_MARGIN_S
    while time.monotonic() < deadline:
        if interrupts.count:
            crew.event("interrupted", None, "Ctrl-C during takeoff", "land_all")
            return False
        positions = board.snapshot().position_m
        truth.record()
        for i, state in enumerate(crew.states):
            if state.phase is Phase.TAKING_OFF and positions[i, 2] >= altitudes[i] - 0.05:
                crew.set_phase(i, Phase.FLYING, f"airborne at {positions[i, 2]:.2f} m")
        if not crew.mask(Phase.TAKING_OFF).any():
            return bool(crew.mask(Phase.FLYING).all())
        time.sleep(0.02)
    for state in crew.states:
        if state.phase is Phase.TAKING_OFF:
            crew.event("takeoff_timeout", state.uav_id, "not at its altitude in time", "land_all")
    return False


def _wait_landed(crew: Crew, board: TelemetryBoard, interrupts: FlightInterrupts,
                 truth: _TruthRecorder) -> None:
    """Wait for every landing UAV to be down; a second Ctrl-C stops every motor."""
    deadline = time.monotonic() + crew.mission.control.landing_duration_s + 2 * TAKEOFF_MARGIN_S
    while crew.mask(Phase.LANDING, Phase.TAKING_OFF).any():
        if interrupts.count >= 2:
            crew.event("interrupted", None, "second Ctrl-C: emergency stop", "emergency_stop")
            crew.emergency_stop_all("second Ctrl-C")
            return
        if time.monotonic() > deadline:
            crew.event("landing_timeout", None, "landing did not finish in time",
                       "emergency_stop")
            crew.emergency_stop_all("landing timeout")
            return
        now = time.monotonic()
        telemetry = board.snapshot()
        crew.update_landing(now, telemetry.position_m, now - telemetry.receive_s)
        truth.record()
        time.sleep(0.02)


class _TruthRecorder:
    """Logs the simulator's ground truth (``--sim`` only) and keeps its worst figures."""

    def __init__(self, sim: Any, log: GuardedLog, ids: list[str], mission: Mission):
        self.sim = sim
        self.log = log
        self.ids = ids
        self.centers = mission.obstacle_centers_m()
        self.radii = mission.obstacle_radii_m()
        self.min_separation_m = math.inf
        self.min_clearance_m = math.inf
        self.crashed: set[str] = set()

    def record(self) -> None:
        if self.sim is None:
            return
        t_ns = now_ns()
        truths = self.sim.ground_truth()
        position = np.array([t.position_m for t in truths])
        for uav, truth in zip(self.ids, truths, strict=True):
            self.log.truth(t_ns, uav, truth.position_m, truth.velocity_mps, truth.crashed)
            if truth.crashed:
                self.crashed.add(uav)
        airborne = np.array([t.flying and t.position_m[2] > 0.05 for t in truths])
        separation, clearance = closest_approach_m(position[airborne], self.centers, self.radii)
        self.min_separation_m = min(self.min_separation_m, separation)
        self.min_clearance_m = min(self.min_clearance_m, clearance)

    def fill(self, report: FlightReport) -> None:
        if self.sim is None:
            return
        report.truth_min_separation_m = self.min_separation_m
        report.truth_min_clearance_m = self.min_clearance_m
        report.crashed = sorted(self.crashed)


__all__ = ["AIRBORNE", "FlightOptions", "FlightReport", "default_log_path", "fly_mission"]
