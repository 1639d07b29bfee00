"""How a tracked obstacle moves in ``fly --sim``: a script, a pure function of time.

Real tracked obstacles move as the person or cart carrying them does; the flight stack only
ever sees their measured poses. In the simulator the same obstacles are carried by a script so
that a test (and a rehearsal) meets the same motion every time:

- ``bounce``: constant velocity, reflected off the walls of a box (the obstacle's surface
  bounces, so its centre stays ``radius`` inside the box), as the paper's moving obstacles do.
- ``waypoints``: along the polyline from the obstacle's centre through its waypoints at a
  constant speed; then back along it (``repeat: reverse``, back and forth across a path),
  straight back to the centre and round again (``loop``), or stop at the last one (``once``).

:func:`motion_state` gives the position and velocity at a time since the motion started; the
script's time starts when the navigation does (the simulator holds every obstacle where the
mission puts it until then).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

REPEATS = ("reverse", "loop", "once")


@dataclass(frozen=True)
class ObstacleMotion:
    """One script (flat fields, so that the flight log's schema can describe it): a
    ``bounce`` uses ``velocity_mps`` and ``bounds_m``; ``waypoints`` the points, ``speed_mps``
    and ``repeat``. Build one with :func:`bounce` or :func:`waypoints`."""

    kind: Literal["bounce", "waypoints"]
    velocity_mps: tuple[float, float] = (0.0, 0.0)
    bounds_m: tuple[float, ...] = ()
    """x_min, x_max, y_min, y_max the obstacle's surface bounces off."""
    waypoints_x_m: tuple[float, ...] = ()
    waypoints_y_m: tuple[float, ...] = ()
    """The waypoints, visited in order after the obstacle's centre."""
    speed_mps: float = 0.0
    repeat: Literal["reverse", "loop", "once"] = "reverse"
    """One of :data:`REPEATS`."""

    @property
    def points_m(self) -> list[tuple[float, float]]:
        return list(zip(self.waypoints_x_m, self.waypoints_y_m, strict=True))


def bounce(
    velocity_mps: tuple[float, float], bounds_m: tuple[float, float, float, float]
) -> ObstacleMotion:
    return ObstacleMotion("bounce", velocity_mps=tuple(velocity_mps), bounds_m=tuple(bounds_m))


def waypoints(
    points_m: list[tuple[float, float]], speed_mps: float, repeat: str = "reverse"
) -> ObstacleMotion:
    return ObstacleMotion(
        "waypoints",
        waypoints_x_m=tuple(p[0] for p in points_m),
        waypoints_y_m=tuple(p[1] for p in points_m),
        speed_mps=speed_mps,
        repeat=repeat,
    )  # type: ignore[arg-type]


STILL = ObstacleMotion("waypoints")
"""The script of a tracked obstacle without a motion: it stays where it is."""


def motion_state(
    motion: ObstacleMotion, center_m: tuple[float, float], radius_m: float, t_s: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """((x, y), (vx, vy)) of an obstacle that starts at ``center_m`` at ``t_s`` = 0."""
    t_s = max(0.0, t_s)
    if motion.kind == "bounce":
        x_min, x_max, y_min, y_max = motion.bounds_m
        x, vx = _fold(center_m[0], motion.velocity_mps[0], t_s, x_min + radius_m, x_max - radius_m)
        y, vy = _fold(center_m[1], motion.velocity_mps[1], t_s, y_min + radius_m, y_max - radius_m)
        return (x, y), (vx, vy)
    return _along(motion, center_m, t_s)


def _fold(
    start: float, velocity: float, t_s: float, low: float, high: float
) -> tuple[float, float]:
    """Position and velocity on one axis of a point bouncing between ``low`` and ``high``."""
    width = high - low
    if width <= 0.0 or velocity == 0.0:
        return start, 0.0
    travelled = (min(max(start, low), high) - low + velocity * t_s) % (2.0 * width)
    if travelled <= width:
        return low + travelled, velocity
    return low + 2.0 * width - travelled, -velocity


def _along(
    motion: ObstacleMotion, center_m: tuple[float, float], t_s: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    points = [tuple(center_m), *motion.points_m]
    if motion.repeat == "loop":
        points.append(tuple(center_m))
    lengths = [math.dist(a, b) for a, b in zip(points, points[1:], strict=False)]
    total = sum(lengths)
    if total <= 0.0 or motion.speed_mps <= 0.0:
        return (float(center_m[0]), float(center_m[1])), (0.0, 0.0)
    s = motion.speed_mps * t_s
    sign = 1.0
    if motion.repeat == "once":
        if s >= total:
            return (float(points[-1][0]), float(points[-1][1])), (0.0, 0.0)
    elif motion.repeat == "loop":
        s %= total
    else:  # reverse: out and back
        s %= 2.0 * total
        if s > total:
            s, sign = 2.0 * total - s, -1.0
    for (a, b), length in zip(zip(points, points[1:], strict=False), lengths, strict=True):
        if s <= length and length > 0.0:
            f = s / length
            ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
            speed = sign * motion.speed_mps
            return ((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])), (speed * ux, speed * uy))
        s -= length
    end = points[-1]
    return (float(end[0]), float(end[1])), (0.0, 0.0)
