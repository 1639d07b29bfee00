"""The 50 Hz navigation loop: poses -> monitors -> one APF tick for all UAVs -> setpoints.

Each tick, on an absolute schedule (:class:`RateSchedule`), :class:`NavigationLoop` runs five
named steps: **read** the latest pose of every UAV (kept by the links' log callbacks),
**monitor** (the safety monitors, failed commands, landings in progress) and react, one
:class:`Navigator` tick (**navigate**), **command** (post a full-state setpoint, position with
velocity and acceleration feed-forward, to every flying UAV's sender: never a blocking call), and
**log** the inputs, forces, references, setpoints and loop timing. The loop ends on force
equilibrium of every flying UAV inside the safe zone (held for ``GOAL_DWELL_S``), on the time
limit, on Ctrl-C, on a ``land_all`` reaction, or when no UAV is left flying; the caller lands
whatever still flies.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from rrtapf_flight.controller.navigator import Navigator, NavigatorTick
from rrtapf_flight.controller.obstacles import ObstacleScene, ObstacleTracks
from rrtapf_flight.link.board import Telemetry, TelemetryBoard
from rrtapf_flight.link.commands import FullState
from rrtapf_flight.link.observer import ObserverLink, TrackSource
from rrtapf_flight.metrics import obstacle_clearances_m
from rrtapf_flight.runner import monitors
from rrtapf_flight.runner.crew import Crew, Phase, now_ns
from rrtapf_flight.runner.interrupts import FlightInterrupts
from rrtapf_flight.runner.replanning import ReplanControl
from rrtapf_flight.runner.schedule import MonotonicClock, RateSchedule, TickTiming
from rrtapf_flight.runner.status import StatusPrinter

LINK_STATS_EVERY = 50
"""Ticks between two /rrtapf/link_stats records per UAV (1 s at 50 Hz)."""
GOAL_DWELL_S = 0.5
"""Every flying UAV must stay at equilibrium in the safe zone this long to end the mission."""
SEND_BLOCKED_S = 0.1
"""A send that has waited this long is reported (``send_blocked``): the link is stalling."""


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
    """Smallest horizontal distance of a measured UAV centre to an obstacle surface."""
    periods_s: list[float] = field(default_factory=list)
    compute_s: list[float] = field(default_factory=list)
    """Per tick: poses read, monitors, navigator tick (everything before the first post)."""
    send_s: list[float] = field(default_factory=list)
    """Per tick: posting the setpoints to the links' senders."""
    pose_ages_s: list[float] = field(default_factory=list)
    """Per tick and flying UAV: age of the pose the tick used, at the start of the tick."""
    latency_s: list[float] = field(default_factory=list)
    """Per tick and flying UAV: from the pose's arrival to its setpoint posted."""
    overruns: int = 0
    setpoint_sent_s: dict[str, list[float]] = field(default_factory=dict)
    """Per UAV: when each of its setpoints was handed to cflib during the navigation (its
    sender's clock); the periods between them show a link that stalled."""
    at_goal: dict[str, bool] = field(default_factory=dict)
    """Per UAV: at the goal (the navigator's test) at the last tick it was flying."""
    replans: int = 0
    """Re-plans asked for during the navigation."""
    replan_latencies_s: list[float] = field(default_factory=list)
    """Per applied re-plan: from the request to the new path in use."""


@dataclass(frozen=True)
class TickInputs:
    """What one tick read, at its start."""

    timing: TickTiming
    t0_perf_s: float
    now_s: float
    t_ns: int
    telemetry: Telemetry
    received: np.ndarray
    """(N,) bool: a pose ever arrived."""
    ages_s: np.ndarray
    link_up: np.ndarray
    in_air: np.ndarray
    """(N,) bool: :meth:`Crew.in_the_air` at the start of the tick (the APF's robots)."""
    obstacles: ObstacleScene
    """Where every obstacle is this tick (tracked ones from their latest poses)."""


