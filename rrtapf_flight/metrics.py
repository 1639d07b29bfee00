"""Metrics of executed trajectories (the paper's Table II and Figs. 4-5), pure numpy.

Shared by ``paper-sim`` and by log replay. Trajectories are sampled positions: ``(T, 2)`` for one
robot or ``(T, N, 2)`` for N robots at the same T instants.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def heading_changes_rad(trajectory_m: np.ndarray, min_step_m: float = 1e-12) -> np.ndarray:
    """Absolute heading change between consecutive moves of one ``(T, 2)`` trajectory.

    Moves shorter than ``min_step_m`` (standing still) have no heading and are skipped; each
    change is wrapped to [0, pi].
    """
    steps = np.diff(np.asarray(trajectory_m, dtype=float), axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    steps = steps[lengths >= min_step_m]
    if len(steps) < 2:
        return np.zeros(0)
    heading = np.arctan2(steps[:, 1], steps[:, 0])
    change = np.diff(heading)
    return np.abs((change + np.pi) % (2 * np.pi) - np.pi)


def path_smoothness(trajectory_m: np.ndarray, min_step_m: float = 1e-12) -> float:
    """Table II's path smoothness: the average angular change (rad) along the executed path."""
    changes = heading_changes_rad(trajectory_m, min_step_m)
    return float(changes.mean()) if len(changes) else 0.0


def smoothness_per_robot(trajectories_m: np.ndarray, min_step_m: float = 1e-12) -> np.ndarray:
    """(N,) :func:`path_smoothness` of each robot of a ``(T, N, 2)`` trajectory array."""
    return np.array(
        [path_smoothness(trajectories_m[:, i], min_step_m) for i in range(trajectories_m.shape[1])]
    )


def path_length_m(trajectory_m: np.ndarray) -> float:
    """Length of a ``(T, 2)`` trajectory."""
    steps = np.diff(np.asarray(trajectory_m, dtype=float), axis=0)
    return float(np.hypot(steps[:, 0], steps[:, 1]).sum())


def _episodes(contact: np.ndarray) -> int:
    """Number of contact episodes in a (T, K) bool array: starts of runs of True, per column."""
    if contact.size == 0:
        return 0
    starts = contact[1:] & ~contact[:-1]
    return int(contact[0].sum() + starts.sum())


def robot_pair_distances_m(trajectories_m: np.ndarray) -> np.ndarray:
    """(T, N (N - 1) / 2) centre distances of every robot pair i < j at every instant."""
    n = trajectories_m.shape[1]
    i, j = np.triu_indices(n, k=1)
    d = trajectories_m[:, i] - trajectories_m[:, j]
    return np.hypot(d[..., 0], d[..., 1])


def count_robot_collisions(trajectories_m: np.ndarray, threshold_m: float = 1.0) -> int:
    """Robot-robot collisions by the paper's rule (centre distance < ``threshold_m``).

    One collision per pair and episode: a pair that stays close for many samples counts once,
    and again if it separates and closes in again.
    """
    if trajectories_m.shape[1] < 2:
        return 0
    return _episodes(robot_pair_distances_m(trajectories_m) < threshold_m)


def obstacle_clearances_m(
    trajectories_m: np.ndarray, obstacle_centers_m: np.ndarray, obstacle_radii_m: np.ndarray
) -> np.ndarray:
    """(T, N, M) distance from each robot centre to each obstacle's surface.

    ``obstacle_centers_m`` is (M, 2) for static obstacles or (T, M, 2) for moving ones.
    """
    centers = np.asarray(obstacle_centers_m, dtype=float)
    if centers.ndim == 2:
        centers = centers[None]
    d = trajectories_m[:, :, None, :] - centers[:, None, :, :]
    return np.hypot(d[..., 0], d[..., 1]) - np.asarray(obstacle_radii_m, dtype=float)


def count_obstacle_contacts(
    trajectories_m: np.ndarray,
    obstacle_centers_m: np.ndarray,
    obstacle_radii_m: np.ndarray,
    robot_radius_m: float = 0.0,
) -> int:
    """Robot-obstacle contacts: the robot's disc (``robot_radius_m``) touches the obstacle.

    Counted per (robot, obstacle) pair and episode, like :func:`count_robot_collisions`.
    """
    if len(obstacle_radii_m) == 0:
        return 0
    clear = obstacle_clearances_m(trajectories_m, obstacle_centers_m, obstacle_radii_m)
    return _episodes((clear < robot_radius_m).reshape(clear.shape[0], -1))


def mean_distance_to_goal_m(trajectories_m: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
    """(T,) the robots' average distance to the goal at each instant (the paper's Fig. 4)."""
    d = trajectories_m - np.asarray(goal_m, dtype=float)
    return np.hypot(d[..., 0], d[..., 1]).mean(axis=1)


@dataclass(frozen=True)
class Distribution:
    """Median and 5th / 95th percentiles of a sample (and its size)."""

    median: float
    p5: float
    p95: float
    count: int

    @classmethod
    def of(cls, values: np.ndarray | list[float]) -> Distribution:
        arr = np.asarray(values, dtype=float)
        if arr.size == 0:
            nan = float("nan")
            return cls(nan, nan, nan, 0)
        p5, med, p95 = np.percentile(arr, [5, 50, 95])
        return cls(float(med), float(p5), float(p95), int(arr.size))

    def as_dict(self) -> dict[str, float]:
        return {"median": self.median, "p5": self.p5, "p95": self.p95, "count": self.count}

    def __str__(self) -> str:
        return f"{self.median:.4f} [{self.p5:.4f}, {self.p95:.4f}]"
