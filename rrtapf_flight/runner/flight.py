"""Fly a mission: plan -> connect -> preflight -> take off -> navigate -> land.

:func:`fly_mission` is the mission state machine of ``rrtapf fly``. Real and simulated drones
take the same path: ``--sim`` only starts the simulator and uses its ``udp://`` URIs. Every way
out after takeoff goes through the landing phase (the ``finally`` of :func:`_flight`): flying
UAVs are landed with the high-level commander, a second signal stops every motor, and a UAV whose
link is gone is left to its firmware watchdog (the log says so). Every way out, from the first
step on, writes the outcome to the flight log.

The outcome tells no more than the measurements show: ``completed`` only when every UAV reached
the goal (the navigator's goal test held for it when the mission ended) and landed; a UAV that
landed en route makes the run ``partial``. Distances are the drones' own estimates, labelled as
such; in ``--sim`` runs the simulator's ground truth is reported beside them.
"""

from __future__ import annotations

import math
import socket
import sys
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from rrtapf_flight import __version__
from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.controller.reference import zone_limits
from rrtapf_flight.errors import LinkError, PreflightError, RrtapfError
from rrtapf_flight.flightlog import FlightLogWriter
from rrtapf_flight.flightlog import default_log_path as flightlog_default_path
from rrtapf_flight.link import PreflightParams, SwarmLinks
from rrtapf_flight.link.board import TelemetryBoard
from rrtapf_flight.link.budget import (
    WARN_FRACTION,
    RadioLoad,
    link_demand,
    observer_demand,
    radio_loads,
)
from rrtapf_flight.link.commands import Takeoff
from rrtapf_flight.link.observer import observer_pairs
from rrtapf_flight.link.realtime import DEFAULT_PRIORITY
from rrtapf_flight.link.workerpool import default_workers
from rrtapf_flight.mission.model import Mission
from rrtapf_flight.planning.plan import UavPlan, plan_mission
from rrtapf_flight.runner.crew import (
    AIRBORNE,
    LANDING_MARGIN_S,
    LOST_AIRBORNE_S,
    Crew,
    Phase,
    now_ns,
)
from rrtapf_flight.runner.guarded_log import GuardedLog
from rrtapf_flight.runner.interrupts import FlightInterrupts, FlightSignal
from rrtapf_flight.runner.live import LiveView
from rrtapf_flight.runner.navigate import NavigationResult, closest_approach_m, navigate
from rrtapf_flight.runner.replanning import ReplanControl
from rrtapf_flight.runner.status import StatusPrinter

TAKEOFF_MARGIN_S = 3.0
"""Takeoff may take this much longer than its commanded duration."""
ONBOARD_CONTROLLERS = {"pid": 1, "mellinger": 2, "keep": None}
"""``control.onboard_controller`` -> the ``stabilizer.controller`` value preflight sets."""
MISSION_END = "mission_end"
"""``landing_reason`` of a UAV landed because the navigation ended (not en route)."""


@dataclass(frozen=True)
class FlightOptions:
    sim: bool = False
    """Fly the simulated Crazyflies (started in a child process at the mission's starts)."""
    uri_overrides: dict[str, str] = field(default_factory=dict)
    log_path: str | None = None
    """Default: logs/<mission>-<UTC time>.mcap."""
    seed: int | None = None
    time_limit_s: float | None = None
    connect_timeout_s: float = 10.0
    toc_cache_dir: str | None = field(
        default_factory=lambda: str(Path.home() / ".cache" / "rrtapf" / "toc")
    )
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
    link_workers: int | None = None
    """Worker processes that own the cflib links (:mod:`rrtapf_flight.link.workerpool`);
    None: one per ``LINKS_PER_WORKER`` UAVs; 0: the links live in the flight process."""
    live: tuple[str, int] | None = None
    """(host, port) to serve the live view on (:mod:`rrtapf_flight.runner.live`); None: off."""
    pump_priority: int = DEFAULT_PRIORITY
    """The ``SCHED_FIFO`` priority each link worker asks for the thread that releases its
    setpoints at their ``control.setpoint_phase`` (0: normal scheduling; refused without
    ``CAP_SYS_NICE`` or an rtprio limit, and then logged: :mod:`rrtapf_flight.link.realtime`)."""
    sim_link: str = "udp"
    """``--sim`` only: ``udp`` (cflib's UDP driver) or ``radio`` (``simradio://``: the
    acknowledged uplink of a Crazyradio, whose sends block while the drone is silent)."""


