"""Catmull-Rom smoothing of an RRT path (the paper's eq. 3), with a clearance guarantee.

:func:`smooth_path` turns a raw RRT path into the path a UAV follows:

1. **Shortcutting** (optional, on by default): from each kept node, jump to the farthest later
   node that is in line of sight (exact segment test with the clearance margin); the same
   backwards from the goal; keep the shorter polygon.
2. **Catmull-Rom** (eq. 3) through the remaining control points, re-spaced evenly along the
   shortcut polygon (``control_spacing_m``, by default ten RRT steps; graded next to short
   edges), because the uniform parametrisation of eq. 3 forms loops and cusps when
   neighbouring chords differ much in length (the paper's raw RRT path has equal chords). The
   end points are duplicated (``P_-1 = P_0``, ``P_K = P_K-1``) so the curve starts at the start and
   ends at the goal. Each piece is evaluated densely (at least ``samples_per_segment`` points,
   and at least four per ``spacing_m``).
3. **Arc-length resampling** at ``spacing_m`` (the last interval may be shorter).
4. **Clearance repair.** A spline interpolates its control points but can cut a corner into an
   obstacle's clearance ring. Every segment of the *resampled* polyline (what the UAV will
   actually follow) is checked with the exact segment test. Where one fails, the midpoints of the
   control-polygon edges around the offending spline piece are inserted as extra control points
   (the spline then hugs the collision-free polygon more closely) and the path is rebuilt, for up
   to ``repair_rounds`` rounds. Pieces that still fail fall back to the straight control-polygon
   edge, whose end points are then kept in the resampled path, so the polyline there lies on
   the collision-free polygon. Every round either succeeds or straightens at least one more
   piece, so the repair always ends, at worst with the (collision-free) shortcut polygon.

The guarantee: every segment of the returned polyline lies in the zone and keeps
``min(clearance_m, clearance of the raw path)`` from every obstacle surface; the first point is
exactly the raw path's start and the last exactly its goal.
"""

from __future__ import annotations

import numpy as np

from rrtapf_flight.params.planning import SmoothingParams
from rrtapf_flight.planning.world import World2D

AUTO_CONTROL_STEPS = 10.0
"""Default control-point spacing, in raw-path edges (RRT steps); see SmoothingParams."""


def catmull_rom_point(
    p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, t: float | np.ndarray
) -> np.ndarray:
    """Eq. 3: the uniform Catmull-Rom point between ``p1`` (t=0) and ``p2`` (t=1).

    ``P(t) = 0.5 [2 P_i + (-P_i-1 + P_i+1) t + (2 P_i-1 - 5 P_i + 4 P_i+1 - P_i+2) t^2
    + (-P_i-1 + 3 P_i - 3 P_i+1 + P_i+2) t^3]`` with ``p0..p3 = P_i-1..P_i+2``. A scalar ``t``
    gives one point (2,); an array of T values gives (T, 2), for one set of control points
    (each (2,)) or for T sets at once (each (T, 2), one parameter per row).
    """
    p0, p1, p2, p3 = (np.asarray(p, dtype=float) for p in (p0, p1, p2, p3))
    tt = np.asarray(t, dtype=float)
    scalar = tt.ndim == 0
    tt = tt.reshape(-1, 1)
    point = 0.5 * (
        2.0 * p1
        + (-p0 + p2) * tt
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * tt**2
        + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * tt**3
    )
    return point[0] if scalar else point


def path_length(path_m: np.ndarray) -> float:
    """Length of a polyline (sum of its segment lengths)."""
    p = np.asarray(path_m, dtype=float).reshape(-1, 2)
    if p.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def shortcut_path(path_m: np.ndarray, world: World2D, margin_m: float) -> np.ndarray:
    """Greedy line-of-sight shortcutting, both ways; the shorter result wins.

    Forwards: from each kept node, the farthest visible later node; backwards: from each kept
    node, the earliest visible earlier node. (Forwards alone tends to keep a node just before
    the goal, a hook at the end; backwards alone one just after the start.) A node's neighbour
    on the raw path is kept when nothing farther is visible, so the result is never longer
    than the raw path.
    """
    path = np.asarray(path_m, dtype=float).reshape(-1, 2)
    if path.shape[0] <= 2:
        return path.copy()
    forwards = _greedy_shortcut(path, world, margin_m)
    backwards = _greedy_shortcut(path[::-1], world, margin_m)[::-1]
    return forwards if path_length(forwards) <= path_length(backwards) else backwards.copy()


