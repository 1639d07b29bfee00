"""The log and parameter tables of the simulated firmware: TOC item bytes, CRCs, value packing.

Byte formats: crtp-firmware-side.md sections 1.1, 1.4, 2.1 and 3.1.  Getters read a
:class:`rrtapf_flight.sim.firmware.SimDrone`; they are plain functions, the tables are immutable.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Callable
from typing import Any

from rrtapf_flight.sim.toc_stock import STOCK_LOG_VARS, STOCK_PARAMS
from rrtapf_flight.sim.tocdefs import (
    FP16_MAX,
    GRAVITY_MPS2,
    I8,
    I16,
    LOG_TYPES,
    PARAM_EXTENDED,
    PARAM_READ_ONLY,
    PARAM_TYPES,
    U8,
    U16,
    U32,
    F,
    LogVar,
    ParamDef,
    attitude_rad,
    compress_quaternion,
    quaternion,
)

__all__ = [
    "GRAVITY_MPS2",
    "LOG_TYPES",
    "PARAM_EXTENDED",
    "PARAM_READ_ONLY",
    "PARAM_TYPES",
    "compress_quaternion",
    "quaternion",
]


def toc_item(item_id: int, type_byte: int, group: str, name: str) -> bytes:
    """The v2 TOC item reply ``[0x02, id u16, type, group, 0, name, 0]`` (ends on the NUL)."""
    return (
        struct.pack("<BHB", 0x02, item_id, type_byte)
        + group.encode()
        + b"\x00"
        + name.encode()
        + b"\x00"
    )


def toc_crc(entries: list[tuple[int, str, str]], salt: bytes) -> int:
    """A chained CRC-32 over (type, group, name) of every entry, firmware style (section 1.4).

    ``salt`` keeps the log and param CRCs apart (cflib caches both in one directory).
    """
    crc = zlib.crc32(salt)
    for type_byte, group, name in entries:
        data = struct.pack("<IB", crc, type_byte) + group.encode() + b"." + name.encode()
        crc = zlib.crc32(data)
    return crc & 0xFFFFFFFF


def pack_log_value(code: int, value: float) -> bytes:
    """Pack ``value`` as log type ``code`` like the firmware: an integer fetch truncates (C cast)
    and keeps the low bytes; float and FP16 fetches convert; FP16 saturates."""
    fmt, size = LOG_TYPES[code]
    if code == 7:
        return struct.pack("<f", value)
    if code == 8:
        if math.isnan(value):
            return struct.pack("<e", value)
        return struct.pack("<e", max(-FP16_MAX, min(FP16_MAX, value)))
    unsigned = {1: "<B", 2: "<H", 4: "<I"}[size]
    return struct.pack(unsigned, int(value) & ((1 << (8 * size)) - 1))


def _est(axis: int, scale: float = 1.0) -> Callable[[Any], float]:
    return lambda d: float(d.est_pos[axis]) * scale


def _vel(axis: int, scale: float = 1.0) -> Callable[[Any], float]:
    return lambda d: float(d.est_vel[axis]) * scale


def _acc(axis: int, scale: float = 1.0) -> Callable[[Any], float]:
    return lambda d: float(d.acc[axis]) * scale


def _quat(k: int) -> Callable[[Any], float]:
    return lambda d: quaternion(d)[k]


def _ref(axis: int) -> Callable[[Any], float]:
    return lambda d: float(d.world.ref_pos[d.index, axis])


def _ref_vel(axis: int) -> Callable[[Any], float]:
    return lambda d: float(d.world.ref_vel[d.index, axis])


def _bs(mask_attr: str) -> Callable[[Any], float]:
    return lambda d: 0x3 if getattr(d, mask_attr) else 0


LOG_VARS: tuple[LogVar, ...] = (
    LogVar("stateEstimate", "x", F, _est(0)),
    LogVar("stateEstimate", "y", F, _est(1)),
    LogVar("stateEstimate", "z", F, _est(2)),
    LogVar("stateEstimate", "vx", F, _vel(0)),
    LogVar("stateEstimate", "vy", F, _vel(1)),
    LogVar("stateEstimate", "vz", F, _vel(2)),
    LogVar("stateEstimate", "ax", F, _acc(0, 1 / GRAVITY_MPS2)),
    LogVar("stateEstimate", "ay", F, _acc(1, 1 / GRAVITY_MPS2)),
    LogVar("stateEstimate", "az", F, _acc(2, 1 / GRAVITY_MPS2)),
    LogVar("stateEstimate", "roll", F, lambda d: math.degrees(attitude_rad(d)[0])),
    LogVar("stateEstimate", "pitch", F, lambda d: -math.degrees(attitude_rad(d)[1])),
    LogVar("stateEstimate", "yaw", F, lambda d: math.degrees(attitude_rad(d)[2])),
    LogVar("stateEstimate", "qx", F, _quat(0)),
    LogVar("stateEstimate", "qy", F, _quat(1)),
    LogVar("stateEstimate", "qz", F, _quat(2)),
    LogVar("stateEstimate", "qw", F, _quat(3)),
    LogVar("stateEstimateZ", "x", I16, _est(0, 1000.0)),
    LogVar("stateEstimateZ", "y", I16, _est(1, 1000.0)),
    LogVar("stateEstimateZ", "z", I16, _est(2, 1000.0)),
    LogVar("stateEstimateZ", "vx", I16, _vel(0, 1000.0)),
    LogVar("stateEstimateZ", "vy", I16, _vel(1, 1000.0)),
    LogVar("stateEstimateZ", "vz", I16, _vel(2, 1000.0)),
    LogVar("stateEstimateZ", "ax", I16, _acc(0, 1000.0)),
    LogVar("stateEstimateZ", "ay", I16, _acc(1, 1000.0)),
    LogVar("stateEstimateZ", "az", I16, _acc(2, 1000.0)),
    LogVar("stateEstimateZ", "quat", U32, lambda d: compress_quaternion(*quaternion(d))),
    LogVar("stateEstimateZ", "rateRoll", I16, lambda d: 0.0),
    LogVar("stateEstimateZ", "ratePitch", I16, lambda d: 0.0),
    LogVar("stateEstimateZ", "rateYaw", I16, lambda d: 1000.0 * float(d.world.yaw_rate[d.index])),
    LogVar("ctrltarget", "x", F, _ref(0)),
    LogVar("ctrltarget", "y", F, _ref(1)),
    LogVar("ctrltarget", "z", F, _ref(2)),
    LogVar("ctrltarget", "vx", F, _ref_vel(0)),
    LogVar("ctrltarget", "vy", F, _ref_vel(1)),
    LogVar("ctrltarget", "vz", F, _ref_vel(2)),
    LogVar("ctrltarget", "yaw", F, lambda d: math.degrees(float(d.world.ref_yaw[d.index]))),
    LogVar("pm", "vbat", F, lambda d: d.battery.voltage_v(d.motors_on)),
    LogVar("pm", "vbatMV", U16, lambda d: 1000.0 * d.battery.voltage_v(d.motors_on)),
    LogVar("pm", "state", I8, lambda d: d.battery.state(d.motors_on)),
    LogVar("pm", "batteryLevel", U8, lambda d: d.battery.level_percent(d.motors_on)),
    LogVar("kalman", "varX", F, lambda d: d.kalman_variance(position=True)),
    LogVar("kalman", "varY", F, lambda d: d.kalman_variance(position=True)),
    LogVar("kalman", "varZ", F, lambda d: d.kalman_variance(position=True)),
    LogVar("kalman", "varPX", F, lambda d: d.kalman_variance(position=False)),
    LogVar("kalman", "varPY", F, lambda d: d.kalman_variance(position=False)),
    LogVar("kalman", "varPZ", F, lambda d: d.kalman_variance(position=False)),
    LogVar("kalman", "stateX", F, _est(0)),
    LogVar("kalman", "stateY", F, _est(1)),
    LogVar("kalman", "stateZ", F, _est(2)),
    LogVar("supervisor", "info", U16, lambda d: d.supervisor_bits()),
    LogVar("sys", "canfly", U8, lambda d: 1 if d.supervisor_bits() & 0x0008 else 0),
    LogVar("sys", "isFlying", U8, lambda d: 1 if d.supervisor_bits() & 0x0010 else 0),
    LogVar("sys", "isTumbled", U8, lambda d: 1 if d.supervisor_bits() & 0x0020 else 0),
    LogVar("lighthouse", "status", U8, lambda d: 2 if d.lighthouse_ok else 0),
    LogVar("lighthouse", "bsAvailable", U16, lambda d: 0x3),
    LogVar("lighthouse", "bsReceive", U16, _bs("lighthouse_ok")),
    LogVar("lighthouse", "bsActive", U16, _bs("lighthouse_ok")),
    LogVar("lighthouse", "bsCalUd", U16, lambda d: 0x3),
    LogVar("lighthouse", "bsCalCon", U16, lambda d: 0x3),
    LogVar("lighthouse", "bsGeoVal", U16, lambda d: d.memory.lighthouse.valid_mask(False)),
    LogVar("lighthouse", "bsCalVal", U16, lambda d: d.memory.lighthouse.valid_mask(True)),
    LogVar("lighthouse", "x", F, _est(0)),
    LogVar("lighthouse", "y", F, _est(1)),
    LogVar("lighthouse", "z", F, _est(2)),
    LogVar("locSrv", "x", F, lambda d: d.ext_pose[0]),
    LogVar("locSrv", "y", F, lambda d: d.ext_pose[1]),
    LogVar("locSrv", "z", F, lambda d: d.ext_pose[2]),
    LogVar("locSrv", "qx", F, lambda d: d.ext_pose[3]),
    LogVar("locSrv", "qy", F, lambda d: d.ext_pose[4]),
    LogVar("locSrv", "qz", F, lambda d: d.ext_pose[5]),
    LogVar("locSrv", "qw", F, lambda d: d.ext_pose[6]),
    LogVar("radio", "isConnected", U8, lambda d: 1),
    *STOCK_LOG_VARS,
)

_U8C, _F_C, _U16_RO = 0x28, 0x26, 0x69

PARAMS: tuple[ParamDef, ...] = (
    ParamDef("stabilizer", "estimator", _U8C, 2),
    ParamDef("stabilizer", "controller", _U8C, 1),
    ParamDef("stabilizer", "stop", _U8C, 0),
    ParamDef("kalman", "resetEstimation", _U8C, 0),
    ParamDef("kalman", "initialX", _F_C, 0.0),
    ParamDef("kalman", "initialY", _F_C, 0.0),
    ParamDef("kalman", "initialZ", _F_C, 0.0),
    ParamDef("kalman", "initialYaw", _F_C, 0.0),
    ParamDef("commander", "enHighLevel", _U8C, 0),
    ParamDef("hlCommander", "groupmask", _U8C, 0),
    ParamDef("hlCommander", "vtoff", _F_C, 0.5),
    ParamDef("hlCommander", "vland", _F_C, 0.5),
    ParamDef("lighthouse", "method", _U8C, 1),
    ParamDef("lighthouse", "systemType", _U8C, 2),
    ParamDef("lighthouse", "bsCalibReset", _U8C, 0),
    ParamDef("lighthouse", "bsAvailable", _U16_RO, 3),
    ParamDef("locSrv", "extPosStdDev", _F_C, 0.01),
    ParamDef("locSrv", "extQuatStdDev", _F_C, 4.5e-3),
    ParamDef("flightmode", "stabModeRoll", _U8C, 1),
    ParamDef("flightmode", "stabModePitch", _U8C, 1),
    ParamDef("flightmode", "stabModeYaw", _U8C, 0),
    ParamDef("supervisor", "tmblChckEn", 0x18, 1),
    ParamDef("crtpsrv", "echoDelay", 0x09, 0),
    *STOCK_PARAMS,
)

LOG_CRC = toc_crc([(v.type_code, v.group, v.name) for v in LOG_VARS], b"rrtapf-sim-log")
PARAM_CRC = toc_crc([(p.type_byte, p.group, p.name) for p in PARAMS], b"rrtapf-sim-param")
PARAM_IDS: dict[tuple[str, str], int] = {(p.group, p.name): k for k, p in enumerate(PARAMS)}


def check_tables() -> None:
    """Assert the firmware's table invariants (name lengths, type codes, distinct CRCs)."""
    for v in LOG_VARS:
        assert len(v.group) + len(v.name) <= 24 and v.type_code in LOG_TYPES, v
    for p in PARAMS:
        assert len(p.group) + len(p.name) <= 24 and (p.type_byte & 0x0F) in PARAM_TYPES, p
    assert LOG_CRC != PARAM_CRC