@dataclass
class UavOutcome:
    """What became of one UAV, as far as the measurements show."""

    phase: str
    """Final phase: landed, lost, stopped, ground, ..."""
    reached_goal: bool
    """The navigator's goal test held for it when the mission ended, and it landed."""
    landing_reason: str | None
    """``mission_end``, or the event that landed it en route (low_battery, ...)."""
    distance_to_goal_m: float | None
    """From its last pose estimate (None without one)."""
    estimate_reliable: bool = True
    """False when the estimate drifted (its positioning was lost)."""
    truth_distance_to_goal_m: float | None = None
    """``--sim``: from the simulator's ground truth."""
    crashed: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {
            "phase": self.phase,
            "reached_goal": self.reached_goal,
            "landing_reason": self.landing_reason,
            "distance_to_goal_m": self.distance_to_goal_m,
            "distance_source": "estimate",
            "estimate_reliable": self.estimate_reliable,
            "truth_distance_to_goal_m": self.truth_distance_to_goal_m,
            "crashed": self.crashed,
        }


@dataclass
class FlightReport:
    outcome: str
    """completed, partial, crashed, time_limit, interrupted, aborted, land_all,
    no_uav_flying, error."""
    message: str
    log_path: str
    uavs: dict[str, UavOutcome]
    navigation: NavigationResult | None = None
    truth_min_separation_m: float | None = None
    truth_min_clearance_m: float | None = None
    crashed: list[str] = field(default_factory=list)
    signal_name: str | None = None
    """The signal that interrupted the run (``interrupted`` only)."""
    notes: list[str] = field(default_factory=list)
    """What the operator should know besides (a rehearsed fault that was never injected)."""

    @property
    def phases(self) -> dict[str, str]:
        return {uav: facts.phase for uav, facts in self.uavs.items()}

    @property
    def success(self) -> bool:
        return (
            self.outcome == "completed"
            and not self.crashed
            and all(u.reached_goal for u in self.uavs.values())
        )


def default_log_path(mission: Mission) -> str:
    """``logs/<mission name, made safe for a file name>-<UTC start>.mcap``: a name such as
    ``../../x`` or ``a/b`` stays one file in ``logs/``."""
    return str(flightlog_default_path(mission.name, datetime.now(timezone.utc)))


def fly_mission(
    mission: Mission,
    options: FlightOptions,
    *,
    sim_server: Any = None,
    stream: TextIO | None = None,
) -> FlightReport:
    """Fly ``mission``; raises for what stops it before takeoff (planning, links, preflight,
    a signal: :class:`FlightSignal`). Whatever happens, the log gets an outcome.

    ``sim_server``: an already started :class:`SimServer` (or :class:`SimProcess`) to fly
    against (tests inject faults into it); with ``options.sim`` and no server, a
    :class:`SimProcess` is started here, so that the simulator does not share the loop's
    interpreter.
    """
    seed = mission.seed if options.seed is None else options.seed
    log_path = options.log_path or default_log_path(mission)
    with ExitStack() as stack:
        interrupts = stack.enter_context(FlightInterrupts())
        simulated = bool(options.sim or sim_server is not None)
        writer, log, printer = _open_log(mission, options, seed, log_path, simulated, stream)
        stack.callback(_close_log, writer, log)
        log.mission(mission, seed=seed)
        try:
            if options.live is not None:
                _serve_live_view(stack, writer, log, options.live, stream)
            log.phase("plan", t_ns=now_ns())
            plans = plan_mission(mission, seed)
            _log_plans(log, plans)
            sim = sim_server
            if sim is None and options.sim:
                from rrtapf_flight.sim import SimProcess

                sim = stack.enter_context(SimProcess.from_mission(mission, **options.sim_options))
            uris, observers = _link_uris(mission, options, sim)
            _log_links(log, mission, uris, observers, stream)
            return _flight(
                mission,
                options,
                plans,
                uris,
                observers,
                log,
                log_path,
                sim,
                seed,
                printer,
                interrupts,
            )
        except RrtapfError as err:
            log.outcome("aborted", str(err), t_ns=now_ns())
            raise
        except FlightSignal as sig:
            log.outcome("interrupted", f"{sig} before takeoff: nothing flew", t_ns=now_ns())
            raise
        except KeyboardInterrupt:
            log.outcome("interrupted", "SIGINT before takeoff: nothing flew", t_ns=now_ns())
            raise
        except BaseException as exc:
            log.outcome("error", f"{type(exc).__name__}: {exc}", t_ns=now_ns())
            raise