def _greedy_shortcut(path: np.ndarray, world: World2D, margin_m: float) -> np.ndarray:
    keep = [0]
    i = 0
    last = path.shape[0] - 1
    while i < last:
        later = path[i + 1 :]
        free = world.segments_are_free(np.broadcast_to(path[i], later.shape), later, margin_m)
        visible = np.flatnonzero(free)
        i = i + 1 + int(visible[-1]) if visible.size else i + 1
        keep.append(i)
    return path[keep].copy()


def smooth_path(
    path_m: np.ndarray,
    world: World2D,
    params: SmoothingParams,
    clearance_m: float,
) -> np.ndarray:
    """(P, 2) smoothed, arc-length resampled path that keeps the raw path's clearance.

    See the module docstring for the steps and the guarantee.
    """
    raw = _dedupe(np.asarray(path_m, dtype=float).reshape(-1, 2))
    if raw.shape[0] == 0:
        return raw.copy()
    start = raw[0].copy()
    goal = raw[-1].copy()
    if raw.shape[0] == 1:
        return np.vstack([start, goal])
    spacing = float(params.spacing_m)
    if not spacing > 0.0:
        raise ValueError(f"smoothing spacing must be positive, got {spacing}")
    margin = min(float(clearance_m), world.path_clearance(raw))
    ctrl = _dedupe(shortcut_path(raw, world, margin)) if params.shortcut else raw
    control = float(params.control_spacing_m)
    if not control > 0.0:
        control = AUTO_CONTROL_STEPS * float(np.median(np.hypot(*np.diff(raw, axis=0).T)))
    ctrl = _even_out(ctrl, control)
    straight = np.zeros(ctrl.shape[0] - 1, dtype=bool)
    max_rounds = int(params.repair_rounds) + straight.shape[0] + 1
    for round_index in range(max_rounds + 1):
        out, pieces_lo, pieces_hi = _build(ctrl, straight, params, spacing)
        out[0] = start
        out[-1] = goal
        bad = ~world.segments_are_free(out[:-1], out[1:], margin)
        if not bad.any():
            return out
        bad_pieces = sorted(
            {p for k in np.flatnonzero(bad) for p in range(pieces_lo[k], pieces_hi[k] + 1)}
        )
        if round_index < params.repair_rounds:
            ctrl, straight = _insert_midpoints(ctrl, straight, bad_pieces)
        elif np.all(straight[bad_pieces]):
            break  # the raw polygon itself is not free (cannot happen for an RRT path)
        else:
            straight[bad_pieces] = True
    out, _, _ = _build(ctrl, np.ones_like(straight), params, spacing)
    out[0] = start
    out[-1] = goal
    return out


def _dedupe(points: np.ndarray) -> np.ndarray:
    """Drop consecutive duplicate points (zero-length segments)."""
    if points.shape[0] < 2:
        return points
    keep = np.ones(points.shape[0], dtype=bool)
    keep[1:] = np.any(np.diff(points, axis=0) != 0.0, axis=1)
    return points[keep]


def _even_out(ctrl: np.ndarray, spacing: float) -> np.ndarray:
    """Split the polygon's edges so that control points lie about ``spacing`` apart.

    Next to an edge shorter than ``spacing`` the parts grow geometrically (doubling) from that
    edge's length, so neighbouring chords never differ by much more than a factor of two:
    uniform Catmull-Rom through very uneven chords forms loops and cusps. The points stay on
    the (collision-free) polygon.
    """
    lengths = np.hypot(*np.diff(ctrl, axis=0).T)
    count = lengths.shape[0]
    points = [ctrl[:1]]
    for e in range(count):
        a, b, length = ctrl[e], ctrl[e + 1], float(lengths[e])
        h_a = min(spacing, float(lengths[e - 1])) if e > 0 else spacing
        h_b = min(spacing, float(lengths[e + 1])) if e + 1 < count else spacing
        t = _graded(length, h_a, h_b, spacing)
        points.append(a + t[:, None] * (b - a))
    out = np.vstack(points)
    out[-1] = ctrl[-1]
    return out


