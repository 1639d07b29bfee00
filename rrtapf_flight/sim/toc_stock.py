"""The stock firmware's log groups and parameters beyond what a flight stack needs, with
plausible live values: what cflib's examples and the Crazyflie client read (stabilizer,
controller, posCtl, motor, memTst logs; PID, cpu, ring, motor-override and battery-threshold
parameters).  The reference list is :mod:`rrtapf_flight.sim.firmware_toc`.

The simulated closed loop is a model, not the firmware's cascaded PID: controller outputs are
those of a quadrotor following its reference (thrust from the vertical acceleration, the
attitude that tilts the thrust), and the PID gains, LED-ring and motor-override parameters are
stored, persisted and read back but change nothing in the simulated flight.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from rrtapf_flight.sim.firmware_toc import FIRMWARE_PARAMS
from rrtapf_flight.sim.tocdefs import (
    GRAVITY_MPS2,
    HOVER_THRUST,
    I32,
    U32,
    F,
    LogVar,
    ParamDef,
    attitude_rad,
)

MAX_PWM = 65535.0


def thrust(d: Any) -> float:
    """Collective thrust command (0..65535): hover thrust scaled by the vertical acceleration,
    0 with the motors off."""
    if not d.motors_on:
        return 0.0
    return min(MAX_PWM, max(0.0, HOVER_THRUST * (1.0 + float(d.acc[2]) / GRAVITY_MPS2)))


def _attitude_deg(k: int, sign: float = 1.0) -> Callable[[Any], float]:
    return lambda d: sign * math.degrees(attitude_rad(d)[k])


def _body(values: str, axis: int) -> Callable[[Any], float]:
    """x (axis 0) or y (1) of the estimated position or velocity in the yaw-aligned frame."""

    def get(d: Any) -> float:
        v = d.est_pos if values == "pos" else d.est_vel
        yaw = float(d.world.yaw[d.index])
        c, s = math.cos(yaw), math.sin(yaw)
        return float(c * v[0] + s * v[1]) if axis == 0 else float(-s * v[0] + c * v[1])

    return get


def _zero(_d: Any) -> float:
    return 0.0


def _yaw_rate_dps(d: Any) -> float:
    return math.degrees(float(d.world.yaw_rate[d.index]))


STOCK_LOG_VARS: tuple[LogVar, ...] = (
    LogVar("stabilizer", "roll", F, _attitude_deg(0)),
    LogVar("stabilizer", "pitch", F, _attitude_deg(1, -1.0)),
    LogVar("stabilizer", "yaw", F, _attitude_deg(2)),
    LogVar("stabilizer", "thrust", F, thrust),
    LogVar("controller", "cmd_thrust", F, thrust),
    LogVar("controller", "cmd_roll", F, _zero),
    LogVar("controller", "cmd_pitch", F, _zero),
    LogVar("controller", "cmd_yaw", F, _zero),
    LogVar("controller", "r_roll", F, _zero),
    LogVar("controller", "r_pitch", F, _zero),
    LogVar("controller", "r_yaw", F, lambda d: float(d.world.yaw_rate[d.index])),
    LogVar("controller", "accelz", F, lambda d: 1.0 + float(d.acc[2]) / GRAVITY_MPS2),
    LogVar("controller", "actuatorThrust", F, thrust),
    LogVar("controller", "roll", F, _attitude_deg(0)),
    LogVar("controller", "pitch", F, _attitude_deg(1)),
    LogVar("controller", "yaw", F, _attitude_deg(2)),
    LogVar("controller", "rollRate", F, _zero),
    LogVar("controller", "pitchRate", F, _zero),
    LogVar("controller", "yawRate", F, _yaw_rate_dps),
    *(
        LogVar("posCtl", f"target{a.upper()}", F, lambda d, k=k: float(d.world.ref_pos[d.index, k]))
        for k, a in enumerate("xyz")
    ),
    *(
        LogVar(
            "posCtl", f"targetV{a.upper()}", F, lambda d, k=k: float(d.world.ref_vel[d.index, k])
        )
        for k, a in enumerate("xyz")
    ),
    LogVar("posCtl", "bodyX", F, _body("pos", 0)),
    LogVar("posCtl", "bodyY", F, _body("pos", 1)),
    LogVar("posCtl", "bodyVX", F, _body("vel", 0)),
    LogVar("posCtl", "bodyVY", F, _body("vel", 1)),
    *(LogVar("motor", f"m{k}", U32, thrust) for k in range(1, 5)),
    *(LogVar("motor", f"m{k}req", I32, thrust) for k in range(1, 5)),
    LogVar("memTst", "errCntW", U32, lambda d: d.memory.tester.write_errors),
    LogVar("gyro", "x", F, _zero),  # the model turns about z only: no roll or pitch rate
    LogVar("gyro", "y", F, _zero),
    LogVar("gyro", "z", F, _yaw_rate_dps),
    LogVar("acc", "x", F, _zero),  # a quadrotor tilts its thrust: no body-x/y specific force
    LogVar("acc", "y", F, _zero),
    LogVar("acc", "z", F, lambda d: 1.0 + float(d.acc[2]) / GRAVITY_MPS2 if d.motors_on else 1.0),
)

STOCK_PARAM_GROUPS = (
    "pid_attitude",
    "pid_rate",
    "posCtlPid",
    "velCtlPid",
    "motorPowerSet",
    "cpu",
    "ring",
    "pm",
    "memTst",
    "deck",
)

STOCK_PARAMS: tuple[ParamDef, ...] = tuple(
    ParamDef(v.group, v.name, v.type_byte, v.default)
    for v in FIRMWARE_PARAMS
    if v.group in STOCK_PARAM_GROUPS
)