def _open_log(
    mission: Mission,
    options: FlightOptions,
    seed: int,
    log_path: str,
    simulated: bool,
    stream: TextIO | None,
) -> tuple[FlightLogWriter, GuardedLog, StatusPrinter | None]:
    """The flight log (its ``run_info`` anchors the one clock), guarded so that a failing disk
    lands the swarm instead of crashing the loop, and the status printer that hears phases."""
    run_info = {
        "command": "fly",
        "version": __version__,
        "sim": simulated,
        "sim_link": options.sim_link if simulated else None,
        "seed": seed,
        "mission_file": mission.source_path,
        **clock_anchor(),
    }
    writer = FlightLogWriter(
        log_path,
        run_info=run_info,
        clock_ns=now_ns,
        log_time_offset_ns=run_info["log_time_offset_ns"],
    )
    printer = StatusPrinter(stream) if options.status else None
    log = GuardedLog(writer, stream, on_phase=printer.phase if printer else None)
    return writer, log, printer


def _serve_live_view(
    stack: ExitStack,
    writer: FlightLogWriter,
    log: GuardedLog,
    host_port: tuple[str, int],
    stream: TextIO | None,
) -> None:
    """Serve the log's channels to a Foxglove viewer (``--live``) until the flight ends."""
    live = LiveView(writer, *host_port)
    stack.callback(live.close, lambda: _close_log(writer, log))  # the log first: its last records
    log.event(now_ns(), "live_view", None, f"serving the flight's channels on {live.url}", "none")
    print(
        f"rrtapf: live view on {live.url} (Foxglove: Open connection, Foxglove WebSocket)",
        file=stream or sys.stderr,
    )


def _log_plans(log: GuardedLog, plans: list[UavPlan]) -> None:
    for plan in plans:
        log.uav_plan(plan)


def _link_uris(
    mission: Mission, options: FlightOptions, sim: Any
) -> tuple[list[str], list[tuple[str, str]]]:
    """Every UAV's URI (the mission's, the simulator's in ``--sim``, ``--uri`` overrides on
    top) and every tracked obstacle's (name, URI)."""
    n = len(mission.uavs)
    default_uris = sim.uris[:n] if sim is not None else [u.uri for u in mission.uavs]
    if sim is not None and options.sim_link == "radio":
        default_uris = [u.replace("udp://", "simradio://", 1) for u in default_uris]
    uris = [
        options.uri_overrides.get(u.id, uri)
        for u, uri in zip(mission.uavs, default_uris, strict=True)
    ]
    observers = observer_pairs(mission.obstacles, options.uri_overrides)
    if sim is not None:  # the carried drones follow the UAVs (their links stay UDP)
        observers = [(name, uri) for (name, _), uri in zip(observers, sim.uris[n:], strict=True)]
    return uris, observers


def _log_links(
    log: GuardedLog,
    mission: Mission,
    uris: list[str],
    observers: list[tuple[str, str]],
    stream: TextIO | None,
) -> None:
    """The URIs, and each Crazyradio's load (a warning on the terminal when near its limit)."""
    named = [*zip((u.id for u in mission.uavs), uris, strict=True), *observers]
    log.event(now_ns(), "links", None, "URIs: " + ", ".join(f"{n}={u}" for n, u in named), "none")
    for load in radio_budget(mission, uris, observers):
        log.event(now_ns(), "radio_budget", None, load.line(), "none")
        if load.fraction > WARN_FRACTION:
            print(f"rrtapf: {load.line()}", file=stream or sys.stderr)


