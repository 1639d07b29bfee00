"""Vectorised closed-loop dynamics of all simulated drones, ground contact, collisions, and the
Lighthouse-like estimate (true state plus noise and latency, plus drift while Lighthouse is lost).

The firmware layer writes the control references (``motors_on``, modes, ``ref_*``) each tick;
:meth:`World.step` advances every drone by ``dt_s``.  No sockets, no clock: time is passed in.
"""

from __future__ import annotations

import numpy as np

from rrtapf_flight.mission.motion import motion_state
from rrtapf_flight.sim.models import (
    MODE_ACC,
    MODE_POS,
    MODE_VEL,
    CascadedPid,
    ClosedLoop,
    CylinderField,
    ObstacleModel,
)
from rrtapf_flight.sim.specs import CylinderSpec, DynamicsParams, EstimateParams, SimDroneSpec
from rrtapf_flight.sim.toc import GRAVITY_MPS2

__all__ = ["MODE_ACC", "MODE_POS", "MODE_VEL", "YAW_ABS", "YAW_RATE", "World"]

YAW_ABS, YAW_RATE = 0, 1
GROUND_EPS_M = 0.005


class World:
    """State arrays of shape (N, 3) / (N,) for N drones, and the static cylinders."""

    def __init__(
        self,
        drones: list[SimDroneSpec],
        obstacles: list[CylinderSpec],
        dynamics: DynamicsParams,
        estimate: EstimateParams,
        dt_s: float,
        rng: np.random.Generator,
        closed_loop: ClosedLoop | None = None,
        obstacle_model: ObstacleModel | None = None,
    ) -> None:
        n = len(drones)
        self.n = n
        self.p = dynamics
        self.e = estimate
        self.dt_s = dt_s
        self.rng = rng
        self.closed_loop = closed_loop or CascadedPid()
        self.obstacles = obstacle_model or CylinderField(obstacles)
        self._starts = [tuple(d.start_m) for d in drones]
        self._start_yaws = [d.start_yaw_rad for d in drones]
        self.pos = np.array([[d.start_m[0], d.start_m[1], 0.0] for d in drones], float)
        self.pos = self.pos.reshape(n, 3)
        self.vel = np.zeros((n, 3))
        self.acc = np.zeros((n, 3))
        self.yaw = np.array([d.start_yaw_rad for d in drones], float)
        self.yaw_rate = np.zeros(n)
        self.motors_on = np.zeros(n, bool)
        self.mode_xy = np.zeros(n, int)
        self.mode_z = np.zeros(n, int)
        self.ref_pos = self.pos.copy()
        self.ref_vel = np.zeros((n, 3))
        self.ref_acc = np.zeros((n, 3))
        self.yaw_mode = np.zeros(n, int)
        self.ref_yaw = self.yaw.copy()
        self.ref_yaw_rate = np.zeros(n)
        self.crashed = np.zeros(n, bool)
        self.feedforward = np.zeros(n, bool)
        """Per drone: its ``stabilizer.controller`` uses velocity/acceleration feed-forward."""
        self.lighthouse_ok = np.ones(n, bool)
        self.est_offset = np.zeros((n, 3))
        self.est_offset_vel = np.zeros((n, 3))
        self.est_pos = self.pos.copy()
        self.est_vel = np.zeros((n, 3))
        self.carried = np.array([d.carried is not None for d in drones], bool).reshape(n)
        """Drones carried by a script (tracked obstacles' Crazyflies): never flown."""
        self._carriers = [(i, d) for i, d in enumerate(drones) if d.carried is not None]
        self.carry_time_s = 0.0
        """The carry scripts' time (the simulator sets it; 0 until the motion starts)."""
        self._carry()
        self.lag_ticks = max(0, int(round(estimate.latency_s / dt_s)))
        self._hist = np.repeat(np.hstack([self.pos, self.vel])[None], self.lag_ticks + 1, axis=0)
        self._tick = 0

    def return_to_start(self, i: int) -> bool:
        """Put drone ``i`` back on its start pad if it stands on the floor with its motors off
        (what someone in the lab does before a power cycle); True if it was moved. A boot calls
        it, so repeated scripts start where the first did, without restarting the simulator."""
        if self.motors_on[i] or self.carried[i] or self.pos[i, 2] > 0.05:
            return False
        start = self._starts[i]
        self.pos[i] = (start[0], start[1], 0.0)
        self.vel[i] = self.acc[i] = 0.0
        self.yaw[i], self.yaw_rate[i] = self._start_yaws[i], 0.0
        self.ref_pos[i], self.ref_vel[i], self.ref_acc[i] = self.pos[i], 0.0, 0.0
        self.ref_yaw[i], self.ref_yaw_rate[i] = self.yaw[i], 0.0
        self.est_offset[i] = self.est_offset_vel[i] = 0.0
        self.est_pos[i], self.est_vel[i] = self.pos[i], 0.0
        self._hist[:, i] = np.hstack([self.pos[i], self.vel[i]])
        return True

    def step(self, dt_s: float) -> list[int]:
        p = self.p
        on = self.motors_on & ~self.crashed
        acc = self.closed_loop.acceleration(self, p, dt_s)
        off = ~on
        acc[off, :2] = -p.drag_per_s * self.vel[off, :2]
        acc[off, 2] = -GRAVITY_MPS2
        self.vel += acc * dt_s
        self.pos += self.vel * dt_s
        grounded = self.pos[:, 2] <= 0.0
        self.pos[grounded, 2] = 0.0
        self.vel[grounded & (self.vel[:, 2] < 0.0), 2] = 0.0
        resting = grounded & off
        self.vel[resting] = 0.0
        acc[grounded & (acc[:, 2] < 0.0), 2] = 0.0
        self.acc[:] = acc
        self._step_yaw(on, dt_s)
        self._carry()
        self._step_estimate(dt_s)
        return self._collisions()

    def _carry(self) -> None:
        """Carried drones are where their scripts put them; their obstacles go with them."""
        if not self._carriers:
            return
        for i, spec in self._carriers:
            (x, y), (vx, vy) = motion_state(
                spec.carried, spec.start_m[:2], spec.carried_radius_m, self.carry_time_s
            )
            self.pos[i] = (x, y, spec.start_m[2])
            self.vel[i] = (vx, vy, 0.0)
            self.acc[i] = 0.0
        self.obstacles.follow(self.pos)

    def _step_yaw(self, on: np.ndarray, dt_s: float) -> None:
        p = self.p
        wrapped = (self.ref_yaw - self.yaw + np.pi) % (2 * np.pi) - np.pi
        rate = self.ref_yaw_rate + np.where(self.yaw_mode == YAW_ABS, p.yaw_gain * wrapped, 0.0)
        rate = np.clip(rate, -p.max_yaw_rate_radps, p.max_yaw_rate_radps)
        rate[~on | (self.pos[:, 2] <= 0.0)] = 0.0
        self.yaw_rate[:] = rate
        self.yaw[:] = (self.yaw + rate * dt_s + np.pi) % (2 * np.pi) - np.pi

    def _step_estimate(self, dt_s: float) -> None:
        e = self.e
        lost = ~self.lighthouse_ok
        if lost.any():
            kick = self.rng.normal(0.0, e.drift_accel_mps2 * np.sqrt(dt_s), (int(lost.sum()), 3))
            self.est_offset_vel[lost] += kick
            self.est_offset[lost] += self.est_offset_vel[lost] * dt_s
        found = ~lost
        if found.any():
            decay = np.exp(-dt_s / 0.2)
            self.est_offset[found] *= decay
            self.est_offset_vel[found] *= decay
        self._tick += 1
        slot = self._tick % len(self._hist)
        self._hist[slot, :, :3] = self.pos + self.est_offset
        self._hist[slot, :, 3:] = self.vel + self.est_offset_vel
        old = self._hist[(self._tick - self.lag_ticks) % len(self._hist)]
        self.est_pos[:] = old[:, :3] + self.rng.normal(0.0, e.position_noise_m, (self.n, 3))
        self.est_vel[:] = old[:, 3:] + self.rng.normal(0.0, e.velocity_noise_mps, (self.n, 3))

    def _collisions(self) -> list[int]:
        r = self.p.drone_radius_m
        airborne = ((self.pos[:, 2] > GROUND_EPS_M) | self.motors_on) & ~self.carried
        hit = self.obstacles.touching(self.pos, r) & airborne
        if self.n > 1:
            diff = self.pos[:, None, :] - self.pos[None, :, :]
            close = np.einsum("ijk,ijk->ij", diff, diff) < (2 * r) ** 2
            np.fill_diagonal(close, False)
            close &= airborne[:, None] | airborne[None, :]
            close[self.carried] = False  # a carried drone is inside its own obstacle
            close[:, self.carried] = False
            hit |= close.any(axis=1)
        new = hit & ~self.crashed
        self.vel[new, :2] = 0.0
        self.crashed |= hit
        return [int(k) for k in np.flatnonzero(new)]
