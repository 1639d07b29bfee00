"""Where UAVs that are down, or coming down, lie: and a landing spot clear of them.

A UAV lying on the floor is an obstacle to one landing on top of it (a Table III rehearsal had
cf2 land on cf1, by ground truth). Where it lies is known well enough for a landed or blind one
(one point). A *lost* one is still moving: its firmware holds its last setpoint for 0.5 s, then
levels out and coasts, and cuts the motors at 2 s (a swarm10 rehearsal had cf6 coast 0.3 m under
cf7, then fall through it as cf7 landed). Its footprint is the segment its last measured
velocity sweeps until it is down: :data:`LOST_COAST_S`.

Pure functions of (x, y) points in metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

LOST_COAST_S = 2.5
"""How long a lost UAV keeps moving: 2 s until its watchdog cuts the motors, then its fall."""


@dataclass(frozen=True)
class Footprint:
    """The floor a downed UAV covers: the segment from ``a_m`` to ``b_m`` (a point when
    equal), widened by the landing clearance."""

    uav_id: str
    a_m: tuple[float, float]
    b_m: tuple[float, float]

    @classmethod
    def point(cls, uav_id: str, xy_m: Sequence[float]) -> Footprint:
        xy = (float(xy_m[0]), float(xy_m[1]))
        return cls(uav_id, xy, xy)

    @classmethod
    def coasting(cls, uav_id: str, xy_m: Sequence[float], velocity_mps: Sequence[float],
                 coast_s: float = LOST_COAST_S) -> Footprint:
        """From its last pose along its last velocity for ``coast_s`` (a lost UAV)."""
        vx, vy = (float(v) if math.isfinite(v) else 0.0 for v in velocity_mps[:2])
        x, y = float(xy_m[0]), float(xy_m[1])
        return cls(uav_id, (x, y), (x + vx * coast_s, y + vy * coast_s))

    def nearest_m(self, xy_m: np.ndarray) -> np.ndarray:
        """The point of the footprint nearest ``xy_m``."""
        a, b = np.array(self.a_m), np.array(self.b_m)
        ab = b - a
        length_sq = float(ab @ ab)
        t = 0.0 if length_sq == 0.0 else min(1.0, max(0.0, float((xy_m - a) @ ab) / length_sq))
        return a + t * ab


Spot = tuple[tuple[float, float], str]
"""A landing spot (x, y) and the UAV it keeps clear of."""


def clear_spot(here_m: Sequence[float], footprints: Sequence[Footprint], clearance_m: float,
               low_m: Sequence[float], high_m: Sequence[float]) -> Spot | None:
    """A spot at least ``clearance_m`` from every footprint, found by pushing ``here_m`` away
    from the nearest blocking one (a few rounds), kept inside [``low_m``, ``high_m``]; and the
    first UAV it cleared. None when ``here_m`` is clear already."""
    spot = np.array(here_m[:2], dtype=float)
    cleared = None
    for _ in range(6):
        blocking = [(f, f.nearest_m(spot)) for f in footprints
                    if math.dist(spot, f.nearest_m(spot)) < clearance_m]
        if not blocking:
            break
        footprint, nearest = min(blocking, key=lambda item: math.dist(spot, item[1]))
        away = spot - nearest
        norm = float(np.hypot(*away))
        if norm < 1e-6:  # right on it: away from the segment's direction, or along +x
            ab = np.subtract(footprint.b_m, footprint.a_m)
            away = np.array([-ab[1], ab[0]]) if np.hypot(*ab) > 1e-6 else np.array([1.0, 0.0])
            norm = float(np.hypot(*away))
        spot = np.clip(nearest + away / norm * clearance_m * 1.01, low_m[:2], high_m[:2])
        cleared = cleared or footprint.uav_id
    if cleared is None:
        return None
    return (float(spot[0]), float(spot[1])), cleared