def clock_anchor() -> dict[str, Any]:
    """The log's one clock: Unix time minus monotonic time, sampled once, added to every
    monotonic time the runner logs (log times are then Unix-epoch ns that never jump), with the
    wall-clock start and the host."""
    wall_ns, mono_ns = time.time_ns(), time.monotonic_ns()
    started = datetime.fromtimestamp(wall_ns / 1e9, tz=timezone.utc)
    return {
        "start_time_utc": started.isoformat(timespec="milliseconds"),
        "start_unix_ns": wall_ns,
        "host": socket.gethostname(),
        "log_time_offset_ns": wall_ns - mono_ns,
        "log_time": "Unix epoch ns: the monotonic clock plus log_time_offset_ns",
    }


def _close_log(writer: FlightLogWriter, log: GuardedLog) -> None:
    """Finish the log; after a failure already reported, a failing close is not news."""
    try:
        writer.close()
    except RrtapfError:
        if log.failure is None:
            raise


def _open_swarm(
    ids: list[str],
    uris: list[str],
    observers: list[tuple[str, str]],
    options: FlightOptions,
    log: GuardedLog,
    pose_period_ms: int,
) -> SwarmLinks:
    cache = options.toc_cache_dir
    if cache is not None:
        try:
            Path(cache).mkdir(parents=True, exist_ok=True)
        except OSError:
            cache = None  # not writable: connect without the cache
    try:
        workers = (
            default_workers(len(ids)) if options.link_workers is None else options.link_workers
        )
        return SwarmLinks.open(
            zip(ids, uris, strict=True),
            timeout_s=options.connect_timeout_s,
            toc_cache_dir=cache,
            pose_period_ms=pose_period_ms,
            link_workers=workers,
            observers=observers,
            pump_priority=options.pump_priority,
        )
    except LinkError as err:
        log.event(now_ns(), "connect_failed", None, str(err), "abort")
        raise


def _pose_logger(log: GuardedLog, uav_id: str) -> Callable[[Any], None]:
    """Every pose into the log (on cflib's thread, or a link worker pool's post office)."""

    def on_pose(sample: Any) -> None:
        x, y, z = sample.position_m
        vx, vy, vz = sample.velocity_mps
        log.pose(
            int(sample.t_receive_s * 1e9),
            uav_id,
            x,
            y,
            z,
            vx,
            vy,
            vz,
            math.nan,
            sample.timestamp_ms,
        )

    return on_pose


def _obstacle_pose_logger(log: GuardedLog, obstacle_id: str) -> Callable[[Any], None]:
    def on_pose(sample: Any) -> None:
        log.obstacle_pose(
            int(sample.t_receive_s * 1e9),
            obstacle_id,
            sample.position_m,
            sample.velocity_mps,
            sample.timestamp_ms,
        )

    return on_pose


def _status_logger(log: GuardedLog, uav_id: str) -> Callable[[Any], None]:
    def on_status(sample: Any) -> None:
        log.battery(
            int(sample.t_receive_s * 1e9),
            uav_id,
            sample.battery_v,
            pm_state=sample.pm_state,
            low=sample.pm_state == 3,
        )

    return on_status


def pose_period_ms(mission: Mission) -> int:
    """``control.pose_rate_hz`` as a log period: a multiple of 10 ms in 10..2540."""
    return int(min(2540, max(10, round(100.0 / mission.control.pose_rate_hz) * 10)))


def radio_budget(
    mission: Mission, uris: list[str], observers: list[tuple[str, str]] | None = None
) -> list[RadioLoad]:
    """The load of every Crazyradio the mission's URIs use (:mod:`rrtapf_flight.link.budget`),
    the tracked obstacles' included (``observers``; default: their URIs in the mission)."""
    pose_hz = 1000.0 / pose_period_ms(mission)
    demand = link_demand(mission.control.rate_hz, pose_hz)
    tracked = observer_pairs(mission.obstacles) if observers is None else observers
    return radio_loads(
        zip((u.id for u in mission.uavs), uris, strict=True),
        demand,
        tracked,
        observer_demand(pose_hz),
    )


