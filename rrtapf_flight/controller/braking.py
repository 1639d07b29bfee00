"""Never close on a moving obstacle faster than the reference can stop: a speed cap towards
every tracked obstacle that moves, applied to the APF's desired velocity.

Not from the paper, whose robots have no inertia: a UAV's reference is limited in
acceleration (``control.max_accel``), and eq. 9's repulsion only grows large a few
centimetres from the obstacle (it goes as 1/rho^2 in the paper's length unit). Against a
fixed pole that is enough, the path keeps its clearance; against an obstacle coming at the
UAV (a walker, a cart) it is not: a reference at 0.6 m/s needs 0.18 m to stop at 1 m/s^2 and
the obstacle keeps coming meanwhile (issue 9's dynamic swarm: UAVs struck head-on while the
APF pushed too late). So, for each UAV and each moving obstacle, with ``u`` the unit vector
from the UAV's reference towards the obstacle, ``d`` the gap between the obstacle's surface
and the UAV's APF disc (``apf.robot_radius``) and ``s = -w . u`` the obstacle's own speed
towards the UAV (``w`` its measured velocity)::

    v . u  <=  sqrt(2 a max(d, 0)) - s

with ``a`` = ``control.moving_obstacle_brake``: the closing speed of the two never exceeds
what braking at ``a`` takes back within the gap; with no gap left (``d <= 0``) the
reference backs away at the obstacle's speed. The excess is taken off along ``u`` only: the
velocity across stays, so the UAV still slips round the obstacle. ``a`` below the
reference's own ``max_accel`` leaves it room to follow the braking curve.

Pure: arrays in, arrays out.
"""

from __future__ import annotations

import math

import numpy as np


def brake_for_moving_obstacles(
    desired_mps: np.ndarray,
    positions_m: np.ndarray,
    centers_m: np.ndarray,
    radii_m: np.ndarray,
    velocities_mps: np.ndarray,
    keep_out_m: float,
    brake_mps2: float,
    max_speed_mps: float,
) -> np.ndarray:
    """The (N, 2) desired velocities of the UAVs at the (N, 2) ``positions_m``, capped
    towards each of the (K, 2) moving obstacles (radii (K,), velocities (K, 2)) so that
    the closing speed can be braked away at ``brake_mps2`` before the gap between the
    obstacle's surface and a disc of ``keep_out_m`` round the UAV closes (module doc). A
    velocity pushed over ``max_speed_mps`` by backing away keeps its component along ``u``
    and gives up speed across. The obstacles are taken one after another; with K = 0 the
    input comes back unchanged."""
    out = np.array(desired_mps, dtype=float)
    positions = np.asarray(positions_m, dtype=float)
    for center, radius, velocity in zip(
        np.asarray(centers_m, dtype=float),
        np.asarray(radii_m, dtype=float),
        np.asarray(velocities_mps, dtype=float),
        strict=True,
    ):
        towards = center - positions
        distance = np.hypot(towards[:, 0], towards[:, 1])
        closing_at_most = max_speed_mps + math.hypot(velocity[0], velocity[1])
        if distance.min() >= radius + keep_out_m + closing_at_most**2 / (2.0 * brake_mps2):
            continue  # nobody near enough for the cap to bind
        unit = towards / np.maximum(distance, 1e-9)[:, None]
        gap = np.maximum(distance - radius - keep_out_m, 0.0)
        obstacle_closing = -(unit @ velocity)
        cap = np.sqrt(2.0 * brake_mps2 * gap) - obstacle_closing
        excess = np.einsum("ij,ij->i", out, unit) - cap
        excess = np.where(distance > 0.0, np.maximum(excess, 0.0), 0.0)
        out -= excess[:, None] * unit
        over = np.einsum("ij,ij->i", out, out) > max_speed_mps * max_speed_mps
        if over.any():
            along = np.einsum("ij,ij->i", out[over], unit[over])
            along = np.clip(along, -max_speed_mps, max_speed_mps)
            across = out[over] - along[:, None] * unit[over]
            room = np.sqrt(max_speed_mps * max_speed_mps - along * along)
            norm = np.hypot(across[:, 0], across[:, 1])
            across *= (room / np.maximum(norm, room))[:, None]
            out[over] = along[:, None] * unit[over] + across
    return out
