"""Never close on an obstacle faster than the reference can stop: a speed cap towards every
obstacle near enough to matter, applied to the APF's desired velocity.

Not from the paper, whose robots have no inertia: a UAV's reference is limited in
acceleration (``control.max_accel``), and eq. 9's repulsion only grows large a few
centimetres from the obstacle (it goes as 1/rho^2 in the paper's length unit). Against an
obstacle coming at the UAV (a walker, a cart) that is too late: a reference at 0.6 m/s
needs 0.18 m to stop at 1 m/s^2 and the obstacle keeps coming meanwhile (issue 9's dynamic
swarm: UAVs struck head-on while the APF pushed too late). Against a fixed pole it is late
too when the path turns round the pole at speed: the reference overshoots the turn and the
repulsion takes it back only centimetres from the surface (the dynamic swarm, seed 0: cf3
came to 9.5 cm of a pole's surface, edge 3 cm, and the clearance monitor landed it). So,
for each UAV and each obstacle, with ``u`` the unit vector from the UAV's reference towards
the obstacle, ``d`` the gap between the obstacle's surface and a keep-out disc round the
reference, and ``s = -w . u`` the obstacle's own speed towards the UAV (``w`` its measured
velocity, zero for a fixed one)::

    v . u  <=  sqrt(2 a max(d, 0)) - s

with ``a`` the braking rate (``control.moving_obstacle_brake`` for tracked obstacles that
move, ``control.fixed_obstacle_brake`` for the others): the closing speed never exceeds what
braking at ``a`` takes back within the gap; with no gap left (``d <= 0``) the reference does
not close at all, and backs away at a moving obstacle's speed. ``a`` below the reference's
own ``max_accel`` leaves it room to follow the braking curve.

Each cap is a half-plane of velocities; a UAV near several obstacles (between a pole and a
cart coming at it) gets the velocity nearest the desired one inside all of them, so that
backing away from the cart never drives it into the pole: it slips out sideways. Where no
velocity keeps every cap (squeezed between obstacles closing from both sides, or one closing
faster than ``max_speed``), the least violation wins, the moving obstacles' caps first
(:func:`nearest_within_caps`). The speed limit is kept throughout.

Pure: arrays in, arrays out.
"""

from __future__ import annotations

import itertools

import numpy as np

_TOLERANCE_MPS = 1e-12


def brake_for_obstacles(
    desired_mps: np.ndarray,
    positions_m: np.ndarray,
    centers_m: np.ndarray,
    radii_m: np.ndarray,
    velocities_mps: np.ndarray,
    keep_out_m: float | np.ndarray,
    brake_mps2: float | np.ndarray,
    max_speed_mps: float,
) -> np.ndarray:
    """The (N, 2) desired velocities of the UAVs at the (N, 2) ``positions_m``, capped
    towards each of the (K, 2) obstacles (radii (K,), velocities (K, 2), zero for a fixed
    one) so that the closing speed can be braked away at ``brake_mps2`` (scalar or (K,);
    an obstacle with 0 is not capped) before the gap between the obstacle's surface and a disc
    of ``keep_out_m`` (scalar or (K,)) round the UAV closes (module doc). A velocity within
    every cap comes back unchanged; with K = 0 the input comes back unchanged."""
    out = np.array(desired_mps, dtype=float)
    centers = np.asarray(centers_m, dtype=float).reshape(-1, 2)
    count = len(centers)
    brake = np.broadcast_to(np.asarray(brake_mps2, dtype=float), (count,))
    capped = brake > 0.0
    if not capped.any() or not len(out):
        return out
    centers = centers[capped]
    radii = np.asarray(radii_m, dtype=float).reshape(-1)[capped]
    velocity = np.asarray(velocities_mps, dtype=float).reshape(-1, 2)[capped]
    keep = np.broadcast_to(np.asarray(keep_out_m, dtype=float), (count,))[capped]
    brake = brake[capped]
    positions = np.asarray(positions_m, dtype=float)
    towards = centers[None, :, :] - positions[:, None, :]
    distance = np.hypot(towards[..., 0], towards[..., 1])
    obstacle_speed = np.hypot(velocity[:, 0], velocity[:, 1])
    reach = radii + keep + (max_speed_mps + obstacle_speed) ** 2 / (2.0 * brake)
    near = (distance < reach) & (distance > 0.0)
    if not near.any():
        return out  # nobody near enough for a cap to bind
    unit = towards / np.maximum(distance, 1e-9)[..., None]
    gap = np.maximum(distance - radii - keep, 0.0)
    cap = np.sqrt(2.0 * brake * gap) + np.einsum("nkj,kj->nk", unit, velocity)
    along = np.einsum("nkj,nj->nk", unit, out)
    moving = obstacle_speed > 0.0
    for i in np.flatnonzero((near & (along > cap + _TOLERANCE_MPS)).any(axis=1)):
        rows = near[i]
        out[i] = nearest_within_caps(
            out[i], unit[i, rows], cap[i, rows], moving[rows], max_speed_mps
        )
    return out


