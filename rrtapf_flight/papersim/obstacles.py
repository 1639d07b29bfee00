"""Moving obstacles of the paper's scenarios: constant velocity, bouncing, never in the safe zone.

The paper says only that the obstacles are dynamic (their positions change between Fig. 2's
snapshots). Here each obstacle keeps a constant speed drawn from the mission's
``obstacle_speed`` range, in a uniformly random direction; it bounces elastically off the flight
zone's walls and off the safe zone's border, so it never enters the safe zone (Section III-A
keeps the safe zone free of obstacles at the start; keeping it free for the whole run is our
reading). Obstacles pass through each other.
"""

from __future__ import annotations

import numpy as np


def random_velocities(
    rng: np.random.Generator, count: int, speed_range_mps: tuple[float, float]
) -> np.ndarray:
    """(count, 2) velocities: uniform speed in the range, uniform heading."""
    speed = rng.uniform(speed_range_mps[0], speed_range_mps[1], count)
    heading = rng.uniform(0.0, 2.0 * np.pi, count)
    return np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=1)


def move_obstacles(
    centers_m: np.ndarray,
    velocities_mps: np.ndarray,
    radii_m: np.ndarray,
    zone_m: tuple[float, float, float, float],
    safe_zone_m: tuple[float, float, float, float],
    dt_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One time step of every obstacle; returns new ``(centers, velocities)`` (inputs unchanged).

    ``zone_m`` and ``safe_zone_m`` are ``(x_min, x_max, y_min, y_max)``. A circle that would
    leave the zone is mirrored back at the wall; one that would touch the safe zone stays where
    it was and has the velocity component(s) towards the safe zone reversed.
    """
    new = centers_m + velocities_mps * dt_s
    vel = velocities_mps.copy()
    lo = np.array([zone_m[0], zone_m[2]])[None, :] + radii_m[:, None]
    hi = np.array([zone_m[1], zone_m[3]])[None, :] - radii_m[:, None]
    below = new < lo
    above = new > hi
    new = np.where(below, 2 * lo - new, new)
    new = np.where(above, 2 * hi - new, new)
    vel = np.where(below | above, -vel, vel)
    bx0, bx1, by0, by1 = safe_zone_m
    gap_x = np.maximum(np.maximum(bx0 - new[:, 0], 0.0), new[:, 0] - bx1)
    gap_y = np.maximum(np.maximum(by0 - new[:, 1], 0.0), new[:, 1] - by1)
    hits = gap_x * gap_x + gap_y * gap_y < radii_m * radii_m
    if hits.any():
        old = centers_m[hits]
        outside_x = (old[:, 0] < bx0) | (old[:, 0] > bx1)
        outside_y = (old[:, 1] < by0) | (old[:, 1] > by1)
        flip = np.stack([outside_x, outside_y], axis=1)
        flip[~(outside_x | outside_y)] = True
        vel[hits] = np.where(flip, -vel[hits], vel[hits])
        new[hits] = old
    return new, vel
