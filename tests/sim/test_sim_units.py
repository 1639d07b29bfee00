"""The simulator's pure parts, byte for byte against the spec and cflib's own encoders."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from cflib.utils.encoding import compress_quaternion as cflib_compress

from rrtapf_flight.sim.dynamics import World
from rrtapf_flight.sim.models import CascadedPid, CylinderField, Kinematic, NoObstacles
from rrtapf_flight.sim.planner import FLYING, Planner
from rrtapf_flight.sim.setpoints import decode_generic
from rrtapf_flight.sim.specs import CylinderSpec, DynamicsParams, EstimateParams, SimDroneSpec
from rrtapf_flight.sim.toc import (
    LOG_CRC,
    LOG_VARS,
    PARAM_CRC,
    check_tables,
    compress_quaternion,
    pack_log_value,
    toc_crc,
    toc_item,
)


def test_that_the_log_toc_item_matches_the_spec_example():
    assert (LOG_VARS[0].group, LOG_VARS[0].name) == ("stateEstimate", "x")
    expected = bytes.fromhex("02 00 00 07") + b"stateEstimate\x00x\x00"
    assert toc_item(0, 7, "stateEstimate", "x") == expected


def test_that_toc_crcs_are_distinct_and_follow_the_content():
    check_tables()
    entries = [(v.type_code, v.group, v.name) for v in LOG_VARS]
    assert toc_crc(entries, b"rrtapf-sim-log") == LOG_CRC != PARAM_CRC
    swapped = [entries[1], entries[0], *entries[2:]]
    assert toc_crc(swapped, b"rrtapf-sim-log") != LOG_CRC
    retyped = [(5, *entries[0][1:]), *entries[1:]]
    assert toc_crc(retyped, b"rrtapf-sim-log") != LOG_CRC


@pytest.mark.parametrize(
    "quat",
    [(0.0, 0.0, 0.0, 1.0), (0.1, -0.2, 0.7, 0.68), (-0.5, 0.5, -0.5, 0.5), (0.0, 0.0, -0.9, 0.43)],
)
def test_that_compressed_quaternions_equal_cflibs_encoding(quat):
    assert compress_quaternion(*quat) == cflib_compress(list(quat))


def test_that_log_values_are_packed_like_the_firmware_casts():
    assert struct.unpack("<h", pack_log_value(5, 1.7))[0] == 1
    assert struct.unpack("<h", pack_log_value(5, -1.7))[0] == -1
    assert struct.unpack("<B", pack_log_value(1, 300.0))[0] == 44
    assert struct.unpack("<e", pack_log_value(8, 1e6))[0] == 65504.0
    assert struct.unpack("<f", pack_log_value(7, 0.25))[0] == 0.25


def test_that_the_spec_position_setpoint_example_decodes():
    sp = decode_generic(bytes.fromhex("07 0000803F 00000040 0000003F 0000B442"))
    assert sp is not None and sp.motors
    assert sp.pos == (1.0, 2.0, 0.5)
    assert sp.yaw_rad == pytest.approx(math.pi / 2)
    assert decode_generic(bytes.fromhex("08 0000803F")) is None, "wrong length is dropped"
    assert not decode_generic(bytes((0x42,))).motors, "unknown type: motors off"


def test_that_a_planned_segment_starts_and_ends_at_rest_on_its_boundaries():
    planner = Planner()
    planner.set_from_estimate(np.array([0.0, 0.0, 0.0]), 0.0)
    planner.plan(np.array([1.0, -0.5, 0.8]), math.pi / 2, 2.0, now_s=10.0, state=FLYING)
    pos0, vel0, _ = planner.segment.evaluate(10.0)
    pos1, vel1, acc1 = planner.segment.evaluate(12.0)
    mid, _, _ = planner.segment.evaluate(11.0)
    assert np.allclose(pos0, [0, 0, 0, 0]) and np.allclose(vel0, 0)
    assert np.allclose(pos1, [1.0, -0.5, 0.8, math.pi / 2]) and np.allclose(vel1, 0)
    assert np.allclose(acc1, 0, atol=1e-9)
    assert np.allclose(mid, [0.5, -0.25, 0.4, math.pi / 4])


CLOSED_LOOPS = [CascadedPid(), Kinematic()]
OBSTACLE_MODELS = [NoObstacles(), CylinderField([CylinderSpec((3.0, 3.0), 0.2, 1.0)])]


def _world(closed_loop, n: int = 1) -> World:
    specs = [SimDroneSpec(start_m=(float(i), 0.0, 0.7)) for i in range(n)]
    return World(
        specs,
        [],
        DynamicsParams(),
        EstimateParams(position_noise_m=0.0, velocity_noise_mps=0.0),
        0.005,
        np.random.default_rng(0),
        closed_loop=closed_loop,
    )


@pytest.mark.parametrize("closed_loop", CLOSED_LOOPS, ids=lambda c: type(c).__name__)
def test_that_drones_start_on_the_floor_and_fall_back_to_it_with_motors_off(closed_loop):
    world = _world(closed_loop)
    assert world.pos[0, 2] == 0.0
    world.motors_on[0] = True
    world.ref_pos[0] = (0.0, 0.0, 1.0)
    for _ in range(800):
        world.step(0.005)
    assert world.pos[0, 2] == pytest.approx(1.0, abs=1e-3)
    world.motors_on[0] = False
    for _ in range(200):
        world.step(0.005)
    assert world.pos[0, 2] == 0.0 and world.vel[0, 2] == 0.0


@pytest.mark.parametrize("closed_loop", CLOSED_LOOPS, ids=lambda c: type(c).__name__)
def test_that_a_long_step_respects_the_speed_and_acceleration_limits(closed_loop):
    world = _world(closed_loop)
    world.motors_on[0] = True
    world.ref_pos[0] = (5.0, 0.0, 0.0)
    speeds, accels = [], []
    for _ in range(600):
        world.step(0.005)
        speeds.append(float(np.hypot(*world.vel[0, :2])))
        accels.append(float(np.hypot(*world.acc[0, :2])))
    p = DynamicsParams()
    assert max(speeds) <= p.max_speed_xy_mps + 1e-9
    assert max(accels) <= p.max_accel_xy_mps2 + 1e-9
    assert speeds[-1] == pytest.approx(p.max_speed_xy_mps, rel=0.01)


@pytest.mark.parametrize("model", OBSTACLE_MODELS, ids=lambda m: type(m).__name__)
def test_that_obstacle_models_never_report_free_space_as_touching(model):
    free = np.array([[0.0, 0.0, 0.5], [3.0, 3.0, 1.2], [3.3, 3.0, 0.5]])
    assert not model.touching(free, 0.05).any()


def test_that_a_cylinder_is_touched_from_the_side_but_not_from_above():
    field = CylinderField([CylinderSpec((3.0, 3.0), 0.2, 1.0), CylinderSpec((0.0, 0.0), 0.1)])
    pos = np.array([[3.24, 3.0, 0.5], [3.0, 3.0, 1.01], [0.0, 0.14, 5.0], [0.0, 0.16, 5.0]])
    assert field.touching(pos, 0.05).tolist() == [True, False, True, False]


@pytest.mark.parametrize("yaw_rad", [0.0, 0.7, -2.5, 3.1, -0.01])
def test_that_the_full_state_quaternion_decodes_as_cflib_encoded_it(yaw_rad):
    import math

    from cflib.utils.encoding import compress_quaternion

    from rrtapf_flight.sim.setpoints import decompress_quaternion, quaternion_yaw_rad

    q = (0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2))
    decoded = decompress_quaternion(compress_quaternion(q))
    sign = 1.0 if sum(a * b for a, b in zip(q, decoded, strict=True)) >= 0 else -1.0  # -q: same
    assert decoded == pytest.approx(tuple(sign * v for v in q), abs=2e-3)
    assert quaternion_yaw_rad(decoded) == pytest.approx(yaw_rad, abs=2e-3)