def nearest_within_caps(
    desired_mps: np.ndarray,
    normals: np.ndarray,
    bounds_mps: np.ndarray,
    hard: np.ndarray,
    max_speed_mps: float,
) -> np.ndarray:
    """The velocity nearest ``desired_mps`` (2,) with ``normals[j] . v <= bounds_mps[j]`` for
    every j (unit normals (J, 2)) and a speed of at most ``max_speed_mps``: a 2-D convex
    problem, solved exactly (:func:`_nearest_feasible`) over an active set that starts with
    the caps the desired velocity breaks and grows by those the answer breaks (the answer
    over a subset that keeps every cap is the answer over all).

    Where no velocity keeps every cap, the caps marked ``hard`` (moving obstacles) are
    relaxed first by the least common slack that makes them possible together (an obstacle
    closing faster than ``max_speed``: full speed away from it; two closing from opposite
    sides: the velocity between them), then the others by the least slack that fits with
    those: the least violated, hard before soft."""
    desired = np.asarray(desired_mps, dtype=float)
    normals = np.asarray(normals, dtype=float)
    bounds = np.asarray(bounds_mps, dtype=float)
    found = _nearest_on_active_set(desired, normals, bounds, max_speed_mps)
    if found is not None:
        return found
    hard = np.asarray(hard, dtype=bool)
    hard_bounds = bounds[hard] + _least_slack(
        desired, normals[hard], bounds[hard], normals[:0], bounds[:0], max_speed_mps
    )
    soft_bounds = bounds[~hard] + _least_slack(
        desired, normals[~hard], bounds[~hard], normals[hard], hard_bounds, max_speed_mps
    )
    relaxed = np.empty_like(bounds)
    relaxed[hard], relaxed[~hard] = hard_bounds, soft_bounds
    found = _nearest_feasible(desired, normals, relaxed, max_speed_mps)
    assert found is not None, "the least slack always leaves a velocity"
    return found


def _nearest_on_active_set(
    desired: np.ndarray, normals: np.ndarray, bounds: np.ndarray, max_speed_mps: float
) -> np.ndarray | None:
    active = normals @ desired > bounds + _TOLERANCE_MPS
    while True:
        found = _nearest_feasible(desired, normals[active], bounds[active], max_speed_mps)
        if found is None:
            return None
        broken = (normals @ found > bounds + 1e-9) & ~active
        if not broken.any():
            return found
        active |= broken


def _least_slack(
    desired: np.ndarray,
    normals: np.ndarray,
    bounds: np.ndarray,
    kept_normals: np.ndarray,
    kept_bounds: np.ndarray,
    max_speed_mps: float,
) -> float:
    """The least ``t >= 0`` for which the caps ``bounds + t`` and the kept caps leave a
    velocity within the speed limit (bisection; the kept caps must leave one: standing
    still keeps any cap relaxed to 0)."""
    if not len(bounds):
        return 0.0

    def possible(t: float) -> bool:
        return (
            _nearest_feasible(
                desired,
                np.concatenate([normals, kept_normals]),
                np.concatenate([bounds + t, kept_bounds]),
                max_speed_mps,
            )
            is not None
        )

    if possible(0.0):
        return 0.0
    low, high = 0.0, 2.0 * max_speed_mps + max(0.0, -float(bounds.min()))
    while not possible(high):
        high *= 2.0
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if possible(middle) else (middle, high)
    return high


def _nearest_feasible(
    desired: np.ndarray, normals: np.ndarray, bounds: np.ndarray, max_speed_mps: float
) -> np.ndarray | None:
    speed = float(np.hypot(desired[0], desired[1]))
    within_speed = desired * (max_speed_mps / max(speed, max_speed_mps))
    if not len(bounds):
        return within_speed
    candidates = [desired, within_speed]
    for normal, bound in zip(normals, bounds, strict=True):
        candidates.append(desired - (float(normal @ desired) - bound) * normal)
        if abs(bound) <= max_speed_mps:  # where the cap's line crosses the speed circle
            tangent = np.array([-normal[1], normal[0]])
            half_chord = np.sqrt(max_speed_mps**2 - bound**2)
            candidates.append(bound * normal + half_chord * tangent)
            candidates.append(bound * normal - half_chord * tangent)
    for a, b in itertools.combinations(range(len(bounds)), 2):
        matrix = normals[[a, b]]
        if abs(np.linalg.det(matrix)) > 1e-9:  # parallel caps have no corner
            candidates.append(np.linalg.solve(matrix, bounds[[a, b]]))
    points = np.array(candidates)
    inside = np.all(points @ normals.T <= bounds + 1e-9, axis=1)
    inside &= np.einsum("ij,ij->i", points, points) <= max_speed_mps**2 * (1.0 + 1e-9)
    if not inside.any():
        return None
    points = points[inside]
    return points[int(np.argmin(np.einsum("ij,ij->i", points - desired, points - desired)))]
