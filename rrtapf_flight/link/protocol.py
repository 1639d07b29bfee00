"""The link seam: what the runner (and preflight) may ask of one UAV's link.

Two implementations, tested by one shared suite (``tests/link/test_link_protocol.py``):

- :class:`rrtapf_flight.link.CrazyflieLink`: the real one, cflib over any URI of the scheme
  table (a Crazyflie over radio, or a simulated one over UDP);
- :class:`rrtapf_flight.link.KinematicLink`: the trivial one, no cflib and no sockets: a point
  that does what it is told, for fast tests of code above the link.

Units as in cflib, spelled out: high-level yaw in radians, position-setpoint yaw in degrees.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Protocol, runtime_checkable

from rrtapf_flight.link.samples import EstimatorReset, LinkStats, PoseSample, StatusSample

PoseListener = Callable[[PoseSample], None]
StatusListener = Callable[[StatusSample], None]
LostListener = Callable[[str, str], None]
"""Called with (uav_id, reason) when the link is lost."""
RestoredListener = Callable[[str], None]
"""Called with uav_id when a silent link delivers packets again."""


@runtime_checkable
class Link(Protocol):
    uav_id: str
    uri: str
    link_lost: threading.Event
    """Set while the link is lost."""
    link_lost_reason: str | None

    @property
    def is_open(self) -> bool: ...

    @property
    def is_connected(self) -> bool:
        """Open, connected and not lost: commands can be expected to arrive."""
        ...

    def now(self) -> float:
        """The link's clock: the time base of every ``t_receive_s``."""
        ...

    def open(self, timeout_s: float | None = None) -> None:
        """Connect within ``timeout_s`` or raise ``LinkError`` naming the UAV."""
        ...

    def close(self) -> None:
        """Release the link without commanding the drone (no landing, no motor cut)."""
        ...

    def start_telemetry(
        self,
        pose_period_ms: int = 10,
        status_period_ms: int = 100,
        timeout_s: float = 2.0,
    ) -> None: ...

    def add_pose_listener(self, listener: PoseListener) -> None: ...

    def remove_pose_listener(self, listener: PoseListener) -> None: ...

    def add_status_listener(self, listener: StatusListener) -> None: ...

    def remove_status_listener(self, listener: StatusListener) -> None: ...

    def add_link_lost_listener(self, listener: LostListener) -> None: ...

    def add_link_restored_listener(self, listener: RestoredListener) -> None: ...

    def latest_pose(self) -> PoseSample | None: ...

    def latest_status(self) -> StatusSample | None: ...

    def wait_for_pose(self, timeout_s: float, after_s: float | None = None) -> PoseSample:
        """The first pose received after ``after_s``; ``LinkError`` after ``timeout_s``."""
        ...

    def wait_for_status(self, timeout_s: float, after_s: float | None = None) -> StatusSample: ...

    def stats(self) -> LinkStats: ...

    def reset_estimator(
        self,
        timeout_s: float = 10.0,
        *,
        period_ms: int = 100,
        window: int = 10,
        threshold: float = 0.001,
    ) -> EstimatorReset:
        """Reset the estimator and wait (bounded) until it settles; ``LinkError`` if not."""
        ...

    def set_param(self, name: str, value: float | int, timeout_s: float = 2.0) -> None:
        """Write a parameter and wait (bounded) for the drone's echo; ``LinkError`` if not."""
        ...

    def arm(self, timeout_s: float = 1.0) -> tuple[bool, bool]:
        """The supervisor's arming request: (success, is_armed) as the drone answered."""
        ...

    def takeoff(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None: ...

    def land(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None: ...

    def go_to(
        self,
        x_m: float,
        y_m: float,
        z_m: float,
        yaw_rad: float,
        duration_s: float,
        *,
        relative: bool = False,
        linear: bool = False,
    ) -> None: ...

    def send_position_setpoint(
        self, x_m: float, y_m: float, z_m: float, yaw_deg: float
    ) -> None: ...

    def send_full_state_setpoint(
        self,
        position_m: tuple[float, float, float],
        velocity_mps: tuple[float, float, float],
        acceleration_mps2: tuple[float, float, float],
        yaw_rad: float,
    ) -> None:
        """Position with velocity and acceleration feed-forward; yaw in radians."""
        ...

    def notify_setpoint_stop(self, remain_valid_ms: int = 0) -> None: ...

    def stop_motors(self) -> None: ...

    def emergency_stop(self) -> None: ...

    def emergency_keepalive(self) -> None: ...