def _flight(
    mission: Mission,
    options: FlightOptions,
    plans: list[UavPlan],
    uris: list[str],
    observers: list[tuple[str, str]],
    log: GuardedLog,
    log_path: str,
    sim: Any,
    seed: int,
    printer: StatusPrinter | None,
    interrupts: FlightInterrupts,
) -> FlightReport:
    """Connect, preflight, then take off and navigate; every way out of that lands every UAV
    (the ``finally``), and the outcome goes to the log."""
    ids = [u.id for u in mission.uavs]
    log.phase("connect", t_ns=now_ns())
    with _open_swarm(ids, uris, observers, options, log, pose_period_ms(mission)) as swarm:
        board = swarm.board()
        tracks = swarm.observer_board() if swarm.observers else None
        _log_telemetry(swarm, log)
        _log_pump_scheduling(swarm, log, options.pump_priority)
        _preflight(mission, swarm, log)
        crew = _crew(mission, swarm, log)
        navigator = Navigator(mission, [p.smooth_path_m for p in plans], seed)
        replans = ReplanControl.start(mission, navigator, seed, log)  # warm before takeoff
        truth = _TruthRecorder(sim, log, ids, mission)
        result: NavigationResult | None = None
        outcome, message, notes = "error", "the flight ended before navigation", []
        interrupts.count_from_now()
        try:
            result, outcome, message, notes = _take_off_and_navigate(
                crew,
                board,
                tracks,
                navigator,
                interrupts,
                printer,
                truth,
                options,
                sim,
                swarm,
                replans,
            )
        except BaseException as exc:
            outcome, message = "error", f"{type(exc).__name__}: {exc}"
            crew.event("runner_error", None, message, "land_all")
            raise
        finally:
            log.phase("land", t_ns=now_ns())
            for index, state in enumerate(crew.states):
                crew.land(index, MISSION_END if state.phase is Phase.FLYING else outcome)
            if replans is not None:
                replans.close()
            _wait_landed(crew, board, interrupts, truth)
        report = _report(crew, board, truth, result, outcome, message, log_path, interrupts)
        report.notes = notes
        _log_outcome(log, report)
        return report


def _log_telemetry(swarm: SwarmLinks, log: GuardedLog) -> None:
    """Every pose and status sample of the UAVs, and every tracked obstacle's pose, to the log."""
    for link in swarm:
        link.add_pose_listener(_pose_logger(log, link.uav_id))
        link.add_status_listener(_status_logger(log, link.uav_id))
    for observer in swarm.observers:
        observer.add_pose_listener(_obstacle_pose_logger(log, observer.obstacle_id))


RELEASED_UNDER = ": setpoints released under "
"""Between a worker's UAV ids and its pump's scheduling in a ``setpoint_scheduling`` event."""


def _log_pump_scheduling(swarm: SwarmLinks, log: GuardedLog, priority: int) -> None:
    """How each link worker's setpoint pump runs, in the log; a refused real-time priority is
    said once on the terminal too (the flight goes on: its setpoints share the cores)."""
    refused = None
    for uav_ids, scheduling in swarm.pump_scheduling():
        line = f"{', '.join(uav_ids)}{RELEASED_UNDER}{scheduling.detail}"
        log.event(now_ns(), "setpoint_scheduling", None, line, "none")
        if priority > 0 and not scheduling.realtime:
            refused = scheduling.detail
    if refused is not None:
        print(
            f"rrtapf: setpoints released under {refused}: their period may jitter by "
            "milliseconds on a busy machine (--realtime-priority 0 silences this)",
            file=log.stream or sys.stderr,
        )


def _crew(mission: Mission, swarm: SwarmLinks, log: GuardedLog) -> Crew:
    """The crew, each UAV holding the mission's ``yaw`` or else the heading it has now."""
    crew = Crew(mission, list(swarm.links), log, swarm.senders)
    for state, link, uav in zip(crew.states, crew.links, mission.uavs, strict=True):
        status = link.latest_status()
        measured = status.yaw_rad if status is not None else 0.0
        state.yaw_rad = uav.yaw_rad if uav.yaw_rad is not None else measured
    return crew