class NavigationLoop:
    """The loop of one navigation phase; :meth:`run` returns when one end condition holds."""

    def __init__(
        self,
        crew: Crew,
        board: TelemetryBoard,
        navigator: Navigator,
        interrupts: FlightInterrupts,
        status: StatusPrinter | None,
        time_limit_s: float,
        on_tick: Callable[[int], None] | None = None,
        tracks: TrackSource | None = None,
        observers: Sequence[ObserverLink] = (),
        replans: ReplanControl | None = None,
    ) -> None:
        mission = crew.mission
        self.crew, self.board, self.navigator = crew, board, navigator
        self.interrupts, self.status, self.on_tick = interrupts, status, on_tick
        self.time_limit_s = time_limit_s
        self.schedule = RateSchedule(mission.control.rate_hz, MonotonicClock())
        self.radii = mission.obstacle_radii_m()
        self.heights = np.array(
            [o.height_m if o.height_m is not None else math.inf for o in mission.obstacles]
        )
        self.tracks, self.observers, self.replans = tracks, list(observers), replans
        self.obstacle_tracks = ObstacleTracks(mission)
        self.stale_obstacles: set[int] = set()
        self.lost_observers: set[int] = set()
        self.tracks_seen: Telemetry | None = None
        """The tracked obstacles' latest telemetry (read each tick)."""
        self.conditions: frozenset = frozenset()
        """The monitor conditions in force (each is reported when it starts)."""
        self.result = NavigationResult("time_limit", "", 0, 0.0, self.schedule.period_s)
        self.consecutive_overruns = 0
        self.blind_since: dict[int, float] = {}
        """UAVs coming down blind (positioning lost), and since when the others hold."""
        self.blocked: set[int] = set()
        self.goal_since: float | None = None
        self.started = time.monotonic()

    def run(self) -> NavigationResult:
        self.started = time.monotonic()
        while True:
            inputs = self._read(self.schedule.wait())
            holding = self._monitor(inputs)
            if self.replans is not None:  # new paths start at a tick boundary
                self.replans.apply(inputs.timing.tick, inputs.now_s, inputs.t_ns)
            out, measured_xy = self._navigate(inputs, holding)
            compute = time.perf_counter() - inputs.t0_perf_s
            self._command(inputs, out)
            if self.replans is not None:
                self.replans.check(
                    inputs.timing.tick,
                    inputs.now_s,
                    out,
                    inputs.obstacles,
                    self.crew.mask(Phase.FLYING),
                )
            time.sleep(0)  # let the senders take the GIL now, before the logging
            send = time.perf_counter() - inputs.t0_perf_s - compute
            self._log(inputs, out, measured_xy, compute)
            self._record(inputs, out, compute, send)
            end = self._end(inputs, out)
            if end is not None:
                return self._finish(*end)

    # ---- read

    def _read(self, timing: TickTiming) -> TickInputs:
        t0 = time.perf_counter()
        now = time.monotonic()
        telemetry = self.board.snapshot()
        received = np.isfinite(telemetry.receive_s)
        ages = np.where(received, now - telemetry.receive_s, np.inf)
        link_up = np.array([link.is_connected for link in self.crew.links])
        overran = timing.overrun
        self.consecutive_overruns = self.consecutive_overruns + 1 if overran else 0
        return TickInputs(
            timing,
            t0,
            now,
            now_ns(),
            telemetry,
            received,
            ages,
            link_up,
            self.crew.in_the_air(now),
            self._obstacles(now),
        )

    def _obstacles(self, now_s: float) -> ObstacleScene:
        if self.tracks is None:
            return self.obstacle_tracks.fixed_scene()
        seen = self.tracks.snapshot()
        self.tracks_seen = seen
        ages = np.where(np.isfinite(seen.receive_s), now_s - seen.receive_s, np.inf)
        return self.obstacle_tracks.scene(seen.position_m, seen.velocity_mps, ages)

    # ---- monitor and react

    def _monitor(self, inputs: TickInputs) -> set[int]:
        """Failed commands, landings in progress, the safety monitors and their reactions;
        returns the UAVs whose references hold this tick."""
        crew, mission = self.crew, self.crew.mission
        telemetry = inputs.telemetry
        crew.react_to_failures()
        crew.observe(telemetry.position_m, telemetry.velocity_mps)
        crew.tick_landings(
            inputs.now_s, telemetry.position_m, inputs.ages_s, self._release_s(inputs)
        )
        self._watch_senders()
        self._watch_obstacles(inputs.obstacles)
        if self.tracks is not None:
            crew.see_obstacles(inputs.obstacles.centers_m, inputs.obstacles.radii_m)
        snapshot = monitors.TickSnapshot(
            crew.ids,
            crew.mask(Phase.FLYING),
            telemetry.position_m,
            inputs.ages_s,
            telemetry.battery_v,
            inputs.link_up,
            self.consecutive_overruns,
            telemetry.positioning_ok,
            inputs.in_air,
            crew.mask(Phase.LANDING),
        )
        events, self.conditions = monitors.check(
            snapshot,
            mission.safety,
            mission.control.min_separation_m,
            mission.zone,
            inputs.obstacles.centers_m,
            self.radii,
            self.heights,
            self.conditions,
            self.obstacle_tracks.moving,
            self.obstacle_tracks.ids,
            inputs.obstacles.velocities_mps,
            mission.control.landing_duration_s,
        )
        for event in events:
            self._react(event, inputs)
        holding = {
            crew.index(uav)
            for kind, uav in self.conditions
            if kind == "stale_pose_hold" and uav in crew.ids
        }
        return holding | self._held_for_blind(inputs.now_s)

    def _react(self, event: monitors.MonitorEvent, inputs: TickInputs) -> None:
        crew = self.crew
        index = crew.index(event.uav_id)
        if event.kind == "link_lost" and index is not None:
            reason = crew.links[index].link_lost_reason
            crew.lose(index, f"link lost ({reason})" if reason else event.message)
            return
        crew.event(event.kind, event.uav_id, event.message, event.reaction)
        if event.kind == "positioning_lost" and index is not None:
            x, y = inputs.telemetry.position_m[index, :2]
            crew.land_blind(
                index, event.kind, (float(x), float(y), float(self.navigator.altitudes_m[index]))
            )
            self.blind_since[index] = inputs.now_s
            if crew.mission.safety.on_positioning_loss == "land_all":
                crew.request_stop("land_all", f"positioning_lost: {event.uav_id}")
        elif event.reaction == "land_uav" and index is not None:
            crew.land(index, event.kind)
        elif event.reaction == "land_all":
            crew.request_stop("land_all", f"{event.kind}: {event.message}")

    def _held_for_blind(self, now_s: float) -> set[int]:
        """While a blind UAV comes down (at most ``safety.blind_hold_s``), the others hold:
        its estimate, which they avoid, drifts."""
        crew = self.crew
        limit = crew.mission.safety.blind_hold_s
        waiting = [
            i
            for i, since in self.blind_since.items()
            if crew.states[i].phase is Phase.LANDING and now_s - since < limit
        ]
        if not waiting:
            self.blind_since = {
                i: s for i, s in self.blind_since.items() if crew.states[i].phase is Phase.LANDING
            }
            return set()
        return set(np.nonzero(crew.mask(Phase.FLYING))[0].tolist())

    def _watch_senders(self) -> None:
        """Report a link whose send has been blocked for ``SEND_BLOCKED_S`` (once per stall)."""
        crew = self.crew
        for index, sender in enumerate(crew.senders):
            blocked = sender.blocked_for_s()
            if blocked >= SEND_BLOCKED_S and index not in self.blocked:
                self.blocked.add(index)
                crew.event(
                    "send_blocked",
                    crew.ids[index],
                    f"a send has waited {blocked:.2f} "
                    "s: the link is stalling (the other UAVs are not held up)",
                    "none",
                )
            elif blocked < SEND_BLOCKED_S:
                self.blocked.discard(index)

    def _watch_obstacles(self, scene: ObstacleScene) -> None:
        """Report a tracked obstacle whose pose goes stale (it is grown, never dropped), and
        one whose link is lost; and when it is seen again."""
        crew, ids = self.crew, self.obstacle_tracks.ids
        stale = set(np.flatnonzero(scene.stale).tolist())
        for k in sorted(stale - self.stale_obstacles):
            crew.event(
                "obstacle_stale",
                None,
                f"{ids[k]}: its pose is {scene.ages_s[k]:.2f} s "
                f"old: avoided {scene.radii_m[k] - self.radii[k]:.2f} m wider, at its "
                "last known place, until a fresh pose arrives",
                "inflate",
            )
        for k in sorted(self.stale_obstacles - stale):
            crew.event("obstacle_fresh", None, f"{ids[k]}: fresh poses again", "none")
        self.stale_obstacles = stale
        policy = crew.mission.safety.on_obstacle_loss
        for j, observer in enumerate(self.observers):
            if j in self.lost_observers:
                continue
            if not observer.is_connected:
                kind, why = "obstacle_link_lost", observer.link_lost_reason or "link lost"
            elif self.tracks_seen is not None and not self.tracks_seen.positioning_ok[j]:
                kind, why = "obstacle_positioning_lost", "its Lighthouse positioning is lost"
            else:
                continue
            self.lost_observers.add(j)
            name = observer.obstacle_id
            if policy == "land_all":
                crew.event(
                    kind, None, f"{name}: {why}: it may move where nobody sees it", "land_all"
                )
                crew.request_stop("land_all", f"{kind}: {name}")
            else:
                crew.event(
                    kind,
                    None,
                    f"{name}: {why}: avoided at its last known place, grown by its possible travel",
                    "inflate",
                )

    # ---- navigate and command

    def _navigate(self, inputs: TickInputs, holding: set[int]) -> tuple[NavigatorTick, np.ndarray]:
        """One navigator tick; the UAVs in the air count as robots (a blind one at the spot
        its descent holds, not at its drifting estimate; a lost one where it coasts to). UAVs
        on the floor do not: the others fly over them, and land clear of them
        (:meth:`Crew.land`)."""
        crew = self.crew
        measured_xy = inputs.telemetry.position_m[:, :2].copy()
        for i in holding:
            measured_xy[i] = np.nan  # the reference waits for a UAV we cannot see
        for i, state in enumerate(crew.states):
            if state.blind_xy_m is not None:
                measured_xy[i] = state.blind_xy_m
            predicted = crew.predicted_xy(i, inputs.now_s)
            if predicted is not None:  # a lost UAV coasts on, then falls
                measured_xy[i] = predicted
        out = self.navigator.tick(
            measured_xy, crew.mask(Phase.FLYING), inputs.in_air, obstacles=inputs.obstacles
        )
        return out, measured_xy

    def _command(self, inputs: TickInputs, out: NavigatorTick) -> None:
        """Post one full-state setpoint per flying UAV (reference position at its altitude,
        reference velocity and acceleration as feed-forward, the held yaw), to leave at
        ``control.setpoint_phase`` of the period after the tick was due."""
        crew = self.crew
        refs = out.references
        accel = (
            refs.acceleration_mps2
            if refs.acceleration_mps2 is not None
            else (np.zeros_like(refs.velocity_mps))
        )
        release_s = self._release_s(inputs)
        leave_s = crew.leave_time_s(release_s)
        for i in np.nonzero(crew.mask(Phase.FLYING))[0]:
            x, y, z = (float(v) for v in out.setpoints_m[i])
            vx, vy = (float(v) for v in refs.velocity_mps[i])
            ax, ay = (float(v) for v in accel[i])
            crew.send_setpoint(
                i,
                FullState((x, y, z), (vx, vy, 0.0), (ax, ay, 0.0), crew.states[i].yaw_rad),
                release_s,
            )
            if inputs.received[i]:
                self.result.latency_s.append(leave_s - inputs.telemetry.receive_s[i])
        crew.flush_setpoints()

    def _release_s(self, inputs: TickInputs) -> float:
        """When this tick's setpoints leave (``control.setpoint_phase`` of the period after
        the tick was due; a link worker holds them until then)."""
        phase = self.crew.mission.control.setpoint_phase
        return inputs.timing.due_s + phase * self.schedule.period_s

    # ---- log and record

    def _log(
        self, inputs: TickInputs, out: NavigatorTick, measured_xy: np.ndarray, compute_s: float
    ) -> None:
        """The tick into the flight log (after its setpoints went out): what the controller
        read, what it commanded, how the loop kept time; a failed log lands every UAV."""
        flying = self.crew.mask(Phase.FLYING)
        self._log_inputs(inputs, measured_xy, flying)
        self._log_outputs(inputs, out, flying)
        self._log_timing(inputs, compute_s, flying)

    def _log_inputs(self, inputs: TickInputs, measured_xy: np.ndarray, flying: np.ndarray) -> None:
        """The poses the controller used (with their receive times), and the obstacles."""
        crew, log, ids = self.crew, self.crew.log, self.crew.ids
        t_ns, tick, telemetry = inputs.t_ns, inputs.timing.tick, inputs.telemetry
        used = np.column_stack([measured_xy, telemetry.position_m[:, 2]])
        receive_ns = [
            int(t * 1e9) if ok else None
            for t, ok in zip(telemetry.receive_s, inputs.received, strict=True)
        ]
        estimator_ms = [int(ts) if ts >= 0 else None for ts in telemetry.timestamp_ms]
        log.tick_input(
            t_ns,
            tick,
            ids,
            used,
            telemetry.velocity_mps,
            np.zeros(len(crew)),
            receive_ns,
            estimator_ms,
            flying,
            inputs.in_air,
        )
        if self.tracks is not None:
            scene = inputs.obstacles
            log.obstacles(
                t_ns,
                tick,
                self.obstacle_tracks.ids,
                scene.centers_m,
                scene.radii_m,
                scene.ages_s,
                scene.stale,
                scene.velocities_mps,
            )

    def _log_outputs(self, inputs: TickInputs, out: NavigatorTick, flying: np.ndarray) -> None:
        """The forces, the references and the setpoints handed to the flying UAVs' senders."""
        crew, log, ids = self.crew, self.crew.log, self.crew.ids
        n, t_ns, tick = len(crew), inputs.t_ns, inputs.timing.tick
        log.apf_forces(
            t_ns, tick, ids, out.forces, in_safe_zone=out.in_safe_zone, at_goal=out.at_goal
        )
        refs = out.references
        velocity = np.column_stack([refs.velocity_mps, np.zeros(n)])
        log.references(
            t_ns,
            tick,
            ids,
            np.column_stack([refs.position_m, self.navigator.altitudes_m]),
            velocity,
            waiting=refs.waiting,
        )
        sent = np.nonzero(flying)[0]
        accel = (
            refs.acceleration_mps2
            if refs.acceleration_mps2 is not None
            else np.zeros_like(refs.velocity_mps)
        )
        log.setpoints(
            t_ns,
            tick,
            [ids[i] for i in sent],
            out.setpoints_m[sent],
            velocity_mps=velocity[sent],
            acceleration_mps2=np.column_stack([accel, np.zeros(n)])[sent],
            yaw_rad=[crew.states[i].yaw_rad for i in sent],
        )

    def _log_timing(self, inputs: TickInputs, compute_s: float, flying: np.ndarray) -> None:
        """The loop's timing; then the log goes to the OS, and a failed log lands every UAV."""
        crew, log = self.crew, self.crew.log
        seen_ages = inputs.ages_s[flying & np.isfinite(inputs.ages_s)]
        timing = inputs.timing
        log.loop(
            inputs.t_ns,
            timing.tick,
            timing.period_s,
            compute_s,
            timing.overrun,
            lateness_s=timing.start_s - timing.due_s,
            max_pose_age_s=float(seen_ages.max()) if len(seen_ages) else None,
        )
        log.flush()
        if log.failure is not None:
            crew.request_stop("land_all", f"the flight log failed: {log.failure}")

    def _record(
        self, inputs: TickInputs, out: NavigatorTick, compute_s: float, send_s: float
    ) -> None:
        result, crew, tick = self.result, self.crew, inputs.timing.tick
        flying = crew.mask(Phase.FLYING)
        result.ticks = tick + 1
        result.periods_s.append(inputs.timing.period_s)
        result.compute_s.append(compute_s)
        result.send_s.append(send_s)
        ages = inputs.ages_s[flying & np.isfinite(inputs.ages_s)]
        result.pose_ages_s.extend(ages.tolist())
        for i in np.nonzero(flying)[0]:
            result.at_goal[crew.ids[i]] = bool(out.at_goal[i])
        position = inputs.telemetry.position_m
        seen = position[flying & np.all(np.isfinite(position), axis=1)]
        separation, clearance = closest_approach_m(seen, inputs.obstacles.centers_m, self.radii)
        result.min_separation_m = min(result.min_separation_m, separation)
        result.min_clearance_m = min(result.min_clearance_m, clearance)
        if tick % LINK_STATS_EVERY == 0:
            _log_link_stats(crew, inputs.t_ns)
        if self.on_tick is not None:
            self.on_tick(tick)
        if self.status is not None:
            period = inputs.timing.period_s
            telemetry = inputs.telemetry
            self.status.update(
                inputs.now_s - self.started,
                crew,
                position,
                telemetry.velocity_mps,
                telemetry.battery_v,
                out.references.position_m,
                crew.mission.goal_m,
                1.0 / period if period > 0 else 0.0,
                pose_age_s=inputs.ages_s,
            )

    # ---- end

    def _end(self, inputs: TickInputs, out: NavigatorTick) -> tuple[str, str] | None:
        crew, now = self.crew, inputs.now_s
        if self.interrupts.count:
            return "interrupted", f"{self.interrupts.name}: landing every UAV"
        if crew.stop_request is not None:
            return crew.stop_request
        flying = crew.mask(Phase.FLYING)
        if not flying.any():
            return "no_uav_flying", "no UAV is left flying"
        if np.all(out.at_goal[flying]):
            self.goal_since = now if self.goal_since is None else self.goal_since
            if now - self.goal_since >= GOAL_DWELL_S:
                return "completed", "every flying UAV at equilibrium (or settled) in the safe zone"
        else:
            self.goal_since = None
        if now - self.started > self.time_limit_s:
            return "time_limit", f"time limit of {self.time_limit_s:g} s"
        return None

    def _finish(self, reason: str, message: str) -> NavigationResult:
        result = self.result
        for uav, sender in zip(self.crew.ids, self.crew.senders, strict=True):
            result.setpoint_sent_s[uav] = [
                t for t in sender.setpoint_send_times_s() if t >= self.started
            ]
        result.reason = reason
        result.message = message
        result.duration_s = time.monotonic() - self.started
        result.overruns = self.schedule.overruns
        if self.replans is not None:
            result.replans = self.replans.count
            result.replan_latencies_s = list(self.replans.latencies_s)
        return result


