"""Tunables of the flight controller and the mission runner (SI units; see README)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ControlParams:
    rate_hz: float = 50.0
    """Rate of the navigation loop and of the position setpoint stream."""
    velocity_gain: float = 2.0
    """Reference velocity per unit APF force (1/s): v_ref = velocity_gain * F_total."""
    max_speed_mps: float = 0.3
    """Speed limit of every UAV's reference."""
    max_accel_mps2: float = 1.0
    """Acceleration limit of every UAV's reference."""
    zone_margin_m: float = 0.1
    """References and setpoints stay this far inside the flight zone."""
    max_tracking_error_m: float = 0.3
    """A reference waits for its UAV when the UAV lags behind it by more than this."""
    takeoff_duration_s: float = 2.0
    landing_duration_s: float = 2.5
    time_limit_s: float = 120.0
    """The mission ends (and lands) after this long in the navigation phase."""
    min_separation_m: float = 0.15
    """Two UAVs closer than this (3-D) are a safety event."""
