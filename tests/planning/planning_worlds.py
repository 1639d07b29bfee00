"""Worlds and an independent clearance check shared by the planning tests."""

from __future__ import annotations

import numpy as np

from rrtapf_flight.params.planning import RrtParams
from rrtapf_flight.planning.random_map import random_obstacles
from rrtapf_flight.planning.world import World2D

TABLE3_STARTS = np.array([[0.18, 0.42], [0.14, 0.10], [0.44, 0.10]])
TABLE3_GOAL = np.array([1.7, 1.7])
TABLE3_RRT = RrtParams(step_m=0.05, max_iterations=1000, goal_bias=0.1, clearance_m=0.08)


def table3_world() -> World2D:
    """Table III in metres: 2 x 2 m zone, three poles of radius 10 cm."""
    return World2D(
        0.0,
        2.0,
        0.0,
        2.0,
        np.array([[0.8, 0.8], [1.0, 1.2], [1.3, 1.0]]),
        np.array([0.1, 0.1, 0.1]),
    )


class _Box:
    def __init__(self, lo: float, hi: float) -> None:
        self.x_min_m = self.y_min_m = lo
        self.x_max_m = self.y_max_m = hi


def random_world(seed: int, obstacles: int = 20) -> tuple[World2D, np.ndarray]:
    """A paper-high-like 100 x 100 map and three starts in [0, 30]^2 (clearance 1 kept free)."""
    rng = np.random.default_rng(seed)
    starts = rng.uniform(0.0, 30.0, (3, 2))
    keep_out = [_Box(70.0, 100.0)] + [(s, 1.0) for s in starts]
    centers, radii = random_obstacles(rng, obstacles, (0, 100, 0, 100), (2.0, 4.0), keep_out)
    return World2D(0.0, 100.0, 0.0, 100.0, centers, radii), starts


def sampled_clearance(world: World2D, path: np.ndarray, per_segment: int = 50) -> float:
    """Smallest obstacle clearance over points sampled densely along a polyline.

    Deliberately independent of World2D's closed-form test: brute-force distances.
    """
    path = np.asarray(path, dtype=float)
    t = np.linspace(0.0, 1.0, per_segment)[:, None, None]
    points = (path[:-1][None] + t * (path[1:] - path[:-1])[None]).reshape(-1, 2)
    points = np.vstack([points, path])
    d = np.sqrt(((points[:, None, :] - world.centers_m[None, :, :]) ** 2).sum(axis=2))
    return float((d - world.radii_m[None, :]).min())


def inside_zone(world: World2D, path: np.ndarray) -> bool:
    p = np.asarray(path)
    return bool(
        np.all(p[:, 0] >= world.x_min_m)
        and np.all(p[:, 0] <= world.x_max_m)
        and np.all(p[:, 1] >= world.y_min_m)
        and np.all(p[:, 1] <= world.y_max_m)
    )
