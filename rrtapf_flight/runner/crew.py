"""What the runner knows about each UAV during a flight, and the actions that change it.

A :class:`Crew` holds the links in mission order, one :class:`UavState` per UAV and the links'
senders (:class:`~rrtapf_flight.link.sender.LinkSender`). Every command to a drone is *posted*
to its sender, so no command can block the caller; a command that fails comes back through
:meth:`Crew.react_to_failures` as a logged event with a defined reaction, so a fault in one UAV
never silently stops the others.

Landing is one of two kinds. A UAV that can see where it is lands with the high-level commander
(:meth:`Crew.land`). A UAV that lost its positioning lands *blind* (:meth:`Crew.land_blind`): its
estimate drifts (its error grows with the cube of time's square root), and the drone follows
its estimate, so the landing must be short: it holds the (x, y) its estimate had when the
positioning went (or, within ``safety.blind_room`` of an obstacle, moves from there to a spot
with that room, finished by half the way down), descends at ``safety.blind_descent_speed``
(faster from high up: ``safety.blind_descent_max``) with streamed full-state setpoints, and its
motors stop when the descent is over. (Holding it
level without position control instead lets it coast on with its speed: 17 cm at 0.3 m/s in the
same test.) Every landing has a deadline: a UAV still landing after it has its motors stopped
(:meth:`Crew.tick_landings`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from rrtapf_flight.link.commands import (
    Command,
    EmergencyStop,
    FullState,
    GoTo,
    Land,
    Pause,
    StopMotors,
)
from rrtapf_flight.link.sender import LinkSender
from rrtapf_flight.mission.model import Mission
from rrtapf_flight.planning.world import World2D
from rrtapf_flight.runner.footprints import LOST_COAST_S, Footprint, Spot, clear_spot, roomy_spot
from rrtapf_flight.runner.guarded_log import GuardedLog


class Phase(str, Enum):
    GROUND = "ground"
    TAKING_OFF = "taking_off"
    FLYING = "flying"
    LANDING = "landing"
    LANDED = "landed"
    LOST = "lost"
    """The link is gone: the drone is left to its firmware watchdog."""
    STOPPED = "stopped"
    """Motors stopped on purpose (emergency stop)."""


AIRBORNE = (Phase.TAKING_OFF, Phase.FLYING, Phase.LANDING)
LOST_AIRBORNE_S = 3.0
"""A lost UAV counts as in the air this long: the firmware's setpoint watchdog stops its motors
2 s after its last setpoint, and it falls."""
LANDING_MARGIN_S = 3.0
"""A landing may take this much longer than its commanded duration before its motors are
stopped."""
BLIND_FLOOR_M = -0.2
"""A blind descent commands this far below the floor, so the thrust comes down on touchdown."""
BLIND_SETTLE_S = 0.2
"""After the blind descent's altitude reaches the floor, this long before the motors stop: not
longer, for a drone standing on the floor with its motors on follows its drifting estimate
(rehearsal table3 ``2:lighthouse-loss@3``: with 0.9 s, to 0.2 m below the floor and 0.5 s
more, cf3 slid 15 cm along the floor into a pole)."""
CLEARING_SPEED_MPS = 0.3
"""Speed of the go_to that takes a landing UAV clear of a downed one."""
CLEARING_SETTLE_S = 0.3
"""How long the landing waits after that go_to ends: a linear go_to reaches its spot at its
speed and stops there (firmware ``planner.c``), and the drone settles before it descends."""


@dataclass
class UavState:
    uav_id: str
    phase: Phase = Phase.GROUND
    yaw_rad: float = 0.0
    """Yaw held during the flight (the yaw measured at preflight)."""
    landing_since_s: float | None = None
    landing_reason: str | None = None
    """Why the UAV was landed (the event kind), None while it has not landed."""
    blind_from_m: tuple[float, float, float] | None = None
    """A blind landing's start: the estimate's (x, y) and the altitude (None: high-level)."""
    blind_to_xy_m: tuple[float, float] | None = None
    """Where a blind descent moves to as it comes down (None: straight down)."""
    lost_since_s: float | None = None
    clearing_s: float = 0.0
    """How long the go_to before its landing takes (0: it lands where it is)."""
    land_xy_m: tuple[float, float] | None = None
    """Where a high-level landing puts it down (the spot it was moved to, or where it was)."""
    last_xy_m: tuple[float, float] | None = None
    """Its last measured horizontal position (where it lies once it is down)."""
    last_vxy_mps: tuple[float, float] = (0.0, 0.0)
    """Its last measured horizontal velocity (a lost UAV coasts on with it)."""
    footprint: Footprint | None = None
    """Where a lost UAV may come down (set when its link is lost)."""
    pose_samples_logged: int | None = None
    """Pose count at the last link-statistics record (for the pose rate)."""

    @property
    def blind(self) -> bool:
        return self.blind_from_m is not None

    @property
    def blind_xy_m(self) -> tuple[float, float] | None:
        """Where a blind descent comes down (its estimate's frame); None if not blind."""
        if self.blind_from_m is None:
            return None
        return self.blind_to_xy_m or (self.blind_from_m[0], self.blind_from_m[1])


def now_ns() -> int:
    return time.monotonic_ns()


def link_loss_reaction(on_link_loss: str) -> str:
    """The mission's reaction to a lost link: ``land_all`` or ``none`` (fly on)."""
    return "land_all" if on_link_loss == "land_all" else "none"


class Crew:
    """The links, senders and states of all UAVs of a mission, in mission order."""

    def __init__(
        self,
        mission: Mission,
        links: Sequence[Any],
        log: GuardedLog,
        senders: Sequence[LinkSender] = (),
    ) -> None:
        self.mission = mission
        self.links = list(links)
        self.senders = list(senders)
        self.log = log
        self.ids = tuple(u.id for u in mission.uavs)
        self._world = World2D.from_mission(mission)
        """The zone and the obstacles where the mission puts them."""
        self._obstacles_now: tuple[np.ndarray, np.ndarray] | None = None
        """The obstacles' centres and radii as last seen (:meth:`see_obstacles`)."""
        self.states = [UavState(uav_id) for uav_id in self.ids]
        self.stop_request: tuple[str, str] | None = None
        """Set by a reaction that ends the mission (``land_all``): (reason, message)."""

    def __len__(self) -> int:
        return len(self.links)

    def index(self, uav_id: str | None) -> int | None:
        return self.ids.index(uav_id) if uav_id in self.ids else None

    def mask(self, *phases: Phase) -> np.ndarray:
        return np.array([s.phase in phases for s in self.states], dtype=bool)

    def in_the_air(self, now_s: float) -> np.ndarray:
        """(N,) bool: UAVs that may be in the air: taking off, flying, landing, or lost less
        than ``LOST_AIRBORNE_S`` ago (after that the firmware watchdog has stopped them)."""
        return np.array(
            [
                s.phase in AIRBORNE
                or (
                    s.phase is Phase.LOST
                    and s.lost_since_s is not None
                    and now_s - s.lost_since_s < LOST_AIRBORNE_S
                )
                for s in self.states
            ],
            dtype=bool,
        )

    def set_phase(self, index: int, phase: Phase, message: str = "") -> None:
        state = self.states[index]
        if state.phase is phase:
            return
        state.phase = phase
        if phase is Phase.LOST:
            state.lost_since_s = time.monotonic()
        self.log.phase(phase.value, uav_id=state.uav_id, message=message, t_ns=now_ns())

    def event(self, kind: str, uav_id: str | None, message: str, reaction: str) -> None:
        self.log.event(now_ns(), kind, uav_id, message, reaction)

    def request_stop(self, reason: str, message: str) -> None:
        """Ask the mission to end (the first request wins)."""
        if self.stop_request is None:
            self.stop_request = (reason, message)

    # ---- commands (posted: never blocking the caller)

    def _open(self, index: int) -> bool:
        link = self.links[index]
        return link is not None and link.is_open

    def command(self, index: int, command: Command, *, urgent: bool = False) -> bool:
        """Post ``command`` to one UAV's sender; False when its link is closed."""
        if not self._open(index) or not self.senders:
            return False
        self.senders[index].post(command, urgent=urgent)
        return True

    def send_setpoint(self, index: int, setpoint: FullState, release_s: float = math.nan) -> None:
        """Post a setpoint, to leave at ``release_s`` on ``time.monotonic`` where the sender
        holds setpoints (a link worker) and it has not passed (NaN: at once); it leaves after
        :meth:`flush_setpoints` at the earliest."""
        if self.senders and self._open(index):
            self.senders[index].post_setpoint(setpoint, release_s)

    def flush_setpoints(self) -> None:
        """Send what :meth:`send_setpoint` posted (a link worker is woken once per tick)."""
        for sender in self.senders:
            sender.flush()

    def leave_time_s(self, release_s: float) -> float:
        """When the setpoints posted now for ``release_s`` leave (every UAV's sender is of one
        kind: all hold setpoints in link workers, or none does)."""
        return self.senders[0].leaves_at(release_s) if self.senders else time.monotonic()

    def react_to_failures(self) -> None:
        """Turn every failed command since the last call into an event and its reaction: a
        failed land or stop leaves the UAV to its firmware; anything else lands that UAV."""
        for index, sender in enumerate(self.senders):
            for failure in sender.take_failures():
                uav = self.ids[index]
                final = failure.command in (Land.name, StopMotors.name, EmergencyStop.name)
                self.event(
                    "uav_error",
                    uav,
                    f"{failure.command} failed: {failure.error}",
                    "left_to_firmware" if final else "land_uav",
                )
                if final:
                    self.lose(index, f"{failure.command} failed; left to the firmware")
                else:
                    self.land(index, f"after a failed {failure.command}")

    def lose(self, index: int, message: str) -> None:
        """The one reaction to a lost link: the UAV is left to its firmware watchdog, and the
        mission's ``safety.on_link_loss`` decides whether the others land."""
        state = self.states[index]
        if state.phase in (Phase.LOST, Phase.LANDED, Phase.STOPPED, Phase.GROUND):
            return
        reaction = link_loss_reaction(self.mission.safety.on_link_loss)
        if state.last_xy_m is not None:
            state.footprint = Footprint.coasting(
                state.uav_id,
                state.last_xy_m,
                state.last_vxy_mps,
                spread_m=self.mission.safety.blind_room_m,
            )
        self.set_phase(index, Phase.LOST, message)
        self.event(
            "link_lost",
            state.uav_id,
            f"{message}; the UAV is left to its firmware "
            "watchdog (level out after 0.5 s, motors off after 2 s)",
            reaction,
        )
        if reaction == "land_all":
            self.request_stop("land_all", f"link_lost: {state.uav_id}")

    def _start_landing(self, index: int, reason: str) -> bool:
        state = self.states[index]
        if state.phase not in (Phase.TAKING_OFF, Phase.FLYING):
            return False
        if not self._open(index):
            self.lose(index, "link closed")
            return False
        state.landing_since_s = time.monotonic()
        state.landing_reason = reason
        return True

    def land(self, index: int, reason: str) -> None:
        """Land one UAV with the high-level commander (after the hand-over), where it is, or
        first clear of a UAV lying on the floor below it (:meth:`landing_spot`). A link that is
        only silent may still carry the commands: they are tried (a drone under the high-level
        commander would otherwise hover on: no watchdog ends that)."""
        if not self._start_landing(index, reason):
            return
        state = self.states[index]
        spot = self.landing_spot(index)
        self.set_phase(index, Phase.LANDING, reason)
        state.land_xy_m = spot[0] if spot is not None else state.last_xy_m
        if spot is not None and state.last_xy_m is not None:
            (x, y), below = spot
            distance = math.dist((x, y), state.last_xy_m)
            move_s = max(1.0, distance / CLEARING_SPEED_MPS)
            state.clearing_s = move_s + CLEARING_SETTLE_S
            z = self._altitude_m(index)
            self.event(
                "landing_spot",
                state.uav_id,
                f"moves {distance:.2f} m clear of {below} (on the floor below it) before landing",
                "go_to",
            )
            # linear: along the straight line clear_spot checked; the smooth go_to starts
            # from the UAV's velocity and bulges off it (tests/link/test_link_clearing_move.py)
            self.command(index, GoTo((x, y, z), state.yaw_rad, move_s, linear=True))
            self.command(index, Pause(state.clearing_s))
        self.command(index, Land(self.mission.control.landing_duration_s))

    def _altitude_m(self, index: int) -> float:
        start = self.mission.starts_m()[index, 2]
        low, high = self.mission.zone.z_min_m, self.mission.zone.z_max_m
        margin = self.mission.control.zone_margin_m
        return float(min(max(start, low + margin), high - margin))

    def footprints(self, but: int | None = None) -> list[Footprint]:
        """Where the UAVs that are down, or coming down, lie or will lie (not UAV ``but``):
        landed or stopped at their last known position, lost along the way they coast spread by
        ``safety.blind_room`` (:mod:`rrtapf_flight.runner.footprints`), landing at the spot
        they land on, a blind one
        where its descent holds, spread by ``safety.blind_room`` (its estimate drifted on the
        way down: rehearsal swarm10 ``9:lighthouse-loss@6`` had cf10 come down 10 cm from where
        cf1, at the mission's end, landed on top of it)."""
        out = []
        for index, state in enumerate(self.states):
            if index == but:
                continue
            if state.phase is Phase.LOST and state.footprint is not None:
                out.append(state.footprint)
            elif state.phase in (Phase.LANDED, Phase.STOPPED, Phase.LANDING):
                if state.blind_xy_m is not None:
                    spread = self.mission.safety.blind_room_m
                    out.append(Footprint.point(state.uav_id, state.blind_xy_m, spread))
                    continue
                where = state.land_xy_m or state.last_xy_m
                if where is not None:
                    out.append(Footprint.point(state.uav_id, where))
        return out

    def see_obstacles(self, centers_m: np.ndarray, radii_m: np.ndarray) -> None:
        """Where the obstacles are this tick (tracked ones move, or grow when stale): the
        landing spots keep clear of them there."""
        self._obstacles_now = (centers_m, radii_m)

    def world_now(self) -> World2D:
        """The flight zone with the obstacles where they were seen last (:meth:`see_obstacles`;
        before that, where the mission puts them)."""
        if self._obstacles_now is None:
            return self._world
        centers, radii = self._obstacles_now
        world = self._world
        return World2D(world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m, centers, radii)

    def landing_spot(self, index: int) -> Spot | None:
        """A spot clear of every UAV down or coming down (:meth:`footprints`, by
        ``safety.landing_clearance``) near where UAV ``index`` is, and the UAV it clears;
        None when it can land where it is."""
        here = self.states[index].last_xy_m
        footprints = self.footprints(but=index)
        if here is None or not footprints:
            return None
        zone, margin = self.mission.zone, self.mission.control.zone_margin_m
        safety = self.mission.safety
        return clear_spot(
            here,
            footprints,
            safety.landing_clearance_m,
            (zone.x_min_m + margin, zone.y_min_m + margin),
            (zone.x_max_m - margin, zone.y_max_m - margin),
            obstacles=self.world_now(),
            keep_m=safety.obstacle_limit_m,
        )

    def predicted_xy(self, index: int, now_s: float) -> tuple[float, float] | None:
        """Where a lost UAV may be now: along its coasting footprint (None for the others)."""
        state = self.states[index]
        if state.phase is not Phase.LOST or state.footprint is None:
            return None
        f = min(1.0, (now_s - (state.lost_since_s or now_s)) / LOST_COAST_S)
        (ax, ay), (bx, by) = state.footprint.a_m, state.footprint.b_m
        return ax + f * (bx - ax), ay + f * (by - ay)

    def observe(self, positions_m: np.ndarray, velocities_mps: np.ndarray) -> None:
        """Keep every UAV's last measured position and velocity (not a lost one's: its poses
        stopped; not a blind one's: its estimate drifts)."""
        xy = np.asarray(positions_m, dtype=float)[:, :2]
        vxy = np.asarray(velocities_mps, dtype=float)[:, :2]
        xy_ok = np.isfinite(xy).all(axis=1).tolist()
        vxy_ok = np.isfinite(vxy).all(axis=1).tolist()
        for state, seen, (x, y), moving, (vx, vy) in zip(
            self.states, xy_ok, xy.tolist(), vxy_ok, vxy.tolist(), strict=True
        ):
            if seen and state.blind_from_m is None and state.phase is not Phase.LOST:
                state.last_xy_m = (x, y)
                if moving:
                    state.last_vxy_mps = (vx, vy)

    def land_blind(self, index: int, reason: str, from_m: tuple[float, float, float]) -> None:
        """Bring one UAV down from ``from_m`` (its estimate's x, y and its altitude: see the
        module docstring), moving to :meth:`_blind_spot` on the way if it is near an obstacle;
        :meth:`tick_landings` streams the descent."""
        if not self._start_landing(index, reason):
            return
        state = self.states[index]
        state.blind_from_m = from_m
        state.blind_to_xy_m = self._blind_spot(index, from_m[:2])
        note = f"{reason} (blind descent)"
        if state.blind_to_xy_m is not None:
            (x0, y0), (x1, y1) = from_m[:2], state.blind_to_xy_m
            note = (
                f"{reason} (blind descent, moving {math.hypot(x1 - x0, y1 - y0):.2f} m to "
                f"({x1:.2f}, {y1:.2f}), away from the obstacles, as it comes down)"
            )
        self.set_phase(index, Phase.LANDING, note)
        self._stream_descent(index, time.monotonic())
        self.flush_setpoints()  # a link worker sends a posted setpoint once woken

    def _blind_spot(self, index: int, from_xy_m: Sequence[float]) -> tuple[float, float] | None:
        """Where a UAV about to come down blind from ``from_xy_m`` moves to first: room from
        the obstacles for its drift (``safety.blind_room``), clear of the other UAVs in the
        air or down by ``safety.landing_clearance``; None: straight down."""
        safety = self.mission.safety
        if safety.blind_room_m <= 0.0:
            return None
        others = [
            state.last_xy_m
            for i, state in enumerate(self.states)
            if i != index and state.phase is not Phase.GROUND and state.last_xy_m is not None
        ]
        others += [f.nearest_m(np.asarray(from_xy_m)) for f in self.footprints(but=index)]
        zone, margin = self.mission.zone, self.mission.control.zone_margin_m
        return roomy_spot(
            from_xy_m,
            self.world_now(),
            safety.blind_room_m,
            (zone.x_min_m + margin, zone.y_min_m + margin),
            (zone.x_max_m - margin, zone.y_max_m - margin),
            others,
            safety.landing_clearance_m,
        )

    def land_all(self, reason: str) -> None:
        for index in range(len(self.links)):
            self.land(index, reason)

    def emergency_stop(self, index: int, reason: str) -> None:
        if self.states[index].phase in AIRBORNE and self.command(
            index, EmergencyStop(), urgent=True
        ):
            self.set_phase(index, Phase.STOPPED, reason)

    def emergency_stop_all(self, reason: str) -> None:
        for index in range(len(self.links)):
            self.emergency_stop(index, reason)

    # ---- landings in progress

    def landing_deadline_s(self, state: UavState) -> float:
        return (state.landing_since_s or 0.0) + self._landing_time_s(state) + LANDING_MARGIN_S

    def _landing_time_s(self, state: UavState) -> float:
        if state.blind_from_m is None:
            return state.clearing_s + self.mission.control.landing_duration_s
        return self._blind_delay_s(state) + self._blind_touchdown_s(state) + BLIND_SETTLE_S

    def _blind_touchdown_s(self, state: UavState) -> float:
        """How long a blind descent takes from its altitude to the floor."""
        return self._blind_height_m(state) / self._blind_speed_mps(state)

    def _blind_height_m(self, state: UavState) -> float:
        assert state.blind_from_m is not None
        return max(state.blind_from_m[2] - self.mission.zone.z_min_m, 0.0)

    def _blind_speed_mps(self, state: UavState) -> float:
        """``safety.blind_descent_speed``, or faster from so high up that the descent would
        take longer than ``safety.blind_descent_max``."""
        safety = self.mission.safety
        return max(
            safety.blind_descent_speed_mps, self._blind_height_m(state) / safety.blind_descent_max_s
        )

    @staticmethod
    def _blind_shift_s(state: UavState) -> float:
        if state.blind_from_m is None or state.blind_to_xy_m is None:
            return 0.0
        (x0, y0), (x1, y1) = state.blind_from_m[:2], state.blind_to_xy_m
        return math.hypot(x1 - x0, y1 - y0) / CLEARING_SPEED_MPS

    def _blind_delay_s(self, state: UavState) -> float:
        """How long a blind descent holds its altitude while it moves: so long that the move
        is over by half the time to touchdown (a drone on the floor must not be slid
        sideways), usually 0."""
        if state.blind_from_m is None:
            return 0.0
        return max(0.0, self._blind_shift_s(state) - 0.5 * self._blind_touchdown_s(state))

    def _stream_descent(self, index: int, now_s: float, release_s: float = math.nan) -> None:
        """One setpoint of a blind descent (logged), to leave at ``release_s``; its motors stop
        once the descent is over."""
        state = self.states[index]
        assert state.blind_from_m is not None
        x, y, z0 = state.blind_from_m
        elapsed = now_s - (state.landing_since_s or now_s)
        speed = self._blind_speed_mps(state)
        descending_s = max(0.0, elapsed - self._blind_delay_s(state))
        z = max(BLIND_FLOOR_M, z0 - speed * descending_s)
        if elapsed >= self._landing_time_s(state):
            self.command(index, StopMotors())
            self.set_phase(index, Phase.LANDED, "blind descent over, motors stopped")
            return
        vz = -speed if descending_s > 0.0 and z > BLIND_FLOOR_M else 0.0
        vx = vy = 0.0
        shift_s = self._blind_shift_s(state)
        if shift_s > 0.0 and state.blind_to_xy_m is not None:
            (x1, y1), f = state.blind_to_xy_m, min(1.0, elapsed / shift_s)
            if f < 1.0:
                vx, vy = (x1 - x) / shift_s, (y1 - y) / shift_s
            x, y = x + f * (x1 - x), y + f * (y1 - y)
        self.send_setpoint(
            index, FullState((x, y, z), (vx, vy, vz), (0.0, 0.0, 0.0), state.yaw_rad), release_s
        )
        self.log.setpoint(
            now_ns(),
            state.uav_id,
            (x, y, z),
            state.yaw_rad,
            velocity_mps=(vx, vy, vz),
            kind="blind_descent",
        )

    def tick_landings(
        self,
        now_s: float,
        positions_m: np.ndarray,
        pose_age_s: np.ndarray,
        release_s: float = math.nan,
    ) -> None:
        """Advance every landing: blind descents stream their next setpoint (to leave at
        ``release_s``, the tick's); a UAV seen on the floor is landed (:meth:`update_landing`);
        one past its deadline has its motors stopped."""
        for index, state in enumerate(self.states):
            if state.phase is Phase.LANDING and state.blind:
                self._stream_descent(index, now_s, release_s)
        self.flush_setpoints()
        self.update_landing(now_s, positions_m, pose_age_s)
        for index, state in enumerate(self.states):
            if state.phase is Phase.LANDING and now_s > self.landing_deadline_s(state):
                self.event(
                    "landing_timeout",
                    state.uav_id,
                    f"still landing {now_s - state.landing_since_s:.1f} s after it began",
                    "emergency_stop",
                )
                self.emergency_stop(index, "landing timeout")

    def update_landing(self, now_s: float, positions_m: np.ndarray, pose_age_s: np.ndarray) -> None:
        """High-level landings that are down become landed. Without a fresh pose (older than
        ``safety.stale_pose_land``) a UAV counts as landed once its landing has surely ended;
        with one that still shows it in the air it stays landing (the deadline of
        :meth:`tick_landings` then stops its motors)."""
        duration = self.mission.control.landing_duration_s
        floor = self.mission.zone.z_min_m
        blind_after_s = self.mission.safety.stale_pose_land_s
        for index, state in enumerate(self.states):
            if state.phase is not Phase.LANDING or state.blind:
                continue
            z = positions_m[index, 2]
            elapsed = now_s - (state.landing_since_s or now_s) - state.clearing_s
            down = math.isfinite(z) and z < floor + 0.05 and elapsed >= 0.5 * duration
            unseen = not pose_age_s[index] <= blind_after_s
            if down or (unseen and elapsed > duration + LANDING_MARGIN_S):
                note = "down" if down else "landing time over (no fresh pose shows it)"
                self.set_phase(index, Phase.LANDED, note)
