"""The two seams of the simulated physics, each a Protocol with a trivial implementation:

- :class:`ClosedLoop`: the drone's onboard controller as a map from references to an
  acceleration (``CascadedPid``, the Crazyflie-like default; ``Kinematic``, the trivial one).
- :class:`ObstacleModel`: which drones touch an obstacle (``CylinderField``; ``NoObstacles``).

Both work on all drones at once: arrays of shape (N, 3).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Protocol

import numpy as np

from rrtapf_flight.sim.specs import CylinderSpec, DynamicsParams

MODE_POS, MODE_VEL, MODE_ACC = 0, 1, 2
"""Per-axis-group control modes: track a position, track a velocity, or apply an acceleration
(attitude/thrust commands, level-out)."""

FEEDFORWARD_CONTROLLERS = frozenset({2, 4, 5})
"""``stabilizer.controller`` values whose position control uses the setpoint's velocity and
acceleration (Mellinger, Brescianini, Lee). The PID controller (1, and 0 "auto" on a
Crazyflie 2.x) replaces the velocity of an absolute-position setpoint by its own position loop
(firmware ``position_controller_pid.c``) and ignores the acceleration; INDI (3) is modelled like
it."""


class ClosedLoop(Protocol):
    def acceleration(self, world: Any, params: DynamicsParams, dt_s: float) -> np.ndarray:
        """(N, 3) acceleration of every drone whose motors are on, within the limits of
        ``params``; ``world`` supplies pos/vel, the estimate error, the references and
        ``feedforward`` (N,): which drones' controllers use velocity/acceleration feed-forward."""
        ...


class ObstacleModel(Protocol):
    def touching(self, pos: np.ndarray, radius_m: float) -> np.ndarray:
        """(N,) True where a sphere of ``radius_m`` at ``pos`` (N, 3) touches an obstacle."""
        ...

    def follow(self, pos: np.ndarray) -> None:
        """Move the obstacles carried by drones to those drones' positions ``pos`` (N, 3)."""
        ...


def _desired_velocity(world: Any, params: DynamicsParams) -> np.ndarray:
    """PID outer loop: ``v = k_p (p_ref - p_est)`` on position axes (the setpoint's velocity is
    replaced, as in the firmware), ``v_ref`` on velocity axes; clipped to the speed limits."""
    err = world.ref_pos - (world.pos + world.est_offset)
    v_des = world.ref_vel.copy()
    pos_xy = world.mode_xy == MODE_POS
    pos_z = world.mode_z == MODE_POS
    v_des[pos_xy, :2] = params.pos_gain_xy * err[pos_xy, :2]
    v_des[pos_z, 2] = params.pos_gain_z * err[pos_z, 2]
    speed_xy = np.hypot(v_des[:, 0], v_des[:, 1])
    v_des[:, :2] *= np.minimum(1.0, params.max_speed_xy_mps / np.maximum(speed_xy, 1e-9))[:, None]
    np.clip(v_des[:, 2], -params.max_speed_z_mps, params.max_speed_z_mps, out=v_des[:, 2])
    return v_des


def _mellinger(world: Any, params: DynamicsParams) -> np.ndarray:
    """Mellinger position control: ``a = a_ref + k_p (p_ref - p) + k_d (v_ref - v)`` on
    absolute-position axes (firmware ``controller_mellinger.c``, gains / mass). Any other mode
    is its fallback: level, z held (velocity setpoints are not honoured)."""
    err = world.ref_pos - (world.pos + world.est_offset)
    v_err = world.ref_vel - (world.vel + world.est_offset_vel)
    acc = np.empty_like(err)
    acc[:, :2] = (
        world.ref_acc[:, :2]
        + params.mellinger_kp_xy * err[:, :2]
        + params.mellinger_kd_xy * v_err[:, :2]
    )
    acc[:, 2] = (
        world.ref_acc[:, 2]
        + params.mellinger_kp_z * err[:, 2]
        + params.mellinger_kd_z * v_err[:, 2]
    )
    level = world.mode_xy != MODE_POS
    acc[level, :2] = -params.drag_per_s * world.vel[level, :2]
    return acc