def navigate(
    crew: Crew,
    board: TelemetryBoard,
    navigator: Navigator,
    interrupts: FlightInterrupts,
    status: StatusPrinter | None,
    time_limit_s: float,
    on_tick: Callable[[int], None] | None = None,
    tracks: TrackSource | None = None,
    observers: Sequence[ObserverLink] = (),
    replans: ReplanControl | None = None,
) -> NavigationResult:
    """Run the loop until one of its end conditions; ``on_tick(tick)`` runs after each tick's
    work (the ``--sim`` ground-truth recorder, and hooks of the caller). ``tracks``: the
    latest poses of the mission's tracked obstacles (``observers``: their links); ``replans``:
    the re-planning of the paths in flight (None: none)."""
    return NavigationLoop(
        crew,
        board,
        navigator,
        interrupts,
        status,
        time_limit_s,
        on_tick,
        tracks,
        observers,
        replans,
    ).run()


def _log_link_stats(crew: Crew, t_ns: int) -> None:
    for link, uav, state in zip(crew.links, crew.ids, crew.states, strict=True):
        stats = link.stats()
        previous = state.pose_samples_logged
        state.pose_samples_logged = stats.pose_samples
        rate = None
        if previous is not None:
            window_s = LINK_STATS_EVERY / crew.mission.control.rate_hz
            rate = (stats.pose_samples - previous) / window_s
        crew.log.link_stats(
            t_ns,
            uav,
            connected=link.is_connected,
            pose_rate_hz=rate,
            rx_packets=stats.packets_received,
            link_quality=stats.link_quality_pct,
            latency_ms=stats.latency_p95_ms,
        )


def closest_approach_m(
    points_m: np.ndarray, centers_m: np.ndarray, radii_m: np.ndarray
) -> tuple[float, float]:
    """(smallest 3-D distance between two of the (K, 3) points, smallest horizontal distance
    of a point to an obstacle surface); inf where there is nothing to measure."""
    separation = clearance = math.inf
    if len(points_m) > 1:
        delta = points_m[:, None, :] - points_m[None, :, :]
        squared = np.einsum("ijk,ijk->ij", delta, delta)
        squared.flat[:: len(points_m) + 1] = math.inf  # not a point's distance to itself
        separation = math.sqrt(float(squared.min()))
    if len(points_m) and len(radii_m):
        clearance = float(obstacle_clearances_m(points_m[None, :, :2], centers_m, radii_m).min())
    return separation, clearance