def _graded(length: float, h_a: float, h_b: float, spacing: float) -> np.ndarray:
    """Break points (as fractions in (0, 1], ending with 1) along one edge; see _even_out."""
    target = min(spacing, length)
    left: list[float] = []
    right: list[float] = []
    pos_a, step_a = 0.0, h_a
    pos_b, step_b = length, h_b
    while step_a < target and pos_a + step_a < pos_b - step_a:
        pos_a += step_a
        left.append(pos_a)
        step_a *= 2.0
    while step_b < target and pos_b - step_b > pos_a + step_b:
        pos_b -= step_b
        right.append(pos_b)
        step_b *= 2.0
    parts = max(1, round((pos_b - pos_a) / target))
    middle = pos_a + (pos_b - pos_a) * np.arange(1, parts) / parts
    breaks = np.concatenate([left, middle, right[::-1], [length]])
    return breaks / length


def _insert_midpoints(
    ctrl: np.ndarray, straight: np.ndarray, bad_pieces: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Split the control-polygon edges around each bad piece (eq. 3 uses P_i-1 .. P_i+2)."""
    split = np.zeros(ctrl.shape[0] - 1, dtype=bool)
    for p in bad_pieces:
        split[max(p - 1, 0) : min(p + 2, split.shape[0])] = True
    points = [ctrl[0]]
    flags: list[bool] = []
    for j in range(ctrl.shape[0] - 1):
        if split[j]:
            points.append(0.5 * (ctrl[j] + ctrl[j + 1]))
            flags.append(bool(straight[j]))
        points.append(ctrl[j + 1])
        flags.append(bool(straight[j]))
    return np.array(points), np.array(flags, dtype=bool)


def _build(
    ctrl: np.ndarray, straight: np.ndarray, params: SmoothingParams, spacing: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense curve through ``ctrl``, resampled by arc length.

    Returns the resampled points and, for each of its segments, the first and last spline piece
    the segment lies on.
    """
    k = ctrl.shape[0]
    padded = np.vstack([ctrl[:1], ctrl, ctrl[-1:]])  # duplicated end points
    chords = np.hypot(*np.diff(ctrl, axis=0).T)
    counts = np.maximum(
        np.ceil(4.0 * chords / spacing).astype(int), max(int(params.samples_per_segment), 1)
    )
    piece = np.repeat(np.arange(k - 1), counts)
    offsets = np.repeat(np.cumsum(counts) - counts, counts)
    t = (np.arange(piece.shape[0]) - offsets) / np.repeat(counts, counts)
    p0, p1, p2, p3 = padded[piece], padded[piece + 1], padded[piece + 2], padded[piece + 3]
    curve = catmull_rom_point(p0, p1, p2, p3, t)  # eq. 3, every piece at once
    line = p1 + t[:, None] * (p2 - p1)
    dense = np.vstack([np.where(straight[piece][:, None], line, curve), ctrl[-1:]])
    piece = np.concatenate([piece, [k - 2]])
    seg = np.hypot(*np.diff(dense, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    targets = np.arange(0.0, total, spacing) if total > 0.0 else np.zeros(1)
    # Keep the end points of straightened pieces, so no resampled chord cuts their corners.
    starts = np.flatnonzero(np.diff(piece, prepend=-1) != 0)  # first dense index of each piece
    knot_index = np.concatenate([starts, [dense.shape[0] - 1]])
    keep_knot = np.zeros(k, dtype=bool)
    keep_knot[:-1] |= straight
    keep_knot[1:] |= straight
    knots = arc[knot_index[keep_knot]]
    if knots.size:
        near = np.min(np.abs(targets[:, None] - knots[None, :]), axis=1) < 1e-9 * max(total, 1.0)
        targets = np.sort(np.concatenate([targets[~near], knots]))
    targets = np.concatenate([targets[targets < total], [total]]) if total > 0.0 else targets
    out = np.column_stack(
        [np.interp(targets, arc, dense[:, 0]), np.interp(targets, arc, dense[:, 1])]
    )
    # Knot points exactly (interp is exact at a node, but be explicit).
    for idx in knot_index[keep_knot]:
        out[np.searchsorted(targets, arc[idx])] = dense[idx]
    lo = piece[np.clip(np.searchsorted(arc, targets[:-1], side="right") - 1, 0, piece.size - 1)]
    hi = piece[np.clip(np.searchsorted(arc, targets[1:], side="left") - 1, 0, piece.size - 1)]
    hi = np.maximum(hi, lo)
    return out, lo, hi
