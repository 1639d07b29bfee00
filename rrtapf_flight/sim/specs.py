"""Value objects of the simulator: what a drone, an obstacle and the dynamics look like, and what
the ground-truth side channel reports.  SI units throughout (m, s, rad)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class SimDroneSpec:
    """One simulated Crazyflie.

    The drone starts at rest on the floor below ``start_m``: its z is the altitude a mission
    holds, not a start height, so the true start is ``(x, y, 0)``.
    """

    start_m: tuple[float, float, float]
    start_yaw_rad: float = 0.0
    battery_v: float = 4.1
    """Initial battery voltage (open-circuit); drains with time, faster while flying."""
    carried: Any = None
    """A :data:`~rrtapf_flight.mission.motion.Motion`: the drone is not flown but carried
    (motors off) by that script, from ``start_m`` (its z: the height it is carried at), as a
    tracked obstacle's Crazyflie is by a person or a cart. The script's time starts with
    :meth:`SimServer.start_motion`."""
    carried_radius_m: float = 0.0
    """The radius of the obstacle it marks (a bounce keeps the obstacle's surface inside)."""


@dataclass(frozen=True)
class CylinderSpec:
    """A vertical cylinder standing on the floor; ``height_m`` None means floor to ceiling."""

    center_m: tuple[float, float]
    radius_m: float
    height_m: float | None = None
    carried_by: int | None = None
    """Index of the carried drone (:attr:`SimDroneSpec.carried`) whose position is the
    cylinder's centre: a moving obstacle."""


@dataclass(frozen=True)
class DynamicsParams:
    """Closed-loop response of a Crazyflie 2.x with its PID position controller (and, for
    drones set to it, the Mellinger controller).

    PID, cascaded like the firmware: ``v_des = pos_gain * (p_ref - p)`` (the setpoint's velocity
    is not used: clipped to the speed limits), ``a = vel_gain * (v_des - v)`` (clipped to the
    acceleration limits).  With the
    defaults the horizontal step response is second order with poles at -2.8 and -7.2 1/s
    (dominant time constant about 0.36 s, 63 % of a small step after about 0.5 s).
    """

    pos_gain_xy: float = 2.0
    vel_gain_xy: float = 10.0
    pos_gain_z: float = 2.0
    vel_gain_z: float = 12.0
    max_speed_xy_mps: float = 1.0
    max_speed_z_mps: float = 1.0
    max_accel_xy_mps2: float = 5.0
    max_accel_z_mps2: float = 5.0
    mellinger_kp_xy: float = 0.4 / 0.027
    """Mellinger gains as accelerations: the firmware's ``ctrlMel`` kp_xy 0.4 N/m, kd_xy
    0.2 N s/m, kp_z 1.25, kd_z 0.4, over the Crazyflie 2.1's 27 g."""
    mellinger_kd_xy: float = 0.2 / 0.027
    mellinger_kp_z: float = 1.25 / 0.027
    mellinger_kd_z: float = 0.4 / 0.027
    drag_per_s: float = 0.4
    """Linear drag used when roll and pitch are levelled (watchdog level-out, attitude modes)."""
    yaw_gain: float = 4.0
    max_yaw_rate_radps: float = 3.5
    drone_radius_m: float = 0.065
    """Collision radius of a drone: a Crazyflie 2.x is 92 mm motor to motor and about 13 cm
    across its propeller tips, and a propeller that touches a pole or another drone is a
    crash (``safety.uav_radius`` is the same 6.5 cm). 5 cm, the motors alone, let a simulated
    drone pass 1.5 cm closer than a real one can."""


@dataclass(frozen=True)
class EstimateParams:
    """The Lighthouse-like state estimate that the log reports."""

    position_noise_m: float = 0.002
    velocity_noise_mps: float = 0.01
    latency_s: float = 0.01
    drift_accel_mps2: float = 0.05
    """Std dev of the random-walk acceleration of the estimate error while Lighthouse is lost."""


@dataclass(frozen=True)
class DroneTruth:
    """Ground truth of one drone, read through :meth:`SimServer.ground_truth` (never via CRTP)."""

    time_s: float
    position_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]
    yaw_rad: float
    crashed: bool
    flying: bool
    """Motors on, or off the floor."""
    locked: bool
    battery_v: float
    estimate_m: tuple[float, float, float]
    """What the drone's estimator believes (what the pose log block reports, without latency)."""
