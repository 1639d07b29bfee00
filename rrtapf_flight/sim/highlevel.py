"""The high-level commander's packets (port 8, crtp-firmware-side.md section 5): takeoff, land,
go_to, stop and group masks, planned by :class:`rrtapf_flight.sim.planner.Planner`."""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from rrtapf_flight.sim.planner import FLYING, LANDING

ENOEXEC, EBUSY = 8, 16
SET_GROUP_MASK, STOP, TAKEOFF_2, LAND_2 = 0, 3, 7, 8
TAKEOFF_VEL, LAND_VEL, GO_TO_2, GO_TO_1 = 9, 10, 12, 4
START_TRAJECTORY_1, START_TRAJECTORY_2 = 5, 13
MAX_TRAJECTORY_ID = 31


def _in_group(drone: Any, mask: int) -> bool:
    return mask == 0 or (mask & int(drone.param("hlCommander", "groupmask"))) != 0


def high_level_command(drone: Any, payload: bytes, now_s: float) -> int:
    """Apply one HL command to ``drone`` (a SimDrone); returns the firmware's ret code."""
    cmd, body = payload[0], payload[1:]
    try:
        if cmd == SET_GROUP_MASK:
            drone.params.set_local("hlCommander", "groupmask", body[0])
            return 0
        if not drone.can_fly():
            return EBUSY
        if cmd == STOP:
            if _in_group(drone, body[0]):
                drone.planner.stop()
            return 0
        if cmd in (TAKEOFF_2, LAND_2):
            mask, height, yaw, use_current, duration = struct.unpack("<BffBf", body[:14])
            if _in_group(drone, mask):
                start = drone.planner.current_setpoint()
                goal = np.array([start[0], start[1], height])
                drone.planner.plan(goal, None if use_current else yaw, duration, now_s,
                                   FLYING if cmd == TAKEOFF_2 else LANDING)
            return 0
        if cmd in (TAKEOFF_VEL, LAND_VEL):
            mask, height, relative, yaw, use_current, velocity = struct.unpack(
                "<BfBfBf", body[:15])
            if _in_group(drone, mask):
                start = drone.planner.current_setpoint()
                z = start[2] + height if relative else height
                if velocity <= 0.0:
                    velocity = drone.param("hlCommander",
                                           "vtoff" if cmd == TAKEOFF_VEL else "vland")
                duration = abs(z - start[2]) / max(velocity, 1e-3)
                drone.planner.plan(np.array([start[0], start[1], z]),
                                   None if use_current else yaw, duration, now_s,
                                   FLYING if cmd == TAKEOFF_VEL else LANDING)
            return 0
        if cmd in (GO_TO_2, GO_TO_1):
            if cmd == GO_TO_2:
                mask, relative, linear, x, y, z, yaw, duration = struct.unpack(
                    "<BBBfffff", body[:23])
            else:
                mask, relative, x, y, z, yaw, duration = struct.unpack("<BBfffff", body[:22])
                linear = 0
            if _in_group(drone, mask):
                goal = np.array([x, y, z], float)
                if relative:
                    start = drone.planner.current_setpoint()
                    goal = goal + start[:3]
                    yaw = yaw + float(start[3])
                drone.planner.plan(goal, yaw, duration, now_s, FLYING, linear=bool(linear))
            return 0
        if cmd == START_TRAJECTORY_2 and len(body) >= 5 and body[4] >= MAX_TRAJECTORY_ID:
            return 0
        if cmd == START_TRAJECTORY_1 and len(body) >= 4 and body[3] >= MAX_TRAJECTORY_ID:
            return 0
    except (struct.error, IndexError):
        return ENOEXEC
    return ENOEXEC

