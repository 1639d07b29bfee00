"""The high-level commander's packets (port 8, crtp-firmware-side.md section 5): takeoff, land,
go_to, spiral, stop, group masks and uploaded trajectories (define, start), planned by
:class:`rrtapf_flight.sim.planner.Planner`."""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np

from rrtapf_flight.sim.planner import FLYING, LANDING
from rrtapf_flight.sim.trajectory import (
    POLY4D_PIECE_BYTES,
    decode_compressed,
    decode_poly4d,
    overruns,
    start_trajectory,
)

ENOEXEC, EBUSY = 8, 16
SET_GROUP_MASK, STOP, TAKEOFF_2, LAND_2 = 0, 3, 7, 8
TAKEOFF_VEL, LAND_VEL, GO_TO_2, GO_TO_1, SPIRAL = 9, 10, 12, 4, 11
START_TRAJECTORY_1, START_TRAJECTORY_2, DEFINE_TRAJECTORY = 5, 13, 6
MAX_TRAJECTORY_ID = 10
"""``NUM_TRAJECTORY_DEFINITIONS`` (crtp_commander_high_level.c): ids 0..9."""
LOCATION_MEMORY = 1
TYPE_POLY4D, TYPE_COMPRESSED = 0, 1


def _in_group(drone: Any, mask: int) -> bool:
    return mask == 0 or (mask & int(drone.param("hlCommander", "groupmask"))) != 0


_FLOAT_OFFSETS = {
    TAKEOFF_2: (1, 5, 10),
    LAND_2: (1, 5, 10),
    TAKEOFF_VEL: (1, 6, 11),
    LAND_VEL: (1, 6, 11),
    GO_TO_2: (3, 7, 11, 15, 19),
    GO_TO_1: (2, 6, 10, 14, 18),
    SPIRAL: (3, 7, 11, 15, 19),
}
"""Command -> byte offsets of its float arguments in the body (after the command byte)."""


def _non_finite(cmd: int, body: bytes) -> bool:
    """Whether a float argument of a takeoff, land, go_to or spiral is NaN or infinite (the
    firmware would plan with it and fly NaN setpoints; the simulator refuses instead)."""
    values = [
        struct.unpack_from("<f", body, o)[0]
        for o in _FLOAT_OFFSETS.get(cmd, ())
        if o + 4 <= len(body)
    ]
    return not all(math.isfinite(v) for v in values)


def high_level_command(drone: Any, payload: bytes, now_s: float) -> int:
    """Apply one HL command to ``drone`` (a SimDrone); returns the firmware's ret code."""
    cmd, body = payload[0], payload[1:]
    if _non_finite(cmd, body):
        drone.events.append(
            (
                now_s,
                f"high-level command {cmd} with a NaN or infinite "
                "argument refused (the firmware would fly it)",
            )
        )
        return ENOEXEC
    try:
        if cmd == SET_GROUP_MASK:
            drone.params.set_local("hlCommander", "groupmask", body[0])
            return 0
        if cmd == DEFINE_TRAJECTORY:
            return _define(drone, body)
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
                drone.planner.plan(
                    goal,
                    None if use_current else yaw,
                    duration,
                    now_s,
                    FLYING if cmd == TAKEOFF_2 else LANDING,
                    from_rest=True,
                )
            return 0
        if cmd in (TAKEOFF_VEL, LAND_VEL):
            mask, height, relative, yaw, use_current, velocity = struct.unpack("<BfBfBf", body[:15])
            if _in_group(drone, mask):
                start = drone.planner.current_setpoint()
                z = start[2] + height if relative else height
                if velocity <= 0.0:
                    velocity = drone.param(
                        "hlCommander", "vtoff" if cmd == TAKEOFF_VEL else "vland"
                    )
                duration = abs(z - start[2]) / max(velocity, 1e-3)
                drone.planner.plan(
                    np.array([start[0], start[1], z]),
                    None if use_current else yaw,
                    duration,
                    now_s,
                    FLYING if cmd == TAKEOFF_VEL else LANDING,
                    from_rest=True,
                )
            return 0
        if cmd in (GO_TO_2, GO_TO_1):
            if cmd == GO_TO_2:
                mask, relative, linear, x, y, z, yaw, duration = struct.unpack(
                    "<BBBfffff", body[:23]
                )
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
        if cmd == SPIRAL:
            mask, sideways, clockwise, angle, r0, rf, ascent, duration = struct.unpack(
                "<BBBfffff", body[:23]
            )
            if _in_group(drone, mask):
                drone.planner.plan_spiral(
                    bool(sideways), bool(clockwise), angle, r0, rf, ascent, duration, now_s
                )
            return 0
        if cmd == START_TRAJECTORY_2:
            mask, rel_pos, rel_yaw, reverse, traj_id, scale = struct.unpack("<BBBBBf", body[:9])
            return _start(
                drone, now_s, mask, bool(rel_pos), bool(rel_yaw), bool(reverse), traj_id, scale
            )
        if cmd == START_TRAJECTORY_1:
            mask, rel_pos, reverse, traj_id, scale = struct.unpack("<BBBBf", body[:8])
            return _start(drone, now_s, mask, bool(rel_pos), False, bool(reverse), traj_id, scale)
    except (struct.error, IndexError):
        return ENOEXEC
    return ENOEXEC


