"""The reference each UAV is told to fly to: APF force in, limited position reference out.

docs/architecture.md (control structure): the APF integrates a *reference position* per UAV;
the reference moves with a velocity proportional to the APF force (the paper's "step rate":
displacement = rate x force),
limited in speed and acceleration, held when the UAV lags behind it, and clamped to the flight
zone minus a margin. The Crazyflie's onboard controller tracks the reference.

Pure functions over (N, 2) arrays; the altitude of each UAV is held at its start altitude.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rrtapf_flight.mission.model import Box
from rrtapf_flight.params.control import ControlParams


@dataclass(frozen=True)
class References:
    """Horizontal reference state of all UAVs (world frame, m and m/s)."""

    position_m: np.ndarray
    """(N, 2) reference positions."""
    velocity_mps: np.ndarray
    """(N, 2) reference velocities."""
    waiting: np.ndarray
    """(N,) bool: the reference is held because its UAV lags behind it."""
    acceleration_mps2: np.ndarray | None = None
    """(N, 2) the feed-forward sent with the setpoint: the velocity change of each step over
    the period, capped at ``max_accel_mps2``, low-passed with ``accel_feedforward_smoothing_s``;
    None before the first step."""


def zone_limits(zone: Box, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper (x, y, z) corners of the zone shrunk by ``margin_m`` on every side; a
    margin that leaves no room (half the zone's smallest extent, or more) is a ValueError."""
    low = np.array([zone.x_min_m, zone.y_min_m, zone.z_min_m]) + margin_m
    high = np.array([zone.x_max_m, zone.y_max_m, zone.z_max_m]) - margin_m
    if np.any(high <= low):
        raise ValueError(f"control.zone_margin {margin_m} m leaves no flight zone")
    return low, high


def clamp_to_zone(points_m: np.ndarray, zone: Box, margin_m: float) -> np.ndarray:
    """Points (N, 2) or (N, 3) clamped into the zone minus ``margin_m``: the geofence."""
    low, high = zone_limits(zone, margin_m)
    dims = points_m.shape[-1]
    return np.clip(points_m, low[:dims], high[:dims])


def initial_references(start_xy_m: np.ndarray) -> References:
    count = len(start_xy_m)
    return References(
        position_m=np.array(start_xy_m, dtype=float).reshape(count, 2),
        velocity_mps=np.zeros((count, 2)),
        waiting=np.zeros(count, dtype=bool),
    )


def step_references(
    refs: References,
    force: np.ndarray,
    measured_xy_m: np.ndarray,
    params: ControlParams,
    zone: Box,
    dt_s: float,
    limits: tuple[np.ndarray, np.ndarray] | None = None,
    brake: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> References:
    """Advance every reference by one control period ``dt_s``.

    Desired velocity ``velocity_gain * force`` is capped at ``max_speed_mps``; the velocity change
    is capped at ``max_accel_mps2 * dt_s``; a UAV whose measured position is more than
    ``max_tracking_error_m`` from its reference gets a held reference (velocity zero) until it
    catches up; the result is clamped into the zone minus ``zone_margin_m`` (and the velocity
    component into a wall is zeroed). Rows of ``measured_xy_m`` that are NaN (no pose) count as
    lagging, so their references hold. ``limits``: :func:`zone_limits`, if already computed.
    ``brake(desired, positions)``: applied to the capped desired velocity before the
    acceleration limit (:func:`rrtapf_flight.controller.braking.brake_for_obstacles`).
    """
    desired = params.velocity_gain * np.asarray(force, dtype=float)
    speed = np.sqrt(np.einsum("ij,ij->i", desired, desired))
    desired *= (params.max_speed_mps / np.maximum(speed, params.max_speed_mps))[:, None]
    if brake is not None:
        desired = brake(desired, refs.position_m)
    change = desired - refs.velocity_mps
    change_norm = np.sqrt(np.einsum("ij,ij->i", change, change))
    max_change = params.max_accel_mps2 * dt_s
    change *= (max_change / np.maximum(change_norm, max_change))[:, None]
    velocity = refs.velocity_mps + change

    lag = refs.position_m - measured_xy_m
    lag_sq = np.einsum("ij,ij->i", lag, lag)
    waiting = ~(lag_sq <= params.max_tracking_error_m**2)  # NaN (no pose) counts as lagging
    velocity[waiting] = 0.0

    position = refs.position_m + velocity * dt_s
    low, high = limits if limits is not None else zone_limits(zone, params.zone_margin_m)
    clamped = np.clip(position, low[:2], high[:2])
    at_wall = clamped != position
    velocity[at_wall] = 0.0
    acceleration = (velocity - refs.velocity_mps) / dt_s
    # a held or clamped reference stops at once: its feed-forward says only max_accel of that
    accel_norm = np.sqrt(np.einsum("ij,ij->i", acceleration, acceleration))
    acceleration *= (params.max_accel_mps2 / np.maximum(accel_norm, params.max_accel_mps2))[:, None]
    tau_s = params.accel_feedforward_smoothing_s
    if tau_s > 0.0:  # first-order low-pass; a convex mix, so still within max_accel
        before = refs.acceleration_mps2 if refs.acceleration_mps2 is not None else 0.0
        smoothed = before + (dt_s / (tau_s + dt_s)) * (acceleration - before)
        # a held or clamped reference stops now: its feed-forward is this tick's own (the
        # low-pass would go on pushing it for 0.1 s, at a wall into the wall)
        stopped = waiting[:, None] | at_wall
        acceleration = np.where(stopped, acceleration, smoothed)
    return References(
        position_m=clamped, velocity_mps=velocity, waiting=waiting, acceleration_mps2=acceleration
    )


def setpoints(
    refs: References,
    altitudes_m: np.ndarray,
    zone: Box,
    margin_m: float,
    limits: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(N, 3) position setpoints: reference x, y at each UAV's altitude, inside the geofence."""
    n = len(refs.position_m)
    points = np.empty((n, 3))
    points[:, :2] = refs.position_m
    points[:, 2] = altitudes_m
    low, high = limits if limits is not None else zone_limits(zone, margin_m)
    return np.clip(points, low, high, out=points)
