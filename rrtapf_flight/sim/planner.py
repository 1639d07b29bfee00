"""The high-level commander's planner: smooth point-to-point trajectories in x, y, z and yaw.

Each segment is the firmware's ``piecewise_plan_7th_order_no_jerk`` (planner.c, pptraj.c): a
polynomial of degree 7 per axis from the current (position, velocity, acceleration) to the goal
(at rest for takeoff, land and go_to; moving for a spiral), with zero jerk at both ends, over
the commanded duration.  ``linear`` go_to segments interpolate at constant velocity.  Pure: time
is passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rrtapf_flight.sim.trajectory import Piece

IDLE, FLYING, LANDING, DISABLED = "idle", "flying", "landing", "disabled"


def no_jerk_coefficients(
    p0: np.ndarray,
    v0: np.ndarray,
    a0: np.ndarray,
    p1: np.ndarray,
    v1: np.ndarray,
    a1: np.ndarray,
    duration_s: float,
) -> np.ndarray:
    """Coefficients c[0..7] (each an array like ``p0``, lowest order first) of the degree-7
    polynomial from (p0, v0, a0, jerk 0) to (p1, v1, a1, jerk 0) in ``duration_s``."""
    t = max(duration_s, 1e-3)
    c0, c1, c2 = p0, v0, a0 / 2
    lhs = np.array(
        [
            [t**4, t**5, t**6, t**7],
            [4 * t**3, 5 * t**4, 6 * t**5, 7 * t**6],
            [12 * t**2, 20 * t**3, 30 * t**4, 42 * t**5],
            [24 * t, 60 * t**2, 120 * t**3, 210 * t**4],
        ]
    )
    rhs = np.array(
        [p1 - (c0 + c1 * t + c2 * t * t), v1 - (c1 + 2 * c2 * t), a1 - 2 * c2, np.zeros_like(p0)]
    )
    c4_7 = np.linalg.solve(lhs, rhs)
    return np.array([c0, c1, c2, np.zeros_like(p0), *c4_7])


@dataclass(frozen=True)
class Segment:
    t0_s: float
    duration_s: float
    coeffs: np.ndarray
    """(8, 4): polynomial coefficients for x, y, z, yaw; or (2, 4) start/end for linear."""
    linear: bool = False

    def evaluate(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (x, y, z, yaw), velocity and acceleration at time ``t_s`` (clamped)."""
        tau = min(max(t_s - self.t0_s, 0.0), self.duration_s)
        c = self.coeffs
        if self.linear:
            rate = (c[1] - c[0]) / max(self.duration_s, 1e-3)
            moving = tau < self.duration_s
            return c[0] + rate * tau, rate if moving else np.zeros(4), np.zeros(4)
        piece = Piece(self.duration_s, c.T)
        return piece.evaluate(tau), piece.evaluate(tau, 1), piece.evaluate(tau, 2)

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

    def set_from_estimate(
        self, pos: np.ndarray, yaw_rad: float, vel: np.ndarray | None = None
    ) -> None:
        """Start the next plan from the state estimate (while idle, or after notify-stop)."""
        self.last = np.array([pos[0], pos[1], pos[2], yaw_rad], float)
        self.last_vel = np.zeros(4) if vel is None else np.array([vel[0], vel[1], vel[2], 0.0])
        self.last_acc = np.zeros(4)

    def plan(
        self,
        goal_xyz: np.ndarray,
        goal_yaw_rad: float | None,
        duration_s: float,
        now_s: float,
        state: str,
        linear: bool = False,
        from_rest: bool = False,
    ) -> None:
        """Plan from the current setpoint to ``goal`` (yaw None: keep the current yaw).
        ``from_rest``: from that position at zero velocity and acceleration, whatever the
        plan being flown, as the firmware's takeoff and land do (``planner.c``,
        ``plan_takeoff_or_landing``); a go_to keeps the velocity (``plan_go_to_from``)."""
        if self.active() and self.segment is not None:
            p0, v0, a0 = self.segment.evaluate(now_s)
        else:
            p0, v0, a0 = self.last, self.last_vel, self.last_acc
        if from_rest:
            v0, a0 = np.zeros(4), np.zeros(4)
        yaw0 = float(p0[3])
        yaw1 = yaw0 if goal_yaw_rad is None else goal_yaw_rad
        yaw1 = yaw0 + math.remainder(yaw1 - yaw0, 2 * math.pi)
        p1 = np.array([goal_xyz[0], goal_xyz[1], goal_xyz[2], yaw1], float)
        if linear:
            coeffs = np.array([np.asarray(p0, float), p1])
        else:
            rest = np.zeros(4)
            coeffs = no_jerk_coefficients(
                np.asarray(p0, float),
                np.asarray(v0, float),
                np.asarray(a0, float),
                p1,
                rest,
                rest,
                duration_s,
            )
        self.segment = Segment(now_s, max(duration_s, 0.0), coeffs, linear)
        self.state = state
        self.trajectory_finished = False

    def current_goal(self, now_s: float) -> np.ndarray:
        """``plan_current_goal``: the setpoint now (x, y, z, yaw) of the plan being flown, else
        the last one."""
        if self.active() and self.segment is not None:
            return np.asarray(self.segment.evaluate(now_s)[0], float)
        return self.last

    def plan_spiral(
        self,
        sideways: bool,
        clockwise: bool,
        angle_rad: float,
        r0_m: float,
        rf_m: float,
        ascent_m: float,
        duration_s: float,
        now_s: float,
    ) -> None:
        """``plan_spiral_from`` (planner.c): one no-jerk degree-7 segment from the current
        setpoint to the end of the arc, with the spiral's velocity and acceleration at both
        ends (the centre beside the drone, or ahead of it when ``sideways``)."""
        angle = max(-2 * math.pi, min(2 * math.pi, angle_rad))
        r0, rf = max(r0_m, 0.0), max(rf_m, 0.0)
        t = max(duration_s, 1e-3)
        sense = 1.0 if clockwise else -1.0
        omz, dz, dr = -sense * angle / t, ascent_m / t, (rf - r0) / t
        start = self.current_goal(now_s)
        phi0 = math.remainder(float(start[3]), 2 * math.pi)
        phif = phi0 - sense * angle

        def ring(r: float, phi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            """Offset from the centre, velocity and acceleration on the spiral at (r, phi)."""
            c, s = math.cos(phi), math.sin(phi)
            if sideways:
                offset = (-sense * r * c, -sense * r * s)
                vel = (sense * (r * s * omz - dr * c), sense * (-r * c * omz - dr * s))
                acc = (
                    sense * (r * c * omz * omz + 2 * dr * s * omz),
                    sense * (r * s * omz * omz - 2 * dr * c * omz),
                )
            else:
                offset = (-sense * r * s, sense * r * c)
                vel = (-sense * (r * c * omz + dr * s), sense * (-r * s * omz + dr * c))
                acc = (
                    sense * (r * s * omz * omz - 2 * dr * c * omz),
                    sense * (-r * c * omz * omz - 2 * dr * s * omz),
                )
            return np.array(offset), np.array(vel), np.array(acc)

        off0, vel0, acc0 = ring(r0, phi0)
        offf, velf, accf = ring(rf, phif)
        center = np.asarray(start[:2], float) - off0
        p0 = np.array([start[0], start[1], start[2], phi0])
        p1 = np.array([*(center + offf), start[2] + ascent_m, phif])
        v0 = np.array([*vel0, dz, omz])
        v1 = np.array([*velf, dz, omz])
        a0 = np.array([*acc0, 0.0, 0.0])
        a1 = np.array([*accf, 0.0, 0.0])
        coeffs = no_jerk_coefficients(p0, v0, a0, p1, v1, a1, t)
        self.segment = Segment(now_s, t, coeffs)
        self.state = FLYING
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
