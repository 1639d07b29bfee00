"""Flight metrics of a replayed log: pure functions over the aligned arrays of a FlightSeries.

The Table II metrics themselves (path smoothness, collisions by the paper's rule, obstacle
clearances, distance to goal) come from :mod:`rrtapf_flight.metrics`; this module chooses which
samples they run on and adds what a real flight has and the paper's simulation does not:
tracking error (the paper's Fig. 8), loop timing, time to equilibrium. docs/replay.md defines
every number.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rrtapf_flight import metrics
from rrtapf_flight.replay.series import FlightSeries


def finite_or_none(value: float | None) -> float | None:
    """JSON-friendly number: None for None, NaN and infinities."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def spread(values: np.ndarray) -> dict[str, float | None]:
    """Mean, 95th percentile and maximum of a sample (None for an empty one)."""
    arr = np.asarray(values, dtype=float)
    arr = arr[np.isfinite(arr)]
    if not arr.size:
        return {"mean": None, "p95": None, "max": None}
    return {
        "mean": float(arr.mean()),
        "p95": float(np.percentile(arr, 95)),
        "max": float(arr.max()),
    }


def decimate_by_distance(trajectory_m: np.ndarray, spacing_m: float) -> np.ndarray:
    """The points of a (T, D) trajectory kept so that each is >= ``spacing_m`` from the last kept
    (NaN rows dropped).

    Sensor noise of a hovering UAV makes random millimetre moves whose headings would dominate
    the path smoothness; measured on points ``spacing_m`` apart the metric sees the path.
    ``spacing_m`` <= 0 keeps every point.
    """
    points = np.asarray(trajectory_m, dtype=float)
    points = points[np.all(np.isfinite(points), axis=1)]
    if spacing_m <= 0 or len(points) < 2:
        return points
    kept = [0]
    last = points[0]
    for k in range(1, len(points)):
        if math.dist(points[k], last) >= spacing_m:
            kept.append(k)
            last = points[k]
    return points[kept]


def tracking_error(reference_xy_m: np.ndarray, pose_xy_m: np.ndarray) -> dict[str, Any]:
    """Reference minus pose (the paper's Fig. 8) per axis and as a distance: |e| statistics.

    Rows where either is NaN are skipped.
    """
    error = np.asarray(reference_xy_m, dtype=float) - np.asarray(pose_xy_m, dtype=float)
    error = error[np.all(np.isfinite(error), axis=1)]
    return {
        "x_m": spread(np.abs(error[:, 0])),
        "y_m": spread(np.abs(error[:, 1])),
        "norm_m": spread(np.hypot(error[:, 0], error[:, 1])),
        "samples": int(len(error)),
    }


def final_run_start(flags: np.ndarray) -> int | None:
    """Index where the final run of True values of a (T,) array starts; None if it ends False."""
    flags = np.asarray(flags, dtype=bool)
    if not len(flags) or not flags[-1]:
        return None
    false = np.nonzero(~flags)[0]
    return int(false[-1] + 1) if len(false) else 0


def goal_tests(series: FlightSeries) -> tuple[np.ndarray, np.ndarray]:
    """(T, N) twice, as the navigator logged them: force equilibrium in the safe zone (the
    paper's test, Section III-A), and its goal test, which also accepts a reference settled in
    the safe zone (``control.settle_window_s``, ``control.settle_distance_m``)."""
    return series.equilibrium & series.in_safe_zone, series.at_goal


def time_to_equilibrium_s(
    t_s: np.ndarray, goal: np.ndarray, active: np.ndarray
) -> tuple[list[float | None], float | None]:
    """Per UAV and for the swarm: time from the first tick to the start of the final run of
    ticks at equilibrium in the safe zone (None if the run does not end there).

    The swarm is at the goal on a tick when every UAV commanded that tick is (the runner's end
    condition, held for its dwell time); UAVs not commanded do not count.
    """
    per_uav = []
    for i in range(goal.shape[1]):
        rows = np.nonzero(active[:, i])[0]
        start = final_run_start(goal[rows, i]) if len(rows) else None
        per_uav.append(None if start is None else float(t_s[rows[start]]))
    flying = active.any(axis=1)
    everyone = np.all(goal | ~active, axis=1) & flying
    rows = np.nonzero(flying)[0]
    start = final_run_start(everyone[rows]) if len(rows) else None
    return per_uav, None if start is None else float(t_s[rows[start]])


