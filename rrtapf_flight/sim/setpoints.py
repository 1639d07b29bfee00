"""Decoding of the commander packets (ports 3 and 7) into setpoints the dynamics can track
(crtp-firmware-side.md section 4).  Pure functions of the bytes."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from rrtapf_flight.sim.dynamics import MODE_ACC, MODE_POS, MODE_VEL, YAW_ABS, YAW_RATE
from rrtapf_flight.sim.tocdefs import GRAVITY_MPS2, HOVER_THRUST

_ZERO3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Setpoint:
    """What the controller tracks.  ``motors`` False is a stop/null setpoint (motors off)."""

    motors: bool
    mode_xy: int = MODE_POS
    mode_z: int = MODE_POS
    pos: tuple[float, float, float] = _ZERO3
    vel: tuple[float, float, float] = _ZERO3
    acc: tuple[float, float, float] = _ZERO3
    yaw_mode: int = YAW_RATE
    yaw_rad: float = 0.0
    yaw_rate_radps: float = 0.0
    body_frame: bool = False
    """``vel`` (x, y) and ``acc`` (x, y) are in the body frame; rotated by the current yaw."""


STOP = Setpoint(motors=False)


def _attitude_acc(roll_deg: float, pitch_deg: float) -> tuple[float, float]:
    """Horizontal body-frame acceleration of a level-thrust quadrotor at this attitude."""
    roll = math.radians(max(-60.0, min(60.0, roll_deg)))
    pitch = math.radians(max(-60.0, min(60.0, pitch_deg)))
    return GRAVITY_MPS2 * math.tan(pitch), -GRAVITY_MPS2 * math.tan(roll)


def _thrust_acc(thrust: float) -> float:
    return GRAVITY_MPS2 * (thrust / HOVER_THRUST - 1.0)


_LENGTHS = {1: 16, 2: 16, 3: None, 4: 16, 5: 16, 6: 28, 8: 16, 9: 16, 10: 16, 11: 15}


def decode_generic(payload: bytes) -> Setpoint | None:
    """Port 7 channel 0.  None: drop the packet (wrong length, or CPPM which is not emulated);
    an unknown type is an all-zero setpoint (motors off), as in the firmware."""
    if not payload:
        return None
    kind, body = payload[0], payload[1:]
    expected = _LENGTHS.get(kind)
    if expected is not None and len(body) != expected:
        return None
    if kind == 0:
        return STOP
    if kind == 7:
        if len(body) < 16:
            return None
        x, y, z, yaw_deg = struct.unpack_from("<ffff", body)
        return Setpoint(
            True, MODE_POS, MODE_POS, (x, y, z), yaw_mode=YAW_ABS, yaw_rad=math.radians(yaw_deg)
        )
    if kind in (1, 8):
        vx, vy, vz, rate = struct.unpack("<ffff", body)
        rate = -rate if kind == 1 else rate
        return Setpoint(
            True, MODE_VEL, MODE_VEL, vel=(vx, vy, vz), yaw_rate_radps=math.radians(rate)
        )
    if kind in (2, 9):
        roll, pitch, rate, z = struct.unpack("<ffff", body)
        ax, ay = _attitude_acc(roll, pitch)
        return Setpoint(
            True,
            MODE_ACC,
            MODE_POS,
            pos=(0.0, 0.0, z),
            acc=(ax, ay, 0.0),
            yaw_rate_radps=math.radians(-rate if kind == 2 else rate),
            body_frame=True,
        )
    if kind == 4:
        roll, pitch, rate, vz = struct.unpack("<ffff", body)
        ax, ay = _attitude_acc(roll, pitch)
        return Setpoint(
            True,
            MODE_ACC,
            MODE_VEL,
            vel=(0.0, 0.0, vz),
            acc=(ax, ay, 0.0),
            yaw_rate_radps=math.radians(rate),
            body_frame=True,
        )
    if kind in (5, 10):
        vx, vy, rate, z = struct.unpack("<ffff", body)
        return Setpoint(
            True,
            MODE_VEL,
            MODE_POS,
            pos=(0.0, 0.0, z),
            vel=(vx, vy, 0.0),
            yaw_rate_radps=math.radians(-rate if kind == 5 else rate),
            body_frame=True,
        )
    if kind == 6:
        f = struct.unpack("<hhhhhhhhhIhhh", body)
        return Setpoint(
            True,
            MODE_POS,
            MODE_POS,
            pos=tuple(v / 1000.0 for v in f[0:3]),
            vel=tuple(v / 1000.0 for v in f[3:6]),
            acc=tuple(v / 1000.0 for v in f[6:9]),
            yaw_mode=YAW_ABS,
            yaw_rad=quaternion_yaw_rad(decompress_quaternion(f[9])),
        )
    if kind == 11:
        roll, pitch, rate, thrust, _rate_mode = struct.unpack("<fffHB", body)
        return attitude_thrust(roll, pitch, rate, thrust)
    if kind == 3:
        return None
    return STOP


def decompress_quaternion(comp: int) -> tuple[float, float, float, float]:
    """(x, y, z, w) from the firmware's 32-bit "smallest three" quaternion (``quatcompress.h``):
    2 bits name the largest component, 10 bits each (sign, 9-bit magnitude over 1/sqrt 2)
    the other three, the last of them in the lowest bits."""
    largest = comp >> 30
    q = [0.0, 0.0, 0.0, 0.0]
    squares = 0.0
    for i in (3, 2, 1, 0):
        if i == largest:
            continue
        magnitude = comp & 0x1FF
        negative = (comp >> 9) & 1
        comp >>= 10
        q[i] = math.sqrt(0.5) * magnitude / 0x1FF * (-1.0 if negative else 1.0)
        squares += q[i] * q[i]
    q[largest] = math.sqrt(max(0.0, 1.0 - squares))
    return q[0], q[1], q[2], q[3]


def quaternion_yaw_rad(q: tuple[float, float, float, float]) -> float:
    """Yaw of (x, y, z, w), as the firmware's ``quat2rpy`` gives it (the controllers' yaw
    reference in full-state mode)."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def attitude_thrust(
    roll_deg: float, pitch_deg: float, yaw_rate_dps: float, thrust: float
) -> Setpoint:
    """Attitude + thrust command (legacy RPYT, manual type 11); thrust < 1000 is motors off."""
    if thrust < 1000:
        return STOP
    ax, ay = _attitude_acc(roll_deg, pitch_deg)
    return Setpoint(
        True,
        MODE_ACC,
        MODE_ACC,
        acc=(ax, ay, _thrust_acc(min(thrust, 60000.0))),
        yaw_rate_radps=math.radians(yaw_rate_dps),
        body_frame=True,
    )


def decode_rpyt(payload: bytes) -> Setpoint | None:
    """Port 3: ``[roll, pitch, yaw f32, thrust u16]``; legacy yaw rate sign inverted."""
    if len(payload) != 14:
        return None
    roll, pitch, yaw_rate, thrust = struct.unpack("<fffH", payload)
    return attitude_thrust(roll, pitch, -yaw_rate, thrust)