def _take_off_and_navigate(
    crew: Crew,
    board: TelemetryBoard,
    tracks: TelemetryBoard | None,
    navigator: Navigator,
    interrupts: FlightInterrupts,
    printer: StatusPrinter | None,
    truth: _TruthRecorder,
    options: FlightOptions,
    sim: Any,
    swarm: SwarmLinks,
    replans: ReplanControl | None,
) -> tuple[NavigationResult | None, str, str, list[str]]:
    """Take off; if every UAV is up, run the 50 Hz loop. Returns the navigation's result, the
    outcome and its message, and notes (``--sim`` faults that never came)."""
    mission = crew.mission
    crew.log.phase("takeoff", t_ns=now_ns())
    if not _take_off(crew, board, interrupts, truth):
        if interrupts.count:
            return None, "interrupted", f"{interrupts.name} during takeoff: landing every UAV", []
        return None, "aborted", "takeoff did not complete", []
    crew.log.phase("navigate", t_ns=now_ns())
    hooks = _TickHooks(truth, options, sim)
    if sim is not None and tracks is not None:
        sim.start_motion()  # the carried obstacles set off with the navigation
    result = navigate(
        crew,
        board,
        navigator,
        interrupts,
        printer,
        options.time_limit_s or mission.control.time_limit_s,
        on_tick=hooks,
        tracks=tracks,
        observers=list(swarm.observers),
        replans=replans,
    )
    return result, result.reason, result.message, hooks.report_missed(mission.control.rate_hz)


def _log_outcome(log: GuardedLog, report: FlightReport) -> None:
    result = report.navigation
    log.outcome(
        report.outcome,
        report.message,
        duration_s=result.duration_s if result else None,
        uavs={
            uav: {
                "phase": u.phase,
                "landed": u.phase == "landed",
                "reached_goal": u.reached_goal,
                "landing_reason": u.landing_reason,
                "message": _uav_message(u),
            }
            for uav, u in report.uavs.items()
        },
        t_ns=now_ns(),
    )


def _report(
    crew: Crew,
    board: TelemetryBoard,
    truth: _TruthRecorder,
    result: NavigationResult | None,
    outcome: str,
    message: str,
    log_path: str,
    interrupts: FlightInterrupts,
) -> FlightReport:
    """Per-UAV facts and the run's outcome, no more than the measurements show."""
    mission = crew.mission
    positions = board.snapshot().position_m
    at_goal = result.at_goal if result is not None else {}
    truth_xy = truth.final_positions_xy()
    uavs: dict[str, UavOutcome] = {}
    for i, state in enumerate(crew.states):
        landed = state.phase is Phase.LANDED
        reached = (
            landed
            and state.landing_reason == MISSION_END
            and outcome == "completed"
            and at_goal.get(state.uav_id, False)
        )
        seen = math.isfinite(positions[i, 0])
        uavs[state.uav_id] = UavOutcome(
            phase=state.phase.value,
            reached_goal=bool(reached),
            landing_reason=state.landing_reason,
            distance_to_goal_m=math.dist(positions[i, :2], mission.goal_m) if seen else None,
            estimate_reliable=not state.blind,
            truth_distance_to_goal_m=(
                math.dist(truth_xy[i], mission.goal_m) if truth_xy is not None else None
            ),
            crashed=state.uav_id in truth.crashed,
        )
    if outcome == "completed" and not all(u.reached_goal for u in uavs.values()):
        missed = [uav for uav, u in uavs.items() if not u.reached_goal]
        outcome = "partial"
        message = f"{message}; not at the goal: {', '.join(missed)}"
    if truth.crashed:
        outcome, message = (
            "crashed",
            f"{message}; crashed (ground truth): " + ", ".join(sorted(truth.crashed)),
        )
    report = FlightReport(
        outcome,
        message,
        log_path,
        uavs,
        result,
        signal_name=interrupts.name if outcome == "interrupted" else None,
    )
    truth.fill(report)
    return report


def _uav_message(u: UavOutcome) -> str:
    if u.reached_goal:
        return "reached the goal and landed"
    if u.phase == "landed":
        return f"landed en route ({u.landing_reason})"
    return u.phase