def collisions(xy_m: np.ndarray, threshold_m: float) -> tuple[int, list[dict[str, Any]]]:
    """Collisions by the paper's rule (centre distance < ``threshold_m``) in the horizontal plane,
    counted per pair and episode (:func:`rrtapf_flight.metrics.count_robot_collisions`): the
    total and the count per pair.

    Each pair is judged on the ticks where both positions are known (NaN: not navigating or no
    pose), so a tick without a pose neither collides nor splits one episode into two.
    """
    n = xy_m.shape[1]
    pairs = []
    for a in range(n):
        for b in range(a + 1, n):
            both = xy_m[:, [a, b]]
            both = both[np.all(np.isfinite(both), axis=(1, 2))]
            pairs.append(
                {"pair": [a, b], "count": metrics.count_robot_collisions(both, threshold_m)}
            )
    return sum(p["count"] for p in pairs), pairs


def min_pair_distances_m(position_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, N) smallest horizontal and 3-D centre distances of every pair (inf on the diagonal
    and where a pair was never both known)."""
    n = position_m.shape[1]
    horizontal = np.full((n, n), np.inf)
    spatial = np.full((n, n), np.inf)
    for a in range(n):
        for b in range(a + 1, n):
            d = position_m[:, a] - position_m[:, b]
            h = np.hypot(d[:, 0], d[:, 1])
            s = np.sqrt((d**2).sum(axis=1))
            if np.isfinite(h).any():
                horizontal[a, b] = horizontal[b, a] = float(np.nanmin(h))
            if np.isfinite(s).any():
                spatial[a, b] = spatial[b, a] = float(np.nanmin(s))
    return horizontal, spatial


def min_obstacle_clearances_m(
    xy_m: np.ndarray, centers_m: np.ndarray, radii_m: np.ndarray
) -> np.ndarray:
    """(M,) smallest distance of a (T, 2) trajectory to each obstacle's surface (inf: no
    samples); ``centers_m`` (M, 2), or (T, M, 2) for obstacles that move: where each was at
    each sample."""
    if not len(radii_m):
        return np.zeros(0)
    if not len(xy_m):
        return np.full(len(radii_m), np.inf)
    clear = metrics.obstacle_clearances_m(xy_m[:, None, :], centers_m, radii_m)[:, 0, :]
    return clear.min(axis=0)


def path_length_3d_m(points_m: np.ndarray) -> float:
    """Length of a (K, 3) polyline, NaN rows skipped."""
    points = np.asarray(points_m, dtype=float)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) < 2:
        return 0.0
    return float(np.sqrt((np.diff(points, axis=0) ** 2).sum(axis=1)).sum())


def loop_stats(series: FlightSeries, rate_hz: float) -> dict[str, Any]:
    """Rate, period jitter (|period - nominal|), overruns, compute time, lateness, pose age."""
    recorded = np.isfinite(series.period_s)
    periods = series.period_s[recorded][1:]
    nominal_s = 1.0 / rate_hz
    ms = 1e3
    return {
        "ticks": int(series.count),
        "nominal_rate_hz": rate_hz,
        "rate_hz": float(len(periods) / periods.sum()) if periods.sum() > 0 else None,
        "jitter_ms": {
            k: None if v is None else v * ms for k, v in spread(np.abs(periods - nominal_s)).items()
        },
        "overruns": int(series.overrun.sum()),
        "compute_ms": {
            k: None if v is None else v * ms for k, v in spread(series.compute_s).items()
        },
        "lateness_ms": {
            k: None if v is None else v * ms for k, v in spread(series.lateness_s).items()
        },
        "pose_age_ms": {
            k: None if v is None else v * ms for k, v in spread(series.max_pose_age_s).items()
        },
    }


def pose_stats(t_ns: np.ndarray) -> dict[str, Any]:
    """Poses received from one UAV: count, mean rate over the flight, and the longest gap."""
    t = np.asarray(t_ns, dtype=np.int64)
    gaps = np.diff(t) / 1e9
    span = (t[-1] - t[0]) / 1e9 if len(t) > 1 else 0.0
    return {
        "poses": int(len(t)),
        "rate_hz": float((len(t) - 1) / span) if span > 0 else None,
        "max_gap_s": float(gaps.max()) if len(gaps) else None,
    }
