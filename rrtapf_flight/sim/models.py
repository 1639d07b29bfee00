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
"""Per-axis-group control modes: track a position (with velocity/acceleration feed-forward),
track a velocity, or apply an acceleration (attitude/thrust commands, level-out)."""


class ClosedLoop(Protocol):
    def acceleration(self, world: Any, params: DynamicsParams, dt_s: float) -> np.ndarray:
        """(N, 3) acceleration of every drone whose motors are on, within the limits of
        ``params``; ``world`` supplies pos/vel, the estimate error and the references."""
        ...


class ObstacleModel(Protocol):
    def touching(self, pos: np.ndarray, radius_m: float) -> np.ndarray:
        """(N,) True where a sphere of ``radius_m`` at ``pos`` (N, 3) touches an obstacle."""
        ...


def _desired_velocity(world: Any, params: DynamicsParams) -> np.ndarray:
    """Outer loop: ``v = k_p (p_ref - p_est) + v_ff`` on position axes, ``v_ref`` otherwise;
    clipped to the speed limits (horizontal norm, vertical)."""
    err = world.ref_pos - (world.pos + world.est_offset)
    v_des = world.ref_vel.copy()
    pos_xy = world.mode_xy == MODE_POS
    pos_z = world.mode_z == MODE_POS
    v_des[pos_xy, :2] += params.pos_gain_xy * err[pos_xy, :2]
    v_des[pos_z, 2] += params.pos_gain_z * err[pos_z, 2]
    speed_xy = np.hypot(v_des[:, 0], v_des[:, 1])
    v_des[:, :2] *= np.minimum(1.0, params.max_speed_xy_mps / np.maximum(speed_xy, 1e-9))[:, None]
    np.clip(v_des[:, 2], -params.max_speed_z_mps, params.max_speed_z_mps, out=v_des[:, 2])
    return v_des


def _limit_and_override(world: Any, params: DynamicsParams, acc: np.ndarray) -> np.ndarray:
    """Feed-forward on position axes, attitude/thrust axes, then the acceleration limits."""
    pos_xy = world.mode_xy == MODE_POS
    pos_z = world.mode_z == MODE_POS
    acc[pos_xy, :2] += world.ref_acc[pos_xy, :2]
    acc[pos_z, 2] += world.ref_acc[pos_z, 2]
    att_xy = world.mode_xy == MODE_ACC
    acc[att_xy, :2] = world.ref_acc[att_xy, :2] - params.drag_per_s * world.vel[att_xy, :2]
    att_z = world.mode_z == MODE_ACC
    acc[att_z, 2] = world.ref_acc[att_z, 2]
    a_xy = np.hypot(acc[:, 0], acc[:, 1])
    acc[:, :2] *= np.minimum(1.0, params.max_accel_xy_mps2 / np.maximum(a_xy, 1e-9))[:, None]
    np.clip(acc[:, 2], -params.max_accel_z_mps2, params.max_accel_z_mps2, out=acc[:, 2])
    return acc


class CascadedPid:
    """The firmware's cascade: velocity loop ``a = k_v (v_des - v_est)`` around the outer
    position loop (gains and limits from :class:`DynamicsParams`)."""

    def acceleration(self, world: Any, params: DynamicsParams, dt_s: float) -> np.ndarray:
        v_des = _desired_velocity(world, params)
        v_est = world.vel + world.est_offset_vel
        acc = np.empty_like(v_des)
        acc[:, :2] = params.vel_gain_xy * (v_des[:, :2] - v_est[:, :2])
        acc[:, 2] = params.vel_gain_z * (v_des[:, 2] - v_est[:, 2])
        return _limit_and_override(world, params, acc)


class Kinematic:
    """Trivial controller: reaches the desired velocity within one step, as far as the
    acceleration limits allow (a first-order position response with time constant 1/k_p)."""

    def acceleration(self, world: Any, params: DynamicsParams, dt_s: float) -> np.ndarray:
        v_des = _desired_velocity(world, params)
        acc = (v_des - (world.vel + world.est_offset_vel)) / max(dt_s, 1e-6)
        return _limit_and_override(world, params, acc)


class CylinderField:
    """Vertical cylinders standing on the floor (``height_m`` None: floor to ceiling)."""

    def __init__(self, cylinders: Iterable[CylinderSpec]) -> None:
        cylinders = list(cylinders)
        self.xy = np.array([c.center_m for c in cylinders], float).reshape(-1, 2)
        self.radius = np.array([c.radius_m for c in cylinders], float)
        self.top = np.array([np.inf if c.height_m is None else c.height_m for c in cylinders],
                            float)

    def touching(self, pos: np.ndarray, radius_m: float) -> np.ndarray:
        if not len(self.radius):
            return np.zeros(len(pos), bool)
        d_xy = np.hypot(pos[:, None, 0] - self.xy[None, :, 0],
                        pos[:, None, 1] - self.xy[None, :, 1])
        inside = (d_xy < self.radius[None, :] + radius_m) & (pos[:, None, 2] < self.top[None, :])
        return inside.any(axis=1)


class NoObstacles:
    """Trivial obstacle model: an empty room."""

    def touching(self, pos: np.ndarray, radius_m: float) -> np.ndarray:
        return np.zeros(len(pos), bool)
