"""Uploaded trajectories as the firmware's planner flies them: poly4d and compressed decoding,
time scale, reversal, relative start, the held end point (pure: rrtapf_flight.sim.trajectory)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cflib.crazyflie.mem import CompressedSegment, CompressedStart, Poly4D

from rrtapf_flight.sim.trajectory import (
    POLY4D_PIECE_BYTES,
    decode_compressed,
    decode_poly4d,
    overruns,
    start_trajectory,
)


def _poly4d_bytes(pieces: list[Poly4D]) -> bytes:
    return b"".join(bytes(p.pack()) for p in pieces)


def _cubic_piece() -> Poly4D:
    """x = 1 + 2 t + 3 t^3, y = -t^2, z = 0.5, yaw = 0.1 t over 2 s."""
    return Poly4D(
        2.0,
        Poly4D.Poly([1, 2, 0, 3, 0, 0, 0, 0]),
        Poly4D.Poly([0, 0, -1, 0, 0, 0, 0, 0]),
        Poly4D.Poly([0.5, 0, 0, 0, 0, 0, 0, 0]),
        Poly4D.Poly([0, 0.1, 0, 0, 0, 0, 0, 0]),
    )


def test_that_a_poly4d_piece_is_evaluated_with_its_derivatives_lowest_order_first():
    memory = bytes(8) + _poly4d_bytes([_cubic_piece()])
    (piece,) = decode_poly4d(memory, 8, 1)
    flown = start_trajectory([piece], 10.0, 1.0, False, False, False, np.zeros(4))
    pos, vel, acc = flown.evaluate(11.0)
    assert pos == pytest.approx([6.0, -1.0, 0.5, 0.1], abs=1e-6)
    assert vel == pytest.approx([11.0, -2.0, 0.0, 0.1], abs=1e-6)
    assert acc == pytest.approx([18.0, -2.0, 0.0, 0.0], abs=1e-6)


def test_that_a_time_scale_above_one_flies_the_same_path_slower():
    (piece,) = decode_poly4d(_poly4d_bytes([_cubic_piece()]), 0, 1)
    normal = start_trajectory([piece], 0.0, 1.0, False, False, False, np.zeros(4))
    slow = start_trajectory([piece], 0.0, 2.0, False, False, False, np.zeros(4))
    assert slow.duration_s == pytest.approx(4.0)
    p1, v1, a1 = normal.evaluate(0.7)
    p2, v2, a2 = slow.evaluate(1.4)
    assert p2 == pytest.approx(p1)
    assert v2 == pytest.approx(v1 / 2)
    assert a2 == pytest.approx(a1 / 4)


def test_that_a_reversed_trajectory_runs_from_its_end_to_its_start():
    pieces = decode_poly4d(_poly4d_bytes([_cubic_piece(), _cubic_piece()]), 0, 2)
    forward = start_trajectory(pieces, 0.0, 1.0, False, False, False, np.zeros(4))
    backward = start_trajectory(pieces, 0.0, 1.0, True, False, False, np.zeros(4))
    for t in (0.0, 0.3, 1.9, 2.5, 4.0):
        pf, vf, af = forward.evaluate(4.0 - t)
        pb, vb, ab = backward.evaluate(t)
        assert pb == pytest.approx(pf, abs=1e-6)
        assert vb == pytest.approx(-vf, abs=1e-6)
        assert ab == pytest.approx(af, abs=1e-6)


def test_that_a_relative_trajectory_starts_at_the_current_setpoint_and_the_end_is_held():
    (piece,) = decode_poly4d(_poly4d_bytes([_cubic_piece()]), 0, 1)
    setpoint = np.array([3.0, 4.0, 1.0, 0.5])
    flown = start_trajectory([piece], 5.0, 1.0, False, True, False, setpoint)
    assert flown.evaluate(5.0)[0] == pytest.approx([3.0, 4.0, 1.0, 0.0])
    end, vel, acc = flown.evaluate(9.0)
    assert end == pytest.approx([3.0 + 4 + 24, 4.0 - 4, 1.0, 0.2], abs=1e-5)
    assert not vel.any() and not acc.any()
    assert flown.finished(7.0) and not flown.finished(6.99)
    absolute = start_trajectory([piece], 5.0, 1.0, False, False, True, setpoint)
    assert absolute.evaluate(5.0)[0] == pytest.approx([1.0, 0.0, 0.5, 0.0]), (
        "relative yaw needs a relative position"
    )


def test_that_relative_yaw_turns_the_trajectory_about_the_origin_as_the_firmware_does():
    """traj_eval_transform: rotate about world z through the origin, then shift by the
    difference computed before the rotation: a trajectory that starts at (0, 0) starts at
    the setpoint and heads the new way; one that does not, does not start there."""
    line = Poly4D(
        1.0,
        Poly4D.Poly([0, 1, 0, 0, 0, 0, 0, 0]),
        Poly4D.Poly([0.0] * 8),
        Poly4D.Poly([1.0] + [0.0] * 7),
        Poly4D.Poly([0.0] * 8),
    )
    (piece,) = decode_poly4d(_poly4d_bytes([line]), 0, 1)
    setpoint = np.array([2.0, 3.0, 1.0, math.pi / 2])
    flown = start_trajectory([piece], 0.0, 1.0, False, True, True, setpoint)
    assert flown.evaluate(0.0)[0] == pytest.approx([2.0, 3.0, 1.0, math.pi / 2])
    end, _, _ = flown.evaluate(1.0)
    assert end[:2] == pytest.approx([2.0, 4.0]), "x along the trajectory became +y"
    offset_line = Poly4D(
        1.0,
        Poly4D.Poly([1, 1, 0, 0, 0, 0, 0, 0]),
        Poly4D.Poly([0.0] * 8),
        Poly4D.Poly([1.0] + [0.0] * 7),
        Poly4D.Poly([0.0] * 8),
    )
    (piece,) = decode_poly4d(_poly4d_bytes([offset_line]), 0, 1)
    flown = start_trajectory([piece], 0.0, 1.0, False, True, True, setpoint)
    assert flown.evaluate(0.0)[0][:2] == pytest.approx([1.0, 4.0]), (
        "shift (1, 3) from the unrotated start, added to the start (1, 0) turned to (0, 1)"
    )


def test_that_compressed_segments_are_bezier_curves_from_the_previous_end():
    start = CompressedStart(0.5, -0.5, 1.0, 0.0)
    line = CompressedSegment(2.0, [1.5], [], [], [])
    curve = CompressedSegment(1.0, [1.5, 2.5, 2.5], [-0.5, 0.5, 0.5], [], [])
    memory = bytes(start.pack()) + bytes(line.pack()) + bytes(curve.pack()) + bytes(3)
    pieces, n_bytes = decode_compressed(memory + bytes(64), 0)
    assert len(pieces) == 2 and n_bytes == len(memory), "a zero-duration segment ends it"
    flown = start_trajectory(pieces, 0.0, 1.0, False, False, False, np.zeros(4))
    assert flown.evaluate(0.0)[0] == pytest.approx([0.5, -0.5, 1.0, 0.0], abs=1e-3)
    mid, vel, _ = flown.evaluate(1.0)
    assert mid == pytest.approx([1.0, -0.5, 1.0, 0.0], abs=1e-3)
    assert vel[:3] == pytest.approx([0.5, 0.0, 0.0], abs=1e-3)
    # a cubic Bezier leaves its start along 3 (P1 - P0) / T and ends on its last point
    _, vel_start, _ = flown.evaluate(2.0 + 1e-9)
    assert vel_start[:2] == pytest.approx([0.0, 0.0], abs=1e-3)
    assert flown.evaluate(2.5)[0][:2] == pytest.approx([2.0, 0.0], abs=1e-3)
    assert flown.evaluate(3.0)[0] == pytest.approx([2.5, 0.5, 1.0, 0.0], abs=1e-3)


def test_that_a_compressed_yaw_is_decoded_as_the_firmware_does_ten_times_the_stored_value():
    """pptraj_compressed.c divides the stored i16 by STORED_ANGLE_SCALE (0.1) and takes it as
    radians; cflib stores 1/10 degree: 1 degree (10) becomes 100 rad on the drone."""
    start = CompressedStart(0.0, 0.0, 1.0, math.radians(1.0))
    memory = bytes(start.pack()) + bytes(CompressedSegment(1.0, [], [], [], []).pack())
    pieces, _ = decode_compressed(memory, 0)
    assert pieces[0].evaluate(0.0)[3] == pytest.approx(100.0)


def test_that_a_trajectory_beyond_the_memory_reads_zeros_and_says_so():
    memory = _poly4d_bytes([_cubic_piece()])
    assert overruns(memory, 0, 2 * POLY4D_PIECE_BYTES)
    assert not overruns(memory, 0, POLY4D_PIECE_BYTES)
    first, second = decode_poly4d(memory, 0, 2)
    assert second.duration_s == 0.0 and not second.coeffs.any()
    assert first.evaluate(2.0) == pytest.approx([29.0, -4.0, 0.5, 0.2], abs=1e-5)
    pieces, n_bytes = decode_compressed(b"", 100)
    assert n_bytes == 8 + 3 and pieces[0].evaluate(0.0) == pytest.approx(np.zeros(4))