class _TickHooks:
    """What runs after every navigation tick: the ground truth, the ``--sim`` faults due at
    that tick, and the caller's hook. Faults whose tick never came are reported."""

    def __init__(self, truth: _TruthRecorder, options: FlightOptions, sim: Any) -> None:
        self.truth, self.options, self.sim = truth, options, sim
        self.pending: dict[int, list[tuple[int, Any]]] = {}
        for tick, index, fault in options.sim_faults if sim is not None else ():
            self.pending.setdefault(tick, []).append((index, fault))

    def __call__(self, tick: int) -> None:
        self.truth.record_soon()
        for index, fault in self.pending.pop(tick, ()):
            self.sim.inject(index, fault)
            self.truth.log.event(
                now_ns(),
                "sim_fault",
                self.truth.ids[index],
                f"injected {fault} into the simulator",
                "none",
            )
        if self.options.on_tick is not None:
            self.options.on_tick(tick)

    def report_missed(self, rate_hz: float) -> list[str]:
        """Log (and return) every fault the navigation ended before."""
        missed = []
        for tick, faults in sorted(self.pending.items()):
            for index, fault in faults:
                text = (
                    f"{fault} on {self.truth.ids[index]} at {tick / rate_hz:g} s was never "
                    "injected: the navigation had ended"
                )
                self.truth.log.event(
                    now_ns(), "sim_fault_missed", self.truth.ids[index], text, "none"
                )
                missed.append(text)
        return missed


def _preflight(mission: Mission, swarm: SwarmLinks, log: GuardedLog) -> None:
    log.phase("preflight", t_ns=now_ns())
    params = PreflightParams(
        min_battery_v=mission.safety.min_battery_preflight_v,
        start_tolerance_m=mission.safety.start_tolerance_m,
        onboard_controller=ONBOARD_CONTROLLERS[mission.control.onboard_controller],
    )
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


def _take_off(
    crew: Crew, board: TelemetryBoard, interrupts: FlightInterrupts, truth: _TruthRecorder
) -> bool:
    """High-level takeoff of every UAV to its start altitude, after handing each commander
    to the high-level commander; True when all are airborne."""
    control = crew.mission.control
    low, high = zone_limits(crew.mission.zone, control.zone_margin_m)
    altitudes = np.clip(crew.mission.starts_m()[:, 2], low[2], high[2])  # the geofence
    for i, state in enumerate(crew.states):
        crew.set_phase(i, Phase.TAKING_OFF, f"to {altitudes[i]:.2f} m")
        crew.event(
            "commander_handover",
            state.uav_id,
            "notify_setpoint_stop before the "
            "high-level takeoff: a low-level priority left by an earlier session would "
            "make the firmware drop it",
            "none",
        )
        crew.command(
            i, Takeoff(float(altitudes[i]), control.takeoff_duration_s, yaw_rad=state.yaw_rad)
        )
    deadline = time.monotonic() + control.takeoff_duration_s + TAKEOFF_MARGIN_S
    while time.monotonic() < deadline:
        if interrupts.count:
            crew.event("interrupted", None, f"{interrupts.name} during takeoff", "land_all")
            return False
        crew.react_to_failures()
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


def _wait_landed(
    crew: Crew, board: TelemetryBoard, interrupts: FlightInterrupts, truth: _TruthRecorder
) -> None:
    """Wait for every landing UAV to be down (each landing has its own deadline, then its
    motors stop), and for every lost one to have been stopped by its firmware watchdog
    (``LOST_AIRBORNE_S``); a second signal stops every motor."""
    landing_s = max(
        (crew.landing_deadline_s(s) for s in crew.states if s.phase is Phase.LANDING),
        default=time.monotonic(),
    )
    deadline = max(landing_s, time.monotonic() + LOST_AIRBORNE_S) + LANDING_MARGIN_S
    while crew.in_the_air(time.monotonic()).any():
        if interrupts.count >= 2 and crew.mask(*AIRBORNE).any():
            crew.event(
                "interrupted", None, f"second {interrupts.name}: emergency stop", "emergency_stop"
            )
            crew.emergency_stop_all(f"second {interrupts.name}")
            break
        now = time.monotonic()
        if now > deadline:
            crew.event("landing_timeout", None, "landing did not finish in time", "emergency_stop")
            crew.emergency_stop_all("landing timeout")
            break
        crew.react_to_failures()
        telemetry = board.snapshot()
        crew.observe(telemetry.position_m, telemetry.velocity_mps)
        crew.tick_landings(now, telemetry.position_m, now - telemetry.receive_s)
        truth.record()
        time.sleep(0.02)
    if crew.mask(Phase.STOPPED).any():
        _watch_fall(truth)


