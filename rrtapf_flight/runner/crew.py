"""What the runner knows about each UAV during a flight, and the actions that change it.

A :class:`Crew` holds the links in mission order and one :class:`UavState` per UAV. Every
command to a drone goes through :meth:`Crew.command`, which turns an exception into a logged
event and a defined reaction, so a fault in one UAV never silently stops the others.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np

from rrtapf_flight.link import CrazyflieLink
from rrtapf_flight.mission.model import Mission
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


@dataclass
class UavState:
    uav_id: str
    phase: Phase = Phase.GROUND
    yaw_deg: float = 0.0
    """Yaw held during the flight (the yaw measured at preflight), in degrees for cflib."""
    landing_since_s: float | None = None
    lost_since_s: float | None = None
    pose_samples_logged: int | None = None
    """Pose count at the last link-statistics record (for the pose rate)."""


def now_ns() -> int:
    return time.monotonic_ns()


class Crew:
    """The links and states of all UAVs of a mission, in mission order."""

    def __init__(self, mission: Mission, links: list[CrazyflieLink], log: GuardedLog):
        self.mission = mission
        self.links = links
        self.log = log
        self.ids = tuple(u.id for u in mission.uavs)
        self.states = [UavState(uav_id) for uav_id in self.ids]

    def __len__(self) -> int:
        return len(self.links)

    def phases(self) -> list[Phase]:
        return [s.phase for s in self.states]

    def mask(self, *phases: Phase) -> np.ndarray:
        return np.array([s.phase in phases for s in self.states], dtype=bool)

    def in_the_air(self, now_s: float) -> np.ndarray:
        """(N,) bool: UAVs that may be in the air: taking off, flying, landing, or lost less
        than ``LOST_AIRBORNE_S`` ago (after that the firmware watchdog has stopped them)."""
        return np.array([s.phase in AIRBORNE or (
            s.phase is Phase.LOST and s.lost_since_s is not None
            and now_s - s.lost_since_s < LOST_AIRBORNE_S) for s in self.states], dtype=bool)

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

    def command(self, index: int, what: str, action: Callable[[CrazyflieLink], None]) -> bool:
        """Run ``action(link)`` for one UAV; an exception is logged and lands that UAV."""
        try:
            action(self.links[index])
            return True
        except Exception as exc:  # noqa: BLE001 - one UAV's fault must not stop the others
            uav = self.ids[index]
            self.event("uav_error", uav, f"{what} failed: {type(exc).__name__}: {exc}",
                       "land_uav")
            if what not in ("land", "notify_setpoint_stop"):
                self.land(index, f"after a failed {what}")
            else:
                self.set_phase(index, Phase.LOST, f"{what} failed; left to the firmware")
            return False

    def land(self, index: int, reason: str) -> None:
        """Hand one UAV back to the high-level commander and land it where it is."""
        state = self.states[index]
        if state.phase not in (Phase.TAKING_OFF, Phase.FLYING):
            return
        if not self.links[index].is_open:
            self.set_phase(index, Phase.LOST, "link closed; left to the firmware watchdog")
            return
        # a link that is only silent may still carry the land command: try it (a drone under
        # the high-level commander would otherwise hover on, no watchdog ends that)
        duration = self.mission.control.landing_duration_s
        state.landing_since_s = time.monotonic()
        self.set_phase(index, Phase.LANDING, reason)
        self.command(index, "notify_setpoint_stop", lambda link: link.notify_setpoint_stop())
        self.command(index, "land", lambda link: link.land(0.0, duration))

    def land_all(self, reason: str) -> None:
        for index in range(len(self.links)):
            self.land(index, reason)

    def emergency_stop_all(self, reason: str) -> None:
        for index, state in enumerate(self.states):
            if state.phase in AIRBORNE and self.links[index].is_open:
                self.command(index, "emergency_stop", lambda link: link.emergency_stop())
                self.set_phase(index, Phase.STOPPED, reason)

    def update_landing(self, now_s: float, positions_m: np.ndarray, pose_age_s: np.ndarray
                       ) -> None:
        """Landing UAVs that are down become landed. Without a fresh pose (older than
        ``safety.stale_pose_land``) a UAV counts as landed once its landing has surely ended;
        with one that still shows it in the air it stays landing (the caller's deadline then
        stops its motors)."""
        duration = self.mission.control.landing_duration_s
        floor = self.mission.zone.z_min_m
        blind_after_s = self.mission.safety.stale_pose_land_s
        for index, state in enumerate(self.states):
            if state.phase is not Phase.LANDING:
                continue
            z = positions_m[index, 2]
            elapsed = now_s - (state.landing_since_s or now_s)
            down = math.isfinite(z) and z < floor + 0.05 and elapsed >= 0.5 * duration
            unseen = not pose_age_s[index] <= blind_after_s
            if down or (unseen and elapsed > duration + 3.0):
                note = "down" if down else "landing time over (no fresh pose shows it)"
                self.set_phase(index, Phase.LANDED, note)
