"""Uploaded trajectories of the high-level commander: the firmware's piecewise polynomials.

Two encodings live in the trajectory memory (firmware ``pptraj.h``, ``pptraj_compressed.c``;
cflib ``mem/trajectory_memory.py``):

- *poly4d*: pieces of 33 little-endian f32, the coefficients of x, y, z and yaw (8 each, degree 7,
  lowest order first, in the piece's local time) and the duration in seconds (132 bytes);
- *compressed*: a start point (x, y, z in mm, yaw, four i16), then segments
  ``[types u8, duration u16 ms, i16 control points...]``: per axis (2 bits each, x in the lowest)
  0 holds the axis, 1, 3 or 7 points are the remaining control points of a Bezier curve of
  degree 1, 3 or 7 that starts where the previous segment ended.  The first segment of duration
  0 ends the trajectory (the firmware ignores the defined piece count).  Yaw: cflib stores
  1/10 degree; the firmware divides by ``STORED_ANGLE_SCALE`` (0.1) and takes the result as
  radians, so a stored yaw of 90 degrees (900) is 9000 rad.  Simulated as the firmware does it.

Both decode to :class:`Piece` in the power basis; :class:`FlownTrajectory` evaluates them as the
firmware's planner does: the start shifted to the current setpoint when relative, pieces
stretched in time by ``time_scale`` (> 1 is slower), evaluated backwards when reversed, and the
last point held at rest after the end.  The firmware checks neither offset nor piece count
against the memory; bytes beyond it read here as zeros (on a drone: whatever RAM follows).
Pure: time is passed in.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

import numpy as np

POLY4D_PIECE_BYTES = 33 * 4
COMPRESSED_START_BYTES = 8
AXES = 4
"""x, y, z, yaw."""


STORED_ANGLE_SCALE = 0.1
MAX_COMPRESSED_PIECES = 4096 // 3


def _padded(memory: bytes, start: int, length: int) -> bytes:
    """``length`` bytes from ``start``; outside the memory, zeros."""
    inside = memory[max(start, 0) : max(start + length, 0)]
    before = bytes(max(0, min(-start, length)))
    return before + inside + bytes(length - len(before) - len(inside))


def overruns(memory: bytes, offset: int, n_bytes: int) -> bool:
    return offset < 0 or offset + n_bytes > len(memory)


@dataclass(frozen=True)
class Piece:
    """One polynomial piece: ``coeffs[axis, k]`` multiplies ``tau**k`` (tau in seconds)."""

    duration_s: float
    coeffs: np.ndarray

    def evaluate(self, tau_s: float, order: int = 0) -> np.ndarray:
        """The ``order``-th time derivative of (x, y, z, yaw) at local time ``tau_s``."""
        c = self.coeffs
        for _ in range(order):
            c = c[:, 1:] * np.arange(1, c.shape[1])
        out = np.zeros(AXES)
        for k in range(c.shape[1] - 1, -1, -1):
            out = out * tau_s + c[:, k]
        return out


def decode_poly4d(memory: bytes, offset: int, n_pieces: int) -> list[Piece]:
    """Pieces of a poly4d trajectory at ``offset`` of the trajectory memory.  With no pieces
    the firmware's planner holds ``pieces[-1]``, the 132 bytes before ``offset``."""
    first = 0 if n_pieces > 0 else -1
    pieces = []
    for k in range(first, max(n_pieces, 0)):
        raw = _padded(memory, offset + k * POLY4D_PIECE_BYTES, POLY4D_PIECE_BYTES)
        values = struct.unpack("<33f", raw)
        # NaN or infinite coefficients (garbage memory) read as 0: the firmware would fly them
        coeffs = np.nan_to_num(
            np.array(values[:32], float).reshape(AXES, 8), nan=0.0, posinf=0.0, neginf=0.0
        )
        duration_s = float(values[32]) if math.isfinite(values[32]) else 0.0
        pieces.append(Piece(duration_s if n_pieces > 0 else 0.0, coeffs))
    return pieces


def _bezier_to_power(points: np.ndarray, duration_s: float) -> np.ndarray:
    """Power-basis coefficients in tau (seconds) of the Bezier curve with these control points."""
    n = len(points) - 1
    coeffs = np.zeros(8)
    for j in range(n + 1):
        # coefficient of u**j in sum_i B(n,i) u^i (1-u)^(n-i) P_i
        total = 0.0
        for i in range(j + 1):
            total += ((-1) ** (j - i) * math.comb(n, j) * math.comb(j, i)) * points[i]
        coeffs[j] = total / max(duration_s, 1e-9) ** j
    return coeffs


COMPRESSED_POINTS = {0: 0, 1: 1, 2: 3, 3: 7}
"""Type bits of one axis -> number of control points that follow."""


def _compressed_value(raw: int, axis: int) -> float:
    return raw / STORED_ANGLE_SCALE if axis == 3 else raw / 1000.0


