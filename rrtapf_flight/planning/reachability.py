"""Whether any path can join a start to the goal, decided on a grid before the RRT runs.

The RRT of a goal that no path reaches (a ring of poles round it, a wall across the room)
spends its whole iteration budget before it says so: up to half a minute at 100000
iterations. A grid answers at once, and soundly in one direction: a cell is *blocked* only when
every point of it lies inside an obstacle grown by the planner's clearance (its centre's distance
plus half its diagonal is less than the grown radius). A path the planner could find stays in
the zone at the clearance from every obstacle, so every cell it crosses has a free point and is
not blocked, and consecutive cells along it share an edge or a corner. So when the start's cell
and the goal's are not joined through unblocked cells (8-connected), no path exists and the
planner need not run; when they are joined, the RRT decides as before (a narrow passage finer
than a cell may still be too narrow).

Pure: a world, points and a clearance in, a boolean out; the labelled grid is kept with the
world (:attr:`World2D.derived`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from rrtapf_flight.planning.world import World2D

GRID_CELLS = 256
"""Cells along each side of the zone."""


def _labels(world: World2D, clearance_m: float, cells: int) -> tuple[np.ndarray, float, float]:
    """The grid's 8-connected components of unblocked cells (0: blocked), and the cell size."""
    key = ("reachability", float(clearance_m), int(cells))
    if key in world.derived:
        return world.derived[key]
    dx = (world.x_max_m - world.x_min_m) / cells
    dy = (world.y_max_m - world.y_min_m) / cells
    half_diagonal = 0.5 * math.hypot(dx, dy)
    xs = world.x_min_m + (np.arange(cells) + 0.5) * dx
    ys = world.y_min_m + (np.arange(cells) + 0.5) * dy
    blocked = np.zeros((cells, cells), dtype=bool)  # [row = y, column = x]
    for (cx, cy), radius in zip(world.centers_m, world.radii_m, strict=True):
        grown = radius + clearance_m - half_diagonal  # cells whose centre is closer are covered
        if grown <= 0:
            continue
        i0, i1 = np.searchsorted(xs, [cx - grown, cx + grown])
        j0, j1 = np.searchsorted(ys, [cy - grown, cy + grown])
        if i0 >= i1 or j0 >= j1:
            continue
        near = np.hypot(xs[None, i0:i1] - cx, ys[j0:j1, None] - cy) < grown
        blocked[j0:j1, i0:i1] |= near
    labels, _ = ndimage.label(~blocked, structure=np.ones((3, 3), dtype=bool))
    world.derived[key] = (labels, dx, dy)
    return labels, dx, dy


def _cell(world: World2D, point_m: np.ndarray, dx: float, dy: float, cells: int) -> tuple[int, int]:
    x, y = (float(v) for v in np.asarray(point_m, dtype=float).reshape(-1)[:2])
    column = min(cells - 1, max(0, int((x - world.x_min_m) / dx)))
    row = min(cells - 1, max(0, int((y - world.y_min_m) / dy)))
    return row, column


def cut_off(
    world: World2D,
    start_m: np.ndarray,
    goal_m: np.ndarray,
    clearance_m: float,
    cells: int = GRID_CELLS,
) -> bool:
    """True when no path in the zone that keeps ``clearance_m`` from every obstacle can join
    ``start_m`` to ``goal_m`` (both inside the zone); False: one may (the planner decides)."""
    labels, dx, dy = _labels(world, clearance_m, cells)
    start = labels[_cell(world, start_m, dx, dy, cells)]
    goal = labels[_cell(world, goal_m, dx, dy, cells)]
    return bool(start == 0 or goal == 0 or start != goal)