FALL_S = 1.0
"""After stopping the motors, the runner stays this long (a fall from a 1.5 m ceiling takes
0.55 s), so that the log holds the drones' ends (and, in ``--sim``, their ground truth)."""


def _watch_fall(truth: _TruthRecorder) -> None:
    end = time.monotonic() + FALL_S
    while time.monotonic() < end:
        truth.record()
        time.sleep(0.02)


class _TruthRecorder:
    """Logs the simulator's ground truth (``--sim`` only) and keeps its worst figures."""

    def __init__(self, sim: Any, log: GuardedLog, ids: list[str], mission: Mission):
        self.sim = sim
        self.log = log
        self.ids = ids
        self.centers = mission.obstacle_centers_m()
        """Where the obstacles are (moving ones: by the simulator's truth, each record)."""
        self.radii = mission.obstacle_radii_m()
        self.tracked = bool(mission.tracked_indices())
        self.obstacle_ids = [o.id for o in mission.obstacles]
        self.min_separation_m = math.inf
        self.min_clearance_m = math.inf
        self.crashed: set[str] = set()
        self._last: np.ndarray | None = None
        self._lock = threading.Lock()
        self._wanted = threading.Event()
        self._thread: threading.Thread | None = None
        self._stopped = False

    def record_soon(self) -> None:
        """Record on the recorder's own thread (the 50 Hz loop does not wait for the
        simulator's answer); a request made while one is pending is one request."""
        if self.sim is None:
            return
        if self._thread is None:
            self._thread = threading.Thread(target=self._serve, daemon=True, name="rrtapf-truth")
            self._thread.start()
        self._wanted.set()

    def _serve(self) -> None:
        while True:
            self._wanted.wait()
            self._wanted.clear()
            if self._stopped:
                return
            try:
                self.record()
            except Exception:  # noqa: BLE001 - the simulator has stopped: nothing to record
                return

    def record(self) -> None:
        if self.sim is None:
            return
        with self._lock:
            self._record()

    def _record(self) -> None:
        t_ns = now_ns()
        truths = self.sim.ground_truth()[: len(self.ids)]  # then the carried obstacles
        if self.tracked:
            self.centers = np.array(self.sim.obstacle_truth(), dtype=float).reshape(-1, 2)
            self.log.obstacle_truth(t_ns, self.obstacle_ids, self.centers)
        position = np.array([t.position_m for t in truths])
        self._last = position
        for uav, truth in zip(self.ids, truths, strict=True):
            self.log.truth(t_ns, uav, truth.position_m, truth.velocity_mps, truth.crashed)
            if truth.crashed:
                self.crashed.add(uav)
        airborne = np.array([t.flying and t.position_m[2] > 0.05 for t in truths])
        separation, clearance = closest_approach_m(position[airborne], self.centers, self.radii)
        self.min_separation_m = min(self.min_separation_m, separation)
        self.min_clearance_m = min(self.min_clearance_m, clearance)

    def final_positions_xy(self) -> np.ndarray | None:
        """The last ground truth (x, y) of every UAV (None outside ``--sim``)."""
        if self.sim is None:
            return None
        self.record()
        return None if self._last is None else self._last[:, :2]

    def fill(self, report: FlightReport) -> None:
        if self.sim is None:
            return
        self._stopped = True
        self._wanted.set()
        if self._thread is not None:
            self._thread.join(2.0)
        report.truth_min_separation_m = self.min_separation_m
        report.truth_min_clearance_m = self.min_clearance_m
        report.crashed = sorted(self.crashed)


__all__ = [
    "AIRBORNE",
    "FlightOptions",
    "FlightReport",
    "FlightSignal",
    "UavOutcome",
    "default_log_path",
    "fly_mission",
]
