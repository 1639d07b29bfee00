"""Re-planning in flight (issue 9): when a UAV's remaining path is blocked, and a new one.

Pure: the runner decides *when* (:func:`blocking_obstacle` for a moved obstacle, its own clock
for a UAV stuck in a local minimum) and runs :func:`replan` off the 50 Hz loop (a worker
process, :mod:`rrtapf_flight.runner.replanner`); the result is a new smoothed path from the UAV's
current reference to the goal, planned by the mission's RRT and smoothing against every
obstacle where it is now. The random stream of a re-plan is a function of the mission's seed,
the UAV and the re-plan's number, so a re-plan is reproducible from its logged inputs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrtapf_flight.errors import PlanningError
from rrtapf_flight.params.planning import RrtParams, SmoothingParams
from rrtapf_flight.planning.plan import plan_one
from rrtapf_flight.planning.world import World2D

REPLAN_STREAM = 2
"""A re-plan draws from ``SeedSequence([seed, REPLAN_STREAM, uav_index, number])``."""
TRIGGERS = ("blocked", "stalled")


@dataclass(frozen=True)
class ReplanRequest:
    """Everything a re-plan depends on (it is logged with its result)."""

    uav_index: int
    uav_id: str
    number: int
    """The how-manyth re-plan of the flight (from 1)."""
    tick: int
    """The tick that asked for it."""
    trigger: str
    """One of :data:`TRIGGERS`."""
    start_m: tuple[float, float]
    goal_m: tuple[float, float]
    zone_m: tuple[float, float, float, float]
    centers_m: np.ndarray
    """(M, 2) every obstacle where it was at ``tick``."""
    radii_m: np.ndarray
    """(M,) the radii planned around (tracked ones grown by the margin)."""
    seed: int


@dataclass(frozen=True)
class ReplanResult:
    request: ReplanRequest
    path_m: np.ndarray | None
    """(P, 2) the new smoothed path, start first, goal last; None: no path."""
    message: str
    iterations: int


def blocking_obstacle(
    path_m: np.ndarray,
    from_index: int,
    horizon_m: float,
    centers_m: np.ndarray,
    radii_m: np.ndarray,
    clearance_m: float,
    candidates: np.ndarray,
) -> int | None:
    """The first of the ``candidates`` obstacles (indices) that the next ``horizon_m`` of the
    path from point ``from_index`` on passes within ``clearance_m`` of (segments included);
    None: clear."""
    candidates = np.asarray(candidates, dtype=int)
    if not len(candidates):
        return None
    ahead = np.asarray(path_m, dtype=float).reshape(-1, 2)[from_index:]
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(ahead, axis=0).T))))
    ahead = ahead[: int(np.searchsorted(arc, horizon_m, side="right")) + 1]
    a, b = (ahead[:-1], ahead[1:]) if len(ahead) > 1 else (ahead, ahead)
    centers = np.asarray(centers_m, dtype=float)[candidates]
    ab = b - a
    length2 = np.einsum("ki,ki->k", ab, ab)
    ac = centers[None, :, :] - a[:, None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.einsum("kmi,ki->km", ac, ab) / length2[:, None]
    t = np.where(length2[:, None] > 0.0, np.clip(t, 0.0, 1.0), 0.0)
    closest = ac - t[:, :, None] * ab[:, None, :]
    gaps = np.hypot(closest[..., 0], closest[..., 1]).min(axis=0) - np.asarray(radii_m)[candidates]
    near = np.flatnonzero(gaps < clearance_m)
    return int(candidates[near[0]]) if len(near) else None


def room_to_leave(
    start_m: tuple[float, float], centers_m: np.ndarray, radii_m: np.ndarray, clearance_m: float
) -> np.ndarray:
    """The radii to plan around: an obstacle that came closer to the UAV than the planning
    clearance is shrunk so that the start is just clear of it (the RRT refuses a start inside
    a clearance ring; the APF, not the path, keeps the UAV off the obstacle meanwhile). A
    circle whose centre is nearer than the clearance itself (where a moving obstacle's sweep
    over ``replan.predict`` runs through the UAV: it is in the obstacle's way) gets a
    negative radius, down to minus the clearance: its clearance ring, ``radius +
    clearance``, still reaches up to the start, so the new path leads out of the way instead
    of the re-plan failing at its start."""
    radii = np.array(radii_m, dtype=float)
    if len(radii):
        gaps = np.hypot(*(np.asarray(centers_m, dtype=float) - np.asarray(start_m)).T)
        close = gaps - radii < clearance_m
        radii[close] = np.maximum(-clearance_m, gaps[close] - clearance_m - 1e-6)
    return radii


def replan(request: ReplanRequest, rrt: RrtParams, smoothing: SmoothingParams) -> ReplanResult:
    """Plan ``request``'s UAV from its start to the goal around the obstacles as they are."""
    x_min, x_max, y_min, y_max = request.zone_m
    world = World2D(
        x_min,
        x_max,
        y_min,
        y_max,
        request.centers_m,
        room_to_leave(request.start_m, request.centers_m, request.radii_m, rrt.clearance_m),
    )
    seq = np.random.SeedSequence(
        [int(request.seed), REPLAN_STREAM, request.uav_index, request.number]
    )
    try:
        plan = plan_one(
            request.uav_id,
            np.asarray(request.start_m),
            np.asarray(request.goal_m),
            world,
            rrt,
            smoothing,
            np.random.default_rng(seq),
        )
    except PlanningError as err:
        return ReplanResult(request, None, str(err), rrt.max_iterations)
    return ReplanResult(request, plan.smooth_path_m, "planned", plan.iterations)
