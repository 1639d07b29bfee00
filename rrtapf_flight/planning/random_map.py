"""Random circular obstacles for the paper's Table I scenarios and for planner benchmarks.

Section III-A places the obstacles at random, off the robots' start positions and out of the
goal's safe zone, without overlaps. :func:`random_obstacles` does exactly that by rejection
sampling, drawing from the generator it is given (so a seed fixes the layout).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rrtapf_flight.errors import PlanningError

_ATTEMPTS_PER_OBSTACLE = 2000


def random_obstacles(
    rng: np.random.Generator,
    count: int,
    world_bounds: Any,
    radius_range_m: tuple[float, float],
    keep_out: Sequence[Any] = (),
    min_gap_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` non-overlapping circles lying wholly inside ``world_bounds``.

    * ``world_bounds``: ``(x_min, x_max, y_min, y_max)`` in metres, or any object with
      ``x_min_m``, ``x_max_m``, ``y_min_m``, ``y_max_m`` (a mission ``Box``, a ``World2D``).
    * ``radius_range_m``: each radius is drawn uniformly from ``[lo, hi]``.
    * ``keep_out``: circles ``(center (2,), radius)`` and boxes (objects with ``x_min_m`` ...
      ``y_max_m``) that no obstacle may come closer to than ``min_gap_m``.
    * ``min_gap_m``: the smallest free distance between any two surfaces (obstacle-obstacle
      and obstacle-keep-out).

    Per obstacle: draw a radius, then a centre uniformly where the circle fits in the bounds,
    and redraw the centre until it is clear of everything placed so far. Returns ``(centers
    (M, 2), radii (M,))`` with ``M == count``; raises :class:`PlanningError` if an obstacle
    cannot be placed after many attempts (the layout is too crowded).
    """
    x_min, x_max, y_min, y_max = _bounds(world_bounds)
    lo, hi = float(radius_range_m[0]), float(radius_range_m[1])
    if not 0.0 < lo <= hi:
        raise ValueError(f"radius range must satisfy 0 < lo <= hi, got {radius_range_m}")
    circles: list[tuple[float, float, float]] = []
    boxes: list[tuple[float, float, float, float]] = []
    for item in keep_out:
        if _is_box(item):
            boxes.append(_bounds(item))
        else:
            center, radius = item
            c = np.asarray(center, dtype=float).reshape(-1)
            circles.append((float(c[0]), float(c[1]), float(radius)))
    centers = np.zeros((count, 2))
    radii = np.zeros(count)
    placed: list[tuple[float, float, float]] = []
    for k in range(count):
        r = float(rng.uniform(lo, hi))
        if x_max - x_min < 2 * r or y_max - y_min < 2 * r:
            raise PlanningError(f"an obstacle of radius {r:g} m does not fit in the zone")
        for _ in range(_ATTEMPTS_PER_OBSTACLE):
            cx = float(rng.uniform(x_min + r, x_max - r))
            cy = float(rng.uniform(y_min + r, y_max - r))
            if _clear(cx, cy, r, placed, circles, boxes, min_gap_m):
                break
        else:
            raise PlanningError(
                f"could not place obstacle {k + 1} of {count} without overlaps "
                f"after {_ATTEMPTS_PER_OBSTACLE} attempts (too crowded)"
            )
        placed.append((cx, cy, r))
        centers[k] = (cx, cy)
        radii[k] = r
    return centers, radii


def _is_box(item: Any) -> bool:
    return all(hasattr(item, name) for name in ("x_min_m", "x_max_m", "y_min_m", "y_max_m"))


def _bounds(obj: Any) -> tuple[float, float, float, float]:
    if _is_box(obj):
        return float(obj.x_min_m), float(obj.x_max_m), float(obj.y_min_m), float(obj.y_max_m)
    x_min, x_max, y_min, y_max = (float(v) for v in obj)
    return x_min, x_max, y_min, y_max


def _clear(
    cx: float,
    cy: float,
    r: float,
    placed: list[tuple[float, float, float]],
    circles: list[tuple[float, float, float]],
    boxes: list[tuple[float, float, float, float]],
    gap: float,
) -> bool:
    for ox, oy, orad in placed:
        if (cx - ox) ** 2 + (cy - oy) ** 2 < (r + orad + gap) ** 2:
            return False
    for ox, oy, orad in circles:
        if (cx - ox) ** 2 + (cy - oy) ** 2 < (r + orad + gap) ** 2:
            return False
    for bx0, bx1, by0, by1 in boxes:
        dx = max(bx0 - cx, 0.0, cx - bx1)
        dy = max(by0 - cy, 0.0, cy - by1)
        if dx * dx + dy * dy < (r + gap) ** 2:
            return False
    return True


def random_scenario(
    mission: Any, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One draw of a mission's ``random_layout`` (Section III-A): robot starts and obstacles.

    Robots start uniformly in the square ``start_zone_m`` on both axes, at least twice the
    planner clearance apart; then ``random_obstacles`` places the obstacles inside the zone,
    out of the safe zone and at least the planner clearance away from every start (so every
    start is a valid RRT start). Returns ``(starts (N, 2), centers (M, 2), radii (M,))``.
    """
    layout = mission.random_layout
    if layout is None:
        raise PlanningError(f"mission {mission.name} has no random_layout")
    clearance = float(mission.planner.clearance_m)
    lo, hi = (float(v) for v in layout.start_zone_m)
    starts = np.zeros((int(layout.robots), 2))
    for k in range(starts.shape[0]):
        for _ in range(_ATTEMPTS_PER_OBSTACLE):
            p = rng.uniform(lo, hi, 2)
            if k == 0 or np.min(np.hypot(*(starts[:k] - p).T)) >= 2.0 * clearance:
                break
        else:
            raise PlanningError(f"could not place {starts.shape[0]} robots in the start zone")
        starts[k] = p
    keep_out: list[Any] = [mission.safe_zone] + [(s, clearance) for s in starts]
    centers, radii = random_obstacles(
        rng, int(layout.obstacles), mission.zone, layout.obstacle_radius_m, keep_out, 0.0
    )
    return starts, centers, radii
