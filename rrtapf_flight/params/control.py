"""Tunables of the flight controller and the mission runner (SI units; see README)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal


@dataclass(frozen=True)
class ControlParams:
    rate_hz: float = field(default=50.0, metadata={"min": 1.0, "max": 500.0})
    """Rate of the navigation loop and of the position setpoint stream."""
    velocity_gain: float = field(default=0.5, metadata={"min": 0.0, "min_exclusive": True})
    """Reference velocity per unit APF force (m/s per force unit): v_ref = velocity_gain * F.
    Following a path the conical attraction is d K_att = 1 force unit, so 0.5 m/s asks for more
    than ``max_speed_mps``; near the goal a larger gain makes the stiff robot-robot repulsion
    chatter (explicit integration), and the equilibrium test then never passes (2.0 did)."""
    max_speed_mps: float = field(
        default=0.3, metadata={"min": 0.0, "min_exclusive": True, "max": 5.0}
    )
    """Speed limit of every UAV's reference."""
    max_accel_mps2: float = field(
        default=1.0, metadata={"min": 0.0, "min_exclusive": True, "max": 20.0}
    )
    """Acceleration limit of every UAV's reference."""
    moving_obstacle_brake_mps2: float = field(default=0.5, metadata={"min": 0.0, "max": 20.0})
    """A reference closes on a moving (tracked) obstacle no faster than braking at this rate
    takes back before its APF disc (``apf.robot_radius``) meets the obstacle's surface, and
    backs away when it is closer (:mod:`rrtapf_flight.controller.braking`). Below
    ``max_accel``, so that the reference can follow the braking curve. 0: no cap (the APF
    alone avoids moving obstacles)."""
    fixed_obstacle_brake_mps2: float = field(default=0.5, metadata={"min": 0.0, "max": 20.0})
    """The same cap towards every obstacle that does not move, with a keep-out disc of
    ``safety.uav_radius + 2 safety.min_obstacle_clearance`` round the reference (it stops one
    clearance short of where the clearance monitor fires, the other for the tracking error):
    a reference turning round a pole at speed no longer overshoots into it. 0: no cap."""
    setpoint_phase: float = field(default=0.25, metadata={"min": 0.0, "max": 0.9})
    """When each tick's setpoints leave, as a fraction of the period after the tick was due
    (0.25: 5 ms at 50 Hz). The link workers hold them until then, so the period the drones
    see no longer jitters with the tick's work (which varies by milliseconds); a tick whose
    work ends later sends at once. 0: each leaves as soon as it is computed (the period the
    drones see then jitters with the loop's work). Link workers only: with ``--link-workers
    0`` setpoints leave as they are computed."""
    zone_margin_m: float = 0.1
    """References and setpoints stay this far inside the flight zone."""
    pose_rate_hz: float = field(
        default=100.0, metadata={"min": 0.0, "min_exclusive": True, "max": 100.0}
    )
    """Rate of the pose log block (rounded to the firmware's 10 ms steps). Each pose is a
    radio packet: a Crazyradio's budget counts it (``rrtapf plan`` prints the budget)."""
    onboard_controller: Literal["mellinger", "pid", "keep"] = "mellinger"
    """The Crazyflie's own controller, set in preflight (``stabilizer.controller``). Every
    setpoint is full-state (reference position with its velocity and acceleration as
    feed-forward); the Mellinger controller uses the feed-forward, the PID controller does not
    (firmware ``position_controller_pid.c``) and lags its reference by about speed / 2 1/s
    (15 cm at 0.3 m/s). ``keep`` leaves the drone's setting alone."""
    accel_feedforward_smoothing_s: float = field(default=0.1, metadata={"min": 0.0, "max": 10.0})
    """Time constant of the low-pass on the acceleration feed-forward (0: the raw velocity
    change of each period). The reference's velocity change per period is capped at
    ``max_accel``, and where the APF's direction wavers from tick to tick (the local goal
    stepping from one path point to the next, 2 cm ahead) the raw change swings between
    +-``max_accel`` every tick: a Mellinger controller would tilt the drone back and forth at
    25 Hz, and a drone whose link drops holds the last setpoint, with its swing, for 0.5 s (a
    table3-short flight had the lost cf1 bend 0.13 m off its way)."""
    max_tracking_error_m: float = 0.3
    """A reference waits for its UAV when the UAV lags behind it by more than this."""
    takeoff_duration_s: float = field(default=2.0, metadata={"min": 0.5, "max": 60.0})
    landing_duration_s: float = field(default=2.5, metadata={"min": 0.5, "max": 60.0})
    time_limit_s: float = field(
        default=120.0, metadata={"min": 0.0, "min_exclusive": True, "max": 86400.0}
    )
    """The mission ends (and lands) after this long in the navigation phase."""
    min_separation_m: float = 0.15
    """Two UAVs closer than this (3-D) are a safety event."""
    settle_window_s: float = field(
        default=2.0, metadata={"min": 0.0, "min_exclusive": True, "max": 60.0}
    )
    settle_distance_m: float = 0.02
    """A UAV in the safe zone whose reference moved less than ``settle_distance_m`` over the
    last ``settle_window_s``, and was not held for its UAV in that time, counts as at the goal
    even if its force stays just above the equilibrium threshold (a crowd at the goal creeps
    instead of settling)."""