def _define(drone: Any, body: bytes) -> int:
    """DEFINE_TRAJECTORY: remember where trajectory ``traj_id`` lies in the memory (the
    firmware checks neither the offset nor the piece count)."""
    traj_id, location, kind, offset, n_pieces = struct.unpack("<BBBIB", body[:8])
    if traj_id >= MAX_TRAJECTORY_ID:
        return ENOEXEC
    if location == LOCATION_MEMORY and kind in (TYPE_POLY4D, TYPE_COMPRESSED):
        drone.trajectory_definitions[traj_id] = (kind, offset, n_pieces)
    else:
        drone.trajectory_definitions.pop(traj_id, None)
    return 0


def _start(
    drone: Any,
    now_s: float,
    mask: int,
    relative_position: bool,
    relative_yaw: bool,
    reverse: bool,
    traj_id: int,
    time_scale: float,
) -> int:
    """START_TRAJECTORY: fly a defined trajectory from now, relative to the current setpoint
    if asked.  An id beyond the table or an undefined one does nothing (ret 0); a compressed
    trajectory reversed or time-scaled is ENOEXEC.  A trajectory that reads past the memory
    is flown as read (zeros beyond it) and noted in the drone's events."""
    if traj_id >= MAX_TRAJECTORY_ID or not _in_group(drone, mask):
        return 0
    definition = drone.trajectory_definitions.get(traj_id)
    if definition is None:
        return 0
    kind, offset, n_pieces = definition
    if not time_scale > 0.0 or not math.isfinite(time_scale):
        drone.events.append(
            (
                now_s,
                f"trajectory {traj_id}: time scale {time_scale} not flown "
                "(the firmware would divide by it)",
            )
        )
        return 0
    memory = bytes(drone.memory.trajectory.data)
    if kind == TYPE_COMPRESSED:
        if reverse or time_scale != 1.0:
            return ENOEXEC
        pieces, n_bytes = decode_compressed(memory, offset)
        relative_yaw = False
    else:
        pieces = decode_poly4d(memory, offset, n_pieces)
        n_bytes = max(n_pieces, 1) * POLY4D_PIECE_BYTES
    if overruns(memory, offset, n_bytes):
        drone.events.append((now_s, f"trajectory {traj_id} reads past the trajectory memory"))
    drone.planner.fly(
        start_trajectory(
            pieces,
            now_s,
            time_scale,
            reverse,
            relative_position,
            relative_yaw,
            drone.planner.current_setpoint(),
        )
    )
    return 0
