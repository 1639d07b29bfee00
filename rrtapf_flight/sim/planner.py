"""The high-level commander's planner: smooth point-to-point trajectories in x, y, z and yaw.

Each segment is a quintic polynomial per axis from the current (position, velocity,
acceleration) to the goal at rest, over the commanded duration (the firmware uses 7th-order
pieces with the same boundary idea; quintics keep velocity and acceleration continuous).
``linear`` go_to segments interpolate at constant velocity.  Pure: time is passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

IDLE, FLYING, LANDING, DISABLED = "idle", "flying", "landing", "disabled"


def quintic_coefficients(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray,
                         duration_s: float) -> np.ndarray:
    """Coefficients c[0..5] (each an array like ``p0``) of the minimum-jerk polynomial from
    (p0, v0, a0) to (p1, 0, 0) in ``duration_s``."""
    t = max(duration_s, 1e-3)
    h = p1 - p0
    c3 = (20 * h - 12 * v0 * t - 3 * a0 * t * t) / (2 * t**3)
    c4 = (-30 * h + 16 * v0 * t + 3 * a0 * t * t) / (2 * t**4)
    c5 = (12 * h - 6 * v0 * t - a0 * t * t) / (2 * t**5)
    return np.array([p0, v0, a0 / 2, c3, c4, c5])


@dataclass(frozen=True)
class Segment:
    t0_s: float
    duration_s: float
    coeffs: np.ndarray
    """(6, 4): quintic coefficients for x, y, z, yaw; or (2, 4) start/end for linear."""
    linear: bool = False

    def evaluate(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (x, y, z, yaw), velocity and acceleration at time ``t_s`` (clamped)."""
        tau = min(max(t_s - self.t0_s, 0.0), self.duration_s)
        c = self.coeffs
        if self.linear:
            rate = (c[1] - c[0]) / max(self.duration_s, 1e-3)
            moving = tau < self.duration_s
            return c[0] + rate * tau, rate if moving else np.zeros(4), np.zeros(4)
        pos = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
        vel = c[1] + tau * (2 * c[2] + tau * (3 * c[3] + tau * (4 * c[4] + tau * 5 * c[5])))
        acc = 2 * c[2] + tau * (6 * c[3] + tau * (12 * c[4] + tau * 20 * c[5]))
        return pos, vel, acc

    def finished(self, t_s: float) -> bool:
        return t_s - self.t0_s >= self.duration_s


class PlannedMotion(Protocol):
    """What the planner flies: a point-to-point :class:`Segment` or an uploaded trajectory
    (:class:`rrtapf_flight.sim.trajectory.FlownTrajectory`)."""

    def evaluate(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def finished(self, t_s: float) -> bool: ...


class Planner:
    """Planner state: IDLE (null setpoints), FLYING or LANDING (trajectory setpoints)."""

    def __init__(self) -> None:
        self.state = IDLE
        self.segment: PlannedMotion | None = None
        self.last = np.zeros(4)
        """The last setpoint (x, y, z, yaw) the planner produced or was told (notify-stop)."""
        self.last_vel = np.zeros(4)
        self.last_acc = np.zeros(4)
        self.trajectory_finished = True

    def active(self) -> bool:
        return self.state in (FLYING, LANDING)

    def stop(self) -> None:
        self.state = IDLE
        self.segment = None

    def set_from_estimate(self, pos: np.ndarray, yaw_rad: float, vel: np.ndarray | None = None
                          ) -> None:
        """Start the next plan from the state estimate (while idle, or after notify-stop)."""
        self.last = np.array([pos[0], pos[1], pos[2], yaw_rad], float)
        self.last_vel = np.zeros(4) if vel is None else np.array([vel[0], vel[1], vel[2], 0.0])
        self.last_acc = np.zeros(4)

    def plan(self, goal_xyz: np.ndarray, goal_yaw_rad: float | None, duration_s: float,
             now_s: float, state: str, linear: bool = False) -> None:
        """Plan from the current setpoint to ``goal`` (yaw None: keep the current yaw)."""
        if self.active() and self.segment is not None:
            p0, v0, a0 = self.segment.evaluate(now_s)
        else:
            p0, v0, a0 = self.last, self.last_vel, self.last_acc
        yaw0 = float(p0[3])
        yaw1 = yaw0 if goal_yaw_rad is None else goal_yaw_rad
        yaw1 = yaw0 + math.remainder(yaw1 - yaw0, 2 * math.pi)
        p1 = np.array([goal_xyz[0], goal_xyz[1], goal_xyz[2], yaw1], float)
        if linear:
            coeffs = np.array([np.asarray(p0, float), p1])
        else:
            coeffs = quintic_coefficients(np.asarray(p0, float), np.asarray(v0, float),
                                          np.asarray(a0, float), p1, duration_s)
        self.segment = Segment(now_s, max(duration_s, 0.0), coeffs, linear)
        self.state = state
        self.trajectory_finished = False

    def fly(self, motion: PlannedMotion) -> None:
        """Fly an uploaded trajectory (state FLYING; its last point is held after the end)."""
        self.segment = motion
        self.state = FLYING
        self.trajectory_finished = False

    def current_setpoint(self) -> np.ndarray:
        return self.last

    def tick(self, now_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Setpoint (pos4, vel4, acc4) while flying/landing, or None when idle (null setpoint).
        A finished landing goes IDLE (motors off); a finished takeoff/go_to holds its goal."""
        if not self.active() or self.segment is None:
            return None
        pos, vel, acc = self.segment.evaluate(now_s)
        self.last, self.last_vel, self.last_acc = pos, vel, acc
        if self.segment.finished(now_s):
            self.trajectory_finished = True
            if self.state == LANDING:
                self.stop()
                return None
        return pos, vel, acc
