"""Tunables of the offline planner (RRT, eqs. 1-2) and the smoother (Catmull-Rom, eq. 3).

Fields ending in ``_m`` are lengths in metres. In a mission file they are written without the
suffix, in the mission's units (``planner: {step: 5}`` in a ``cm`` mission is ``step_m = 0.05``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

PlannerAlgorithm = Literal["rrt", "rrt-connect"]

MAX_ITERATIONS = 100_000
"""The largest iteration budget a mission may ask for (a planning run stays bounded)."""


@dataclass(frozen=True)
class RrtParams:
    """RRT of the paper's Section II-A; defaults are Table I (1000 iterations) with a goal bias."""

    step_m: float = field(default=0.05, metadata={"min": 0.0, "min_exclusive": True})
    """epsilon of eq. 1: how far the tree grows towards each sample."""
    max_iterations: int = field(default=1000, metadata={"min": 1, "max": MAX_ITERATIONS})
    """Iteration budget; the planner fails (naming the UAV) when it is used up."""
    goal_bias: float = field(default=0.1, metadata={"max": 1.0})
    """Probability of sampling the goal instead of a uniform point (the paper: none; 0.1 plans
    almost always within the budget, see docs/planning.md)."""
    clearance_m: float = 0.05
    """Every tree edge keeps at least this distance from every obstacle's surface."""
    goal_tolerance_m: float = 0.0
    """The tree has reached the goal when a new node is this close and the segment to the goal is
    free; the goal is then added as the last node. 0 (the default) means one step, ``step_m``: the
    goal is one more eq. 1 extension away (the usual RRT stopping rule)."""
    algorithm: PlannerAlgorithm = "rrt"
    """``rrt``: the paper's RRT (:mod:`rrtapf_flight.planning.rrt`). ``rrt-connect``: two trees,
    from the start and from the goal (:mod:`rrtapf_flight.planning.rrt_connect`): far fewer
    iterations on cluttered maps; ``goal_bias`` and ``goal_tolerance`` do not apply to it."""


@dataclass(frozen=True)
class SmoothingParams:
    """Catmull-Rom smoothing (eq. 3) and arc-length resampling of the smoothed path."""

    samples_per_segment: int = field(default=10, metadata={"min": 1, "max": 1000})
    """Points evaluated on each spline segment (t in [0, 1) of eq. 3)."""
    spacing_m: float = field(default=0.02, metadata={"min": 0.0, "min_exclusive": True})
    """Arc-length spacing of the resampled smoothed path."""
    shortcut: bool = True
    """Remove redundant RRT nodes (line-of-sight shortcutting) before smoothing."""
    control_spacing_m: float = 0.0
    """After shortcutting, long edges are split so the control points lie about this far apart
    (uniform Catmull-Rom, eq. 3, needs evenly spaced points, or it forms loops and cusps).
    0 (the default): ten times the raw path's median edge, i.e. ten RRT steps (the paper's raw
    path has one step between nodes; ten rounds the corners more widely, docs/planning.md)."""
    repair_rounds: int = field(default=6, metadata={"max": 100})
    """Clearance repair: rounds of control-point insertion where the spline cuts a corner into
    an obstacle's clearance ring, before the offending spline pieces fall back to straight lines
    (docs/planning.md)."""


@dataclass(frozen=True)
class ReplanParams:
    """Re-planning in flight (issue 9): when and how a UAV's remaining path is planned again,
    off the 50 Hz loop, against the obstacles where they are now."""

    enabled: bool = True
    horizon_m: float = field(default=1.0, metadata={"min": 0.0, "min_exclusive": True})
    """How far along its remaining smoothed path a UAV looks for a moved obstacle that now
    blocks it (within ``planner.clearance``): farther blockages may still walk away."""
    block_fraction: float = field(
        default=0.5, metadata={"min": 0.0, "min_exclusive": True, "max": 1.0}
    )
    """A path is blocked when a tracked obstacle comes within this fraction of
    ``planner.clearance`` of it: a path just planned with the whole clearance is not planned
    again for an obstacle standing still, whose measured pose jitters by a few millimetres."""
    stall_time_s: float = field(default=3.0, metadata={"min": 0.0, "min_exclusive": True})
    """A UAV whose progress along its path has not advanced this long, away from the goal, is
    in a local minimum: it is re-planned."""
    min_interval_s: float = field(default=1.0, metadata={"min": 0.0})
    """At most one re-plan per UAV in this time (a failed or late one is retried after it)."""
    deadline_s: float = field(
        default=0.5, metadata={"min": 0.0, "min_exclusive": True, "max": 10.0}
    )
    """A re-plan that has not answered by then is late: logged, dropped, retried."""
    obstacle_margin_m: float = field(default=0.1, metadata={"min": 0.0})
    """Tracked obstacles are planned around grown by this much (they keep moving while the
    UAV flies the new path)."""
    predict_s: float = field(default=1.5, metadata={"max": 10.0})
    """A tracked obstacle is also where its velocity takes it over this time: a path is
    blocked by where it is going, and a re-plan goes around its sweep (behind a walker, not
    into its way). 0: where it is only."""
