"""Exact motion checks for short motions through a uniform grid of candidate circles.

The RRT only ever checks motions no longer than ``reach_m`` (one step, or the goal tolerance)
that start in the zone. For such a motion starting in grid cell C, only the circles whose
clearance ring (radius + margin) comes within ``reach_m`` of C can touch it; every other circle
is provably out of reach. So each cell keeps its *candidates* and a lower bound of the
clearance from any point of the cell to the non-candidates, and a check loops over a handful of
circles instead of all of them. The answer is the exact answer of
:meth:`World2D.segment_is_free`, not an approximation.
"""

from __future__ import annotations

import math

import numpy as np

from rrtapf_flight.planning.world import World2D

_MAX_CELLS_PER_AXIS = 64
_REACH_FACTOR = 3.0
"""A circle is a candidate of a cell when its clearance ring comes within this many reaches;
beyond one reach it only sharpens the clearance bound the RRT's broad phase carries."""
_ALL_CANDIDATES_MAX = 4
"""With this few circles a grid does not pay: one cell, every circle a candidate."""


class ShortMotionChecker:
    """Checks motions a-b with ``|a - b| <= reach_m`` and ``a`` in the zone (RRT extensions)."""

    def __init__(self, world: World2D, margin_m: float, reach_m: float) -> None:
        self.world = world
        self.margin_m = float(margin_m)
        width = world.x_max_m - world.x_min_m
        height = world.y_max_m - world.y_min_m
        self._x0 = world.x_min_m
        self._y0 = world.y_min_m
        self._circles = list(
            zip(
                world.centers_m[:, 0].tolist(),
                world.centers_m[:, 1].tolist(),
                world.radii_m.tolist(),
                strict=True,
            )
        )
        self._cache: dict[int, tuple[tuple[float, float, float], ...]] = {}
        if world.obstacle_count <= _ALL_CANDIDATES_MAX:
            # One cell, every circle a candidate: the check is exact over all circles.
            self._inv_cell = 0.0
            self._nx = self._ny = 1
            self._lower = [math.inf]
            self._starts = [0, len(self._circles)]
            self._circle_index = list(range(len(self._circles)))
            return
        cell = max(4.0 * reach_m, max(width, height) / _MAX_CELLS_PER_AXIS)
        self._inv_cell = 1.0 / cell
        self._nx = max(1, math.ceil(width / cell))
        self._ny = max(1, math.ceil(height / cell))
        # The distance from a cell (a box) to a centre separates into x and y: per column of
        # cells (nx, M) and per row (ny, M), then combined for every cell i * ny + j.
        lo_x = (world.x_min_m + cell * np.arange(self._nx))[:, None]
        lo_y = (world.y_min_m + cell * np.arange(self._ny))[:, None]
        cx = world.centers_m[:, 0][None, :]
        cy = world.centers_m[:, 1][None, :]
        dx = np.maximum(np.maximum(lo_x - cx, 0.0), cx - (lo_x + cell))
        dy = np.maximum(np.maximum(lo_y - cy, 0.0), cy - (lo_y + cell))
        gap = np.hypot(dx[:, None, :], dy[None, :, :]).reshape(self._nx * self._ny, -1)
        gap -= world.radii_m[None, :]  # (cells, M): cell-to-surface distance
        candidate = gap < self.margin_m + _REACH_FACTOR * reach_m
        self._lower = np.where(candidate, np.inf, gap).min(axis=1, initial=np.inf).tolist()
        cells, circles = np.nonzero(candidate)
        self._starts = np.searchsorted(cells, np.arange(self._nx * self._ny + 1)).tolist()
        self._circle_index = circles.tolist()

    @classmethod
    def for_world(cls, world: World2D, margin_m: float, reach_m: float) -> ShortMotionChecker:
        """The checker of ``world`` for this margin and reach, built once per world: every UAV
        of a mission plans in the same world (the grid is a pure function of the three)."""
        key = ("short_motion_checker", float(margin_m), float(reach_m))
        checker = world.derived.get(key)
        if checker is None:
            checker = world.derived[key] = cls(world, margin_m, reach_m)
        return checker

    def clearance_bound(self, x: float, y: float) -> float:
        """A lower bound of the clearance of the zone point (x, y): exact when the nearest
        surface is one of its cell's candidates, the cell's bound for the others otherwise."""
        key = self._cell(x, y)
        bound = self._lower[key]
        for cx, cy, r in self._candidates(key):
            dx = x - cx
            dy = y - cy
            e = math.sqrt(dx * dx + dy * dy) - r
            if e < bound:
                bound = e
        return bound

    def _cell(self, x: float, y: float) -> int:
        i = int((x - self._x0) * self._inv_cell)
        j = int((y - self._y0) * self._inv_cell)
        i = 0 if i < 0 else (self._nx - 1 if i >= self._nx else i)
        j = 0 if j < 0 else (self._ny - 1 if j >= self._ny else j)
        return i * self._ny + j

    def _candidates(self, key: int) -> tuple[tuple[float, float, float], ...]:
        """The circles a short motion from cell ``key`` can reach (computed once per cell)."""
        cands = self._cache.get(key)
        if cands is None:
            idx = self._circle_index[self._starts[key] : self._starts[key + 1]]
            cands = tuple(self._circles[m] for m in idx)
            self._cache[key] = cands
        return cands

    def check(
        self, ax: float, ay: float, bx: float, by: float, length: float
    ) -> tuple[bool, float]:
        """(free with the margin, lower bound of b's clearance); one counted segment check."""
        key = self._cell(ax, ay)
        cands = self._candidates(key)
        dx = bx - ax
        dy = by - ay
        len2 = dx * dx + dy * dy
        seg = math.inf
        end = self._lower[key] - length
        for cx, cy, r in cands:
            acx = cx - ax
            acy = cy - ay
            bcx = cx - bx
            bcy = cy - by
            e = math.sqrt(bcx * bcx + bcy * bcy) - r
            if e < end:
                end = e
            if len2 > 0.0:
                t = (acx * dx + acy * dy) / len2
                t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
                acx -= t * dx
                acy -= t * dy
            d = math.sqrt(acx * acx + acy * acy) - r
            if d < seg:
                seg = d
        free = seg >= self.margin_m
        counters = self.world.counters
        counters.segment_checks += 1
        if free:
            counters.segments_valid += 1
        else:
            counters.segments_invalid += 1
        return free, end