@dataclass(frozen=True)
class SafetyParams:
    """Thresholds and reactions of the in-flight safety monitors (see README "Safety")."""

    stale_pose_hold_s: float = field(default=0.1, metadata={"min": 0.0, "min_exclusive": True})
    """A pose older than this holds the UAV's reference (it keeps its last setpoint)."""
    stale_pose_land_s: float = field(default=0.5, metadata={"min": 0.0, "min_exclusive": True})
    """A pose older than this lands the UAV."""
    low_battery_v: float = 3.2
    """Battery below this (in flight, under load) lands the UAV."""
    min_altitude_m: float = 0.15
    """Lowest start altitude (the altitude a UAV flies at) the loader accepts: below about
    15 cm a Crazyflie flies in its own ground effect. Lower it to fly that low on purpose."""
    min_battery_preflight_v: float = 3.7
    """Preflight refuses a UAV whose battery is below this on the ground."""
    uav_radius_m: float = field(default=0.065, metadata={"min": 0.0, "min_exclusive": True})
    """Radius of a UAV with its propellers (a Crazyflie 2.x is 92 mm motor to motor, about
    13 cm across the propeller tips). Clearance monitors count it."""
    min_obstacle_clearance_m: float = 0.03
    """A UAV whose edge (centre minus ``uav_radius_m``) is closer than this to an obstacle's
    surface is a clearance violation: the monitor fires before contact."""
    on_link_loss: Literal["land_all", "continue"] = "land_all"
    """Mission policy when a UAV's link is lost: land the others, or fly on without it."""
    on_obstacle_loss: Literal["land_all", "continue"] = "land_all"
    """Mission policy when a tracked obstacle can no longer be seen (its link is lost, or its
    Lighthouse positioning): land every UAV (it keeps moving where nobody sees it), or fly on
    around its last place, grown by its possible travel (at most 1 m)."""
    on_positioning_loss: Literal["continue", "land_all"] = "continue"
    """Mission policy when a UAV loses its positioning: it comes down blind; the others hold
    (for at most ``blind_hold_s``) and then fly on, or land as well."""
    blind_descent_speed_mps: float = field(
        default=0.5, metadata={"min": 0.0, "min_exclusive": True}
    )
    """A UAV without positioning descends level at this speed from where its estimate was
    (its drifting estimate cannot steer it back; see ``blind_room``), then its motors stop;
    faster from high up (``blind_descent_max_s``)."""
    blind_descent_max_s: float = field(
        default=1.5, metadata={"min": 0.0, "min_exclusive": True, "max": 60.0}
    )
    """A blind descent takes at most this long: from higher than ``blind_descent_speed``
    covers in it, the UAV descends at the speed that does. Its estimate drifts as t^1.5 (an
    accelerometer bias integrated twice), so a descent twice as long drifts nearly three
    times as far: rehearsal swarm10 ``9:lighthouse-loss@6`` had cf10 drift 16 cm into a pole
    in a 2.6 s descent from 1.3 m at 0.5 m/s."""
    blind_room_m: float = field(default=0.2, metadata={"min": 0.0, "max": 1.0})
    """A UAV about to come down blind whose centre is nearer than this to an obstacle's
    surface first moves (while its estimate is still fresh) to the nearest spot that far
    from every obstacle, at most this far away, as it descends: its estimate drifts during
    the descent, and the drone follows it (:func:`rrtapf_flight.runner.footprints.roomy_spot`).
    0: it comes straight down. The same room spreads where a blind or lost UAV may come down
    (the others' landing spots keep clear of it)."""
    landing_clearance_m: float = 0.25
    """A UAV landing closer than this (horizontally) to one lying on the floor first moves
    clear of it (a go_to at its altitude), then lands."""
    blind_hold_s: float = field(default=3.0, metadata={"max": 60.0})
    """The others hold their positions at most this long while a blind UAV comes down."""
    max_consecutive_overruns: int = field(default=25, metadata={"min": 1})
    """This many loop overruns in a row land all UAVs."""
    start_tolerance_m: float = 0.15
    """Preflight: the pose must be this close to the mission's start point."""

    @property
    def obstacle_limit_m(self) -> float:
        """How near an obstacle's surface a UAV's centre may come before the clearance
        monitor fires: ``uav_radius + min_obstacle_clearance``."""
        return self.uav_radius_m + self.min_obstacle_clearance_m

    @property
    def braking_keep_out_m(self) -> float:
        """How near a fixed obstacle's surface the braking cap lets a reference come
        (``control.fixed_obstacle_brake``): one ``min_obstacle_clearance`` short of
        :attr:`obstacle_limit_m`, for the tracking error."""
        return self.obstacle_limit_m + self.min_obstacle_clearance_m
