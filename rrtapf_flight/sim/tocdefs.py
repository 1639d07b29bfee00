"""What a log variable and a parameter of the simulated firmware are: type codes, flags and
the attitude a log getter reports (crtp-firmware-side.md sections 2.1 and 3.1).  Shared by
:mod:`rrtapf_flight.sim.toc` and :mod:`rrtapf_flight.sim.toc_stock`."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

LOG_TYPES: dict[int, tuple[str, int]] = {
    1: ("B", 1),
    2: ("H", 2),
    3: ("I", 4),
    4: ("b", 1),
    5: ("h", 2),
    6: ("i", 4),
    7: ("f", 4),
    8: ("e", 2),
}
"""Log type code -> (struct code, size)."""

PARAM_TYPES: dict[int, str] = {
    0x08: "B",
    0x09: "H",
    0x0A: "I",
    0x0B: "Q",
    0x00: "b",
    0x01: "h",
    0x02: "i",
    0x03: "q",
    0x05: "e",
    0x06: "f",
    0x07: "d",
}
"""Param value code (type byte & 0x0F) -> struct code."""

PARAM_EXTENDED = 0x10
PARAM_READ_ONLY = 0x40
FP16_MAX = 65504.0
GRAVITY_MPS2 = 9.81
HOVER_THRUST = 38000.0
"""Thrust (cflib units) that holds a Crazyflie 2.1 in hover, for attitude/thrust commands."""


@dataclass(frozen=True)
class LogVar:
    group: str
    name: str
    type_code: int
    getter: Callable[[Any], float]


@dataclass(frozen=True)
class ParamDef:
    group: str
    name: str
    type_byte: int
    default: float

    @property
    def fmt(self) -> str:
        return "<" + PARAM_TYPES[self.type_byte & 0x0F]

    @property
    def is_float(self) -> bool:
        return (self.type_byte & 0x0F) in (0x05, 0x06, 0x07)


def compress_quaternion(qx: float, qy: float, qz: float, qw: float) -> int:
    """The firmware's 32-bit "smallest three" quaternion encoding (quatcompress.h)."""
    q = (qx, qy, qz, qw)
    norm = math.sqrt(sum(c * c for c in q)) or 1.0
    q = tuple(c / norm for c in q)
    largest = max(range(4), key=lambda k: abs(q[k]))
    negate = q[largest] < 0
    comp = largest
    for k in range(4):
        if k != largest:
            negbit = int((q[k] < 0) ^ negate)
            mag = int(511 * (abs(q[k]) * math.sqrt(2.0)) + 0.5)
            comp = (comp << 10) | (negbit << 9) | mag
    return comp


def attitude_rad(drone: Any) -> tuple[float, float, float]:
    """Roll, pitch, yaw implied by the horizontal acceleration (a thrust-tilting quadrotor)."""
    yaw = float(drone.world.yaw[drone.index])
    ax, ay = float(drone.acc[0]), float(drone.acc[1])
    c, s = math.cos(yaw), math.sin(yaw)
    ax_b, ay_b = c * ax + s * ay, -s * ax + c * ay
    return math.atan2(-ay_b, GRAVITY_MPS2), math.atan2(ax_b, GRAVITY_MPS2), yaw


def quaternion(drone: Any) -> tuple[float, float, float, float]:
    roll, pitch, yaw = attitude_rad(drone)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


F, I16, U8, U16, U32, I8, I32 = 7, 5, 1, 2, 3, 4, 6
"""Log type codes (log.h): float, int16, uint8, uint16, uint32, int8, int32."""