def _limit_and_override(world: Any, params: DynamicsParams, acc: np.ndarray) -> np.ndarray:
    """Attitude/thrust axes, then the acceleration limits."""
    att_xy = world.mode_xy == MODE_ACC
    acc[att_xy, :2] = world.ref_acc[att_xy, :2] - params.drag_per_s * world.vel[att_xy, :2]
    att_z = world.mode_z == MODE_ACC
    acc[att_z, 2] = world.ref_acc[att_z, 2]
    a_xy = np.hypot(acc[:, 0], acc[:, 1])
    acc[:, :2] *= np.minimum(1.0, params.max_accel_xy_mps2 / np.maximum(a_xy, 1e-9))[:, None]
    np.clip(acc[:, 2], -params.max_accel_z_mps2, params.max_accel_z_mps2, out=acc[:, 2])
    return acc


def _with_feedforward(world: Any, params: DynamicsParams, acc_pid: np.ndarray) -> np.ndarray:
    """Drones whose controller uses feed-forward fly :func:`_mellinger` instead."""
    feedforward = getattr(world, "feedforward", None)
    if feedforward is not None and feedforward.any():
        acc_pid[feedforward] = _mellinger(world, params)[feedforward]
    return _limit_and_override(world, params, acc_pid)


class CascadedPid:
    """The firmware's controllers. PID (the default): velocity loop ``a = k_v (v_des - v_est)``
    around the position loop of :func:`_desired_velocity`; drones set to a feed-forward
    controller (:data:`FEEDFORWARD_CONTROLLERS`) fly :func:`_mellinger`."""

    def acceleration(self, world: Any, params: DynamicsParams, dt_s: float) -> np.ndarray:
        v_des = _desired_velocity(world, params)
        v_est = world.vel + world.est_offset_vel
        acc = np.empty_like(v_des)
        acc[:, :2] = params.vel_gain_xy * (v_des[:, :2] - v_est[:, :2])
        acc[:, 2] = params.vel_gain_z * (v_des[:, 2] - v_est[:, 2])
        return _with_feedforward(world, params, acc)


class Kinematic:
    """Trivial controller: reaches the desired velocity within one step, as far as the
    acceleration limits allow (a first-order position response with time constant 1/k_p)."""

    def acceleration(self, world: Any, params: DynamicsParams, dt_s: float) -> np.ndarray:
        v_des = _desired_velocity(world, params)
        acc = (v_des - (world.vel + world.est_offset_vel)) / max(dt_s, 1e-6)
        return _with_feedforward(world, params, acc)


class CylinderField:
    """Vertical cylinders standing on the floor (``height_m`` None: floor to ceiling)."""

    def __init__(self, cylinders: Iterable[CylinderSpec]) -> None:
        cylinders = list(cylinders)
        self.xy = np.array([c.center_m for c in cylinders], float).reshape(-1, 2)
        self.radius = np.array([c.radius_m for c in cylinders], float)
        self.top = np.array(
            [np.inf if c.height_m is None else c.height_m for c in cylinders], float
        )
        self._carried = [
            (k, c.carried_by) for k, c in enumerate(cylinders) if c.carried_by is not None
        ]

    def follow(self, pos: np.ndarray) -> None:
        for k, drone in self._carried:
            self.xy[k] = pos[drone, :2]

    def touching(self, pos: np.ndarray, radius_m: float) -> np.ndarray:
        if not len(self.radius):
            return np.zeros(len(pos), bool)
        d_xy = np.hypot(
            pos[:, None, 0] - self.xy[None, :, 0], pos[:, None, 1] - self.xy[None, :, 1]
        )
        inside = (d_xy < self.radius[None, :] + radius_m) & (pos[:, None, 2] < self.top[None, :])
        return inside.any(axis=1)


class NoObstacles:
    """Trivial obstacle model: an empty room."""

    def touching(self, pos: np.ndarray, radius_m: float) -> np.ndarray:
        return np.zeros(len(pos), bool)

    def follow(self, pos: np.ndarray) -> None:
        pass
