"""Vectorised closed-loop dynamics of all simulated drones, ground contact, collisions, and the
Lighthouse-like estimate (true state plus noise and latency, plus drift while Lighthouse is lost).

The firmware layer writes the control references (``motors_on``, modes, ``ref_*``) each tick;
:meth:`World.step` advances every drone by ``dt_s``.  No sockets, no clock: time is passed in.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from rrtapf_flight.sim.specs import CylinderSpec, DynamicsParams, EstimateParams, SimDroneSpec
from rrtapf_flight.sim.toc import GRAVITY_MPS2

MODE_POS, MODE_VEL, MODE_ACC = 0, 1, 2
"""Per-axis-group control modes: track a position (with velocity/acceleration feed-forward),
track a velocity, or apply an acceleration (attitude/thrust commands, level-out)."""
YAW_ABS, YAW_RATE = 0, 1
GROUND_EPS_M = 0.005


class Dynamics(Protocol):
    """The seam between the firmware emulation and the physics."""

    def step(self, dt_s: float) -> list[int]:
        """Advance by ``dt_s``; returns the indices of drones that collided in this step."""
        ...


class World:
    """State arrays of shape (N, 3) / (N,) for N drones, and the static cylinders."""

    def __init__(self, drones: list[SimDroneSpec], obstacles: list[CylinderSpec],
                 dynamics: DynamicsParams, estimate: EstimateParams, dt_s: float,
                 rng: np.random.Generator) -> None:
        n = len(drones)
        self.n = n
        self.p = dynamics
        self.e = estimate
        self.dt_s = dt_s
        self.rng = rng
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
        self.lighthouse_ok = np.ones(n, bool)
        self.est_offset = np.zeros((n, 3))
        self.est_offset_vel = np.zeros((n, 3))
        self.est_pos = self.pos.copy()
        self.est_vel = np.zeros((n, 3))
        self.lag_ticks = max(0, int(round(estimate.latency_s / dt_s)))
        self._hist = np.repeat(np.hstack([self.pos, self.vel])[None], self.lag_ticks + 1, axis=0)
        self._tick = 0
        self.obs_xy = np.array([o.center_m for o in obstacles], float).reshape(-1, 2)
        self.obs_r = np.array([o.radius_m for o in obstacles], float)
        self.obs_h = np.array([np.inf if o.height_m is None else o.height_m for o in obstacles],
                              float)

    def step(self, dt_s: float) -> list[int]:
        p = self.p
        on = self.motors_on & ~self.crashed
        p_ctrl = self.pos + self.est_offset
        v_ctrl = self.vel + self.est_offset_vel
        err = self.ref_pos - p_ctrl
        v_des = self.ref_vel.copy()
        pos_xy = self.mode_xy == MODE_POS
        pos_z = self.mode_z == MODE_POS
        v_des[pos_xy, :2] += p.pos_gain_xy * err[pos_xy, :2]
        v_des[pos_z, 2] += p.pos_gain_z * err[pos_z, 2]
        speed_xy = np.hypot(v_des[:, 0], v_des[:, 1])
        scale = np.minimum(1.0, p.max_speed_xy_mps / np.maximum(speed_xy, 1e-9))
        v_des[:, :2] *= scale[:, None]
        np.clip(v_des[:, 2], -p.max_speed_z_mps, p.max_speed_z_mps, out=v_des[:, 2])
        acc = np.empty((self.n, 3))
        acc[:, :2] = p.vel_gain_xy * (v_des[:, :2] - v_ctrl[:, :2])
        acc[:, 2] = p.vel_gain_z * (v_des[:, 2] - v_ctrl[:, 2])
        acc[pos_xy, :2] += self.ref_acc[pos_xy, :2]
        acc[pos_z, 2] += self.ref_acc[pos_z, 2]
        att_xy = self.mode_xy == MODE_ACC
        acc[att_xy, :2] = self.ref_acc[att_xy, :2] - p.drag_per_s * self.vel[att_xy, :2]
        att_z = self.mode_z == MODE_ACC
        acc[att_z, 2] = self.ref_acc[att_z, 2]
        a_xy = np.hypot(acc[:, 0], acc[:, 1])
        acc[:, :2] *= np.minimum(1.0, p.max_accel_xy_mps2 / np.maximum(a_xy, 1e-9))[:, None]
        np.clip(acc[:, 2], -p.max_accel_z_mps2, p.max_accel_z_mps2, out=acc[:, 2])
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
        self._step_estimate(dt_s)
        return self._collisions()

    def _step_yaw(self, on: np.ndarray, dt_s: float) -> None:
        p = self.p
        wrapped = (self.ref_yaw - self.yaw + np.pi) % (2 * np.pi) - np.pi
        rate = np.where(self.yaw_mode == YAW_ABS, p.yaw_gain * wrapped, self.ref_yaw_rate)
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
        airborne = (self.pos[:, 2] > GROUND_EPS_M) | self.motors_on
        hit = np.zeros(self.n, bool)
        if len(self.obs_r):
            d_xy = np.hypot(self.pos[:, None, 0] - self.obs_xy[None, :, 0],
                            self.pos[:, None, 1] - self.obs_xy[None, :, 1])
            inside = (d_xy < self.obs_r[None, :] + r) & (self.pos[:, None, 2] < self.obs_h[None, :])
            hit |= inside.any(axis=1) & airborne
        if self.n > 1:
            diff = self.pos[:, None, :] - self.pos[None, :, :]
            close = np.einsum("ijk,ijk->ij", diff, diff) < (2 * r) ** 2
            np.fill_diagonal(close, False)
            close &= airborne[:, None] | airborne[None, :]
            hit |= close.any(axis=1)
        new = hit & ~self.crashed
        self.vel[new, :2] = 0.0
        self.crashed |= hit
        return [int(k) for k in np.flatnonzero(new)]
