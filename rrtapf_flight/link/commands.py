"""What the runner asks of a drone, as values: each command knows how to apply itself to a link.

Commands are frozen dataclasses (picklable, loggable) so that they can be queued on a link's
own sender thread (:mod:`rrtapf_flight.link.sender`) and, later, cross a process boundary.
Units as in the names: SI inside; the one conversion cflib needs (position-setpoint yaw in
degrees) happens in :meth:`CrazyflieLink.send_position_setpoint`.

Commander hand-over: the firmware's commander keeps the priority of the last low-level setpoint
(``commander.c``: only ``commanderRelaxPriority()`` lowers it, via a notify-setpoint-stop), and a
high-level command is planned but its setpoints are dropped while a low-level priority is held.
cflib's own ``close_link`` sends such a setpoint, so a drone that any earlier session touched
ignores a plain takeoff. Every high-level sequence here therefore starts with
``notify_setpoint_stop``: :class:`Takeoff`, :class:`Land` and :class:`GoTo` hand the commander to
the high-level commander before their own packet.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol


class Commandable(Protocol):
    """The part of :class:`~rrtapf_flight.link.protocol.Link` that commands the drone."""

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

    def send_full_state_setpoint(
        self,
        position_m: tuple[float, float, float],
        velocity_mps: tuple[float, float, float],
        acceleration_mps2: tuple[float, float, float],
        yaw_rad: float,
    ) -> None: ...

    def notify_setpoint_stop(self, remain_valid_ms: int = 0) -> None: ...

    def stop_motors(self) -> None: ...

    def emergency_stop(self) -> None: ...


@dataclass(frozen=True)
class Takeoff:
    """Hand over the commander, then a high-level takeoff to ``height_m`` (absolute)."""

    height_m: float
    duration_s: float
    yaw_rad: float | None = None
    """None keeps the current yaw (cflib's own default, 0.0, turns the drone to yaw 0)."""
    name = "takeoff"

    def apply(self, link: Commandable) -> None:
        link.notify_setpoint_stop()
        link.takeoff(self.height_m, self.duration_s, yaw_rad=self.yaw_rad)


@dataclass(frozen=True)
class Land:
    """Hand over the commander (ends a low-level stream), then a high-level land to
    ``height_m``; the firmware stops the motors at the end of the landing."""

    duration_s: float
    height_m: float = 0.0
    name = "land"

    def apply(self, link: Commandable) -> None:
        link.notify_setpoint_stop()
        link.land(self.height_m, self.duration_s)


@dataclass(frozen=True)
class GoTo:
    """Hand over the commander, then a high-level go_to (smooth unless ``linear``)."""

    position_m: tuple[float, float, float]
    yaw_rad: float
    duration_s: float
    linear: bool = False
    name = "go_to"

    def apply(self, link: Commandable) -> None:
        link.notify_setpoint_stop()
        x, y, z = self.position_m
        link.go_to(x, y, z, self.yaw_rad, self.duration_s, linear=self.linear)


@dataclass(frozen=True)
class FullState:
    """A low-level full-state setpoint (generic commander type 6): position, velocity and
    acceleration feed-forward, and the yaw (sent as the orientation quaternion)."""

    position_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]
    acceleration_mps2: tuple[float, float, float]
    yaw_rad: float
    name = "full_state_setpoint"

    def apply(self, link: Commandable) -> None:
        link.send_full_state_setpoint(
            self.position_m, self.velocity_mps, self.acceleration_mps2, self.yaw_rad
        )


@dataclass(frozen=True)
class Pause:
    """Let ``duration_s`` pass before the next command (a go_to flown before a landing). The
    sender waits on its own thread; an urgent command (emergency stop) ends the pause."""

    duration_s: float
    name = "pause"

    def apply(self, link: Commandable) -> None:
        raise TypeError("a Pause is carried out by the sender, not by the link")


@dataclass(frozen=True)
class StopMotors:
    """Motors off now (high-level stop and a generic stop setpoint): the drone falls."""

    name = "stop_motors"

    def apply(self, link: Commandable) -> None:
        link.stop_motors()


@dataclass(frozen=True)
class EmergencyStop:
    """Supervisor emergency stop: motors off, the drone locked until it is rebooted."""

    name = "emergency_stop"

    def apply(self, link: Commandable) -> None:
        link.emergency_stop()


Command = Takeoff | Land | GoTo | FullState | Pause | StopMotors | EmergencyStop