def decode_compressed(memory: bytes, offset: int) -> tuple[list[Piece], int]:
    """Pieces of a compressed trajectory at ``offset`` (start point, then segments up to the
    first of duration 0), and the bytes it spans (to see whether it overruns the memory)."""
    start = struct.unpack("<4h", _padded(memory, offset, COMPRESSED_START_BYTES))
    last = np.array([_compressed_value(v, axis) for axis, v in enumerate(start)])
    cursor = offset + COMPRESSED_START_BYTES
    pieces = []
    for _ in range(MAX_COMPRESSED_PIECES):
        types, duration_ms = struct.unpack("<BH", _padded(memory, cursor, 3))
        cursor += 3
        if duration_ms == 0:
            break
        duration_s = duration_ms / 1000.0
        coeffs = np.zeros((AXES, 8))
        end = last.copy()
        for axis in range(AXES):
            count = COMPRESSED_POINTS[(types >> (2 * axis)) & 0x3]
            raw = struct.unpack(f"<{count}h", _padded(memory, cursor, 2 * count))
            cursor += 2 * count
            points = np.array([last[axis], *(_compressed_value(v, axis) for v in raw)])
            coeffs[axis] = _bezier_to_power(points, duration_s)
            end[axis] = points[-1]
        pieces.append(Piece(duration_s, coeffs))
        last = end
    if not pieces:
        coeffs = np.zeros((AXES, 8))
        coeffs[:, 0] = last
        pieces.append(Piece(0.0, coeffs))
    return pieces, cursor - offset


@dataclass(frozen=True)
class FlownTrajectory:
    """A trajectory being flown from ``t0_s``: the planner's segment interface
    (``evaluate``, ``finished``) over uploaded pieces (planner.c ``plan_start_trajectory``,
    pptraj.c ``piecewise_eval``, ``piecewise_eval_reversed`` and ``traj_eval_transform``)."""

    t0_s: float
    pieces: tuple[Piece, ...]
    time_scale: float = 1.0
    reversed: bool = False
    shift_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Added to x, y, z (after the yaw rotation): a relative start."""
    yaw_shift_rad: float = 0.0
    """Relative yaw: the trajectory is turned about the world z axis *through the origin* by
    this angle and its yaw offset by it, as ``traj_eval_transform`` does."""

    @property
    def duration_s(self) -> float:
        return sum(p.duration_s for p in self.pieces) * self.time_scale

    def _local(self, t_s: float) -> tuple[Piece, float] | None:
        """The piece and its local (unscaled) time at ``t_s``; None after the end."""
        t = t_s - self.t0_s
        order = reversed(self.pieces) if self.reversed else self.pieces
        for piece in order:
            span = piece.duration_s * self.time_scale
            if t <= span:
                tau = max(t, 0.0) / self.time_scale
                return piece, (piece.duration_s - tau) if self.reversed else tau
            t -= span
        return None

    def _transform(
        self, pos: np.ndarray, vel: np.ndarray, acc: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a = self.yaw_shift_rad
        if a != 0.0:
            c, s = math.cos(a), math.sin(a)
            for v in (pos, vel, acc):
                v[0], v[1] = c * v[0] - s * v[1], s * v[0] + c * v[1]
            pos[3] += a
        pos[:3] += self.shift_m
        return pos, vel, acc

    def evaluate(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration of (x, y, z, yaw) at ``t_s``."""
        found = self._local(t_s)
        if found is None:
            end_piece = self.pieces[0] if self.reversed else self.pieces[-1]
            tau = 0.0 if self.reversed else end_piece.duration_s
            return self._transform(end_piece.evaluate(tau), np.zeros(AXES), np.zeros(AXES))
        piece, tau = found
        sign = -1.0 if self.reversed else 1.0
        return self._transform(
            piece.evaluate(tau),
            sign * piece.evaluate(tau, 1) / self.time_scale,
            piece.evaluate(tau, 2) / self.time_scale**2,
        )

    def finished(self, t_s: float) -> bool:
        return t_s - self.t0_s >= self.duration_s

    def start_point(self) -> np.ndarray:
        """(x, y, z, yaw) where the untransformed trajectory begins (its end when reversed)."""
        piece = self.pieces[-1] if self.reversed else self.pieces[0]
        return piece.evaluate(piece.duration_s if self.reversed else 0.0)


def start_trajectory(
    pieces: list[Piece],
    now_s: float,
    time_scale: float,
    reversed_: bool,
    relative_position: bool,
    relative_yaw: bool,
    current_setpoint: np.ndarray,
) -> FlownTrajectory:
    """The trajectory as ``plan_start_trajectory`` flies it from ``now_s``.  Relative: shifted
    by the current setpoint minus the trajectory's start point; with relative yaw too (forward
    only), also turned by the shortest angle from the start yaw to the current yaw, about the
    origin, so it starts at the setpoint only if it starts at (0, 0) or needs no turn."""
    unshifted = FlownTrajectory(now_s, tuple(pieces), time_scale, reversed_)
    if not relative_position:
        return unshifted
    start = unshifted.start_point()
    shift = np.asarray(current_setpoint[:3], float) - start[:3]
    yaw_shift = 0.0
    if relative_yaw and not reversed_:
        yaw_shift = math.remainder(float(current_setpoint[3]) - start[3], 2 * math.pi)
    return FlownTrajectory(now_s, tuple(pieces), time_scale, reversed_, shift, yaw_shift)
