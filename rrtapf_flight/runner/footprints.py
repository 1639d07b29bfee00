"""Where UAVs that are down, or coming down, lie: and a landing spot clear of them.

A UAV lying on the floor is an obstacle to one landing on top of it (a Table III rehearsal had
cf2 land on cf1, by ground truth). Where it lies is known well enough for a landed or blind one
(one point). A *lost* one is still moving: its firmware holds its last setpoint for 0.5 s, then
levels out and coasts, and cuts the motors at 2 s (a swarm10 rehearsal had cf6 coast 0.3 m under
cf7, then fall through it as cf7 landed). Its footprint is the segment its last measured
velocity sweeps until it is down (:data:`LOST_COAST_S`), spread by the room a drift needs: the
firmware holds the last setpoint for 0.5 s, so the way bends where the path turned (a
table3-short flight had cf1 come down 0.13 m off that line, and cf2 land on it).

Pure functions of (x, y) points in metres (obstacles as the planner's :class:`World2D`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rrtapf_flight.planning.world import World2D

WAY_TOLERANCE_M = 0.005
"""The move to a blind UAV's spot may come this much nearer an obstacle or a UAV than it
starts: a UAV just outside the zone's margin is brought back inside first (a table3 flight had
cf3 2 mm outside it, 16 cm from a pole, and every move away came 0.1 mm nearer the pole)."""

MIN_ROOM_GAIN_M = 0.01
"""Failing a spot with the whole room, a blind UAV moves only for at least this much more."""

LOST_COAST_S = 2.5
"""How long a lost UAV keeps moving: 2 s until its watchdog cuts the motors, then its fall."""


@dataclass(frozen=True)
class Footprint:
    """The floor a downed UAV covers: the segment from ``a_m`` to ``b_m`` (a point when
    equal), widened by ``spread_m`` (where it may lie beyond the segment: a blind one's drift)
    and by the landing clearance."""

    uav_id: str
    a_m: tuple[float, float]
    b_m: tuple[float, float]
    spread_m: float = 0.0

    @classmethod
    def point(cls, uav_id: str, xy_m: Sequence[float], spread_m: float = 0.0) -> Footprint:
        xy = (float(xy_m[0]), float(xy_m[1]))
        return cls(uav_id, xy, xy, spread_m)

    @classmethod
    def coasting(
        cls,
        uav_id: str,
        xy_m: Sequence[float],
        velocity_mps: Sequence[float],
        coast_s: float = LOST_COAST_S,
        spread_m: float = 0.0,
    ) -> Footprint:
        """From its last pose along its last velocity for ``coast_s`` (a lost UAV), widened
        by ``spread_m``."""
        vx, vy = (float(v) if math.isfinite(v) else 0.0 for v in velocity_mps[:2])
        x, y = float(xy_m[0]), float(xy_m[1])
        return cls(uav_id, (x, y), (x + vx * coast_s, y + vy * coast_s), spread_m)

    def nearest_m(self, xy_m: np.ndarray) -> np.ndarray:
        """The point of the footprint nearest ``xy_m``."""
        a, b = np.array(self.a_m), np.array(self.b_m)
        ab = b - a
        length_sq = float(ab @ ab)
        t = 0.0 if length_sq == 0.0 else min(1.0, max(0.0, float((xy_m - a) @ ab) / length_sq))
        return a + t * ab


_ANGLES = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
_DIRECTIONS = np.column_stack([np.cos(_ANGLES), np.sin(_ANGLES)])
"""The 16 directions the spot searches look in."""


def _ring(
    here_m: np.ndarray, radius_m: float, low_m: Sequence[float], high_m: Sequence[float]
) -> np.ndarray:
    """(16, 2): the points ``radius_m`` from ``here_m`` in :data:`_DIRECTIONS`, clipped into
    [``low_m``, ``high_m``]."""
    return np.clip(here_m + radius_m * _DIRECTIONS, low_m[:2], high_m[:2])


Spot = tuple[tuple[float, float], str]
"""A landing spot (x, y) and the UAV it keeps clear of."""


def _gap_m(xy_m: np.ndarray, footprints: Sequence[Footprint]) -> float:
    return min(math.dist(xy_m, f.nearest_m(xy_m)) - f.spread_m for f in footprints)


def clear_spot(
    here_m: Sequence[float],
    footprints: Sequence[Footprint],
    clearance_m: float,
    low_m: Sequence[float],
    high_m: Sequence[float],
    obstacles: World2D | None = None,
    keep_m: float = 0.0,
) -> Spot | None:
    """The spot nearest ``here_m`` that is at least ``clearance_m`` from every footprint and
    inside [``low_m``, ``high_m``] (searched on rings of 16 directions, a tenth of the
    clearance apart, out to four clearances; failing that, the candidate with the widest gap),
    and the UAV nearest ``here_m`` that it clears. None when ``here_m`` is clear already.
    With ``obstacles``, a candidate must also lie at least ``keep_m`` from every obstacle's
    surface and be reached by a straight move that keeps it (or, starting closer, never gets
    closer than it starts): a UAV sent clear of a downed one must not be sent into a pole;
    None also when no candidate does (it lands where it is)."""
    here = np.array(here_m[:2], dtype=float)
    if not footprints or _gap_m(here, footprints) >= clearance_m:
        return None
    nearest = min(footprints, key=lambda f: math.dist(here, f.nearest_m(here)))
    start_keep = min(keep_m, float(obstacles.clearance(here)[0])) if obstacles is not None else 0.0
    best, best_gap = None, _gap_m(here, footprints)
    for radius in np.arange(1, 41) * clearance_m / 10:
        ring = _ring(here, radius, low_m, high_m)
        safe = np.ones(len(ring), dtype=bool)
        if obstacles is not None:
            safe &= obstacles.clearance(ring) >= keep_m
            safe &= (
                obstacles.segment_clearances(np.broadcast_to(here, ring.shape), ring) >= start_keep
            )
        candidates = [
            (point, _gap_m(point, footprints)) for point, ok in zip(ring, safe, strict=True) if ok
        ]
        clear = [point for point, gap in candidates if gap >= clearance_m]
        if clear:
            spot = min(clear, key=lambda point: math.dist(point, here))
            return (float(spot[0]), float(spot[1])), nearest.uav_id
        for point, gap in candidates:
            if gap > best_gap:
                best, best_gap = point, gap
    if best is None:
        return None
    return (float(best[0]), float(best[1])), nearest.uav_id


def roomy_spot(
    here_m: Sequence[float],
    obstacles: World2D,
    room_m: float,
    low_m: Sequence[float],
    high_m: Sequence[float],
    others_m: Sequence[Sequence[float]] = (),
    others_clearance_m: float = 0.0,
) -> tuple[float, float] | None:
    """The spot nearest ``here_m`` whose distance to every obstacle's surface is at least
    ``room_m``, searched out to ``room_m`` (rings of 16 directions, a tenth of it apart) inside
    [``low_m``, ``high_m``], reached by a straight move that never comes nearer an obstacle
    than it starts, and no nearer any of ``others_m`` (other UAVs) than ``others_clearance_m``
    or than it starts, anywhere on the way (both within ``WAY_TOLERANCE_M``). None when
    ``here_m`` has the room already; failing every ring, the candidate with the most room if
    that is ``MIN_ROOM_GAIN_M`` more than here's (else None). For a UAV about to come down
    blind: its estimate drifts while it descends, so it first moves, while its estimate is
    still fresh, to where a drift has room."""
    here = np.array(here_m[:2], dtype=float)
    start_room = float(obstacles.clearance(here)[0])
    if start_room >= room_m:
        return None
    others = np.asarray(others_m, dtype=float).reshape(-1, 2)
    start_gap = np.hypot(*(others - here).T) if len(others) else np.zeros(0)
    keep_clear = World2D(
        obstacles.x_min_m,
        obstacles.x_max_m,
        obstacles.y_min_m,
        obstacles.y_max_m,
        others,
        np.minimum(start_gap, others_clearance_m) - WAY_TOLERANCE_M,
    )
    best, best_room = None, start_room
    for radius in np.arange(1, 11) * room_m / 10:
        ring = _ring(here, radius, low_m, high_m)
        room = obstacles.clearance(ring)
        ok = (
            obstacles.segment_clearances(np.broadcast_to(here, ring.shape), ring)
            >= min(start_room, room_m) - WAY_TOLERANCE_M
        )
        if len(others):  # each other UAV a circle of the distance the move must keep from it
            ok &= keep_clear.segment_clearances(np.broadcast_to(here, ring.shape), ring) >= 0.0
        roomy = ok & (room >= room_m)
        if roomy.any():
            pick = ring[roomy][int(np.argmin(np.hypot(*(ring[roomy] - here).T)))]
            return float(pick[0]), float(pick[1])
        for point, point_room in zip(ring[ok], room[ok], strict=True):
            if point_room > best_room + MIN_ROOM_GAIN_M:
                best, best_room = point, float(point_room)
    return None if best is None else (float(best[0]), float(best[1]))
