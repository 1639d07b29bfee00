"""The improved APF of Section II-B for all robots at once (eqs. 4-11, perturbation eqs. 6-7).

Pure: numpy arrays in, arrays out. Internally a 2-D point is a complex number (x + iy), so a
difference is one operation and ``abs`` is its length.
Lengths are divided by ``params.length_unit_m`` before the equations are evaluated (see
:mod:`rrtapf_flight.params.apf`); the forces returned are in paper force units.

Distances to obstacles and to other robots are measured surface to surface: centre distance
minus the obstacle's radius and ``robot_radius_m`` (minus twice ``robot_radius_m`` between
robots), clamped to at least ``min_distance_m``. Obstacles and the other robots are handled as
one list of K = M + N "others". Three evaluations give the same forces, chosen by the number of
(robot, other) pairs (:attr:`ApfWorkspace.path`): a small scene robot by robot in plain Python
(:mod:`rrtapf_flight.apf.scalar`: numpy's cost per call would dominate), a medium one as one
pass over the dense (N, K) pairs, a large one only over the pairs within the influence or
sensing distance, found with k-d trees, so that its cost grows with the pairs that push and
not with N (M + N).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from rrtapf_flight.apf.scalar import SCALAR_MAX_PAIRS, scalar_forces
from rrtapf_flight.params.apf import ApfParams

_TINY = 1e-12
DENSE_MAX_PAIRS = 16384
"""Scenes with at most this many (robot, other) pairs are evaluated densely."""


@dataclass(frozen=True)
class ApfForces:
    """Forces on N robots, each (N, 2), in paper force units.

    ``total = attractive + repulsive_obstacles + repulsive_robots + perturbation`` (eq. 11 plus
    eqs. 6-7); ``unperturbed_norm`` is ``|total - perturbation|`` and ``at_equilibrium`` compares
    it (never the perturbed force) with the equilibrium threshold.
    """

    total: np.ndarray
    attractive: np.ndarray
    repulsive_obstacles: np.ndarray
    repulsive_robots: np.ndarray
    perturbation: np.ndarray
    unperturbed_norm: np.ndarray
    at_equilibrium: np.ndarray


def as_complex(points: np.ndarray) -> np.ndarray:
    """(K, 2) float points as a (K,) complex array (a view when possible)."""
    if points.dtype != np.float64 or not points.flags.c_contiguous or points.ndim != 2:
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    return points.view(np.complex128).reshape(-1)


def as_xy(values: np.ndarray) -> np.ndarray:
    """(K,) complex values as a (K, 2) float array (a view)."""
    return values.view(np.float64).reshape(-1, 2)


def in_box_mask(
    positions_m: np.ndarray, x_min_m: float, x_max_m: float, y_min_m: float, y_max_m: float
) -> np.ndarray:
    """(N,) bool: which robots are inside the axis-aligned box (the safe zone)."""
    x = positions_m[:, 0]
    y = positions_m[:, 1]
    return (x >= x_min_m) & (x <= x_max_m) & (y >= y_min_m) & (y <= y_max_m)


class ApfWorkspace:
    """Per-scene constants of :func:`apf_step` (N robots, these obstacle radii, these params).

    Built once by the caller and passed to every step; :func:`apf_step` builds a fresh one when
    none is given or it does not match (different N, radii array object or params). The radii
    array is treated as immutable.
    """

    def __init__(self, n_robots: int, obstacle_radii_m: np.ndarray, params: ApfParams) -> None:
        u = params.length_unit_m
        m = int(obstacle_radii_m.shape[0])
        self.n_robots = n_robots
        self.radii_ref = obstacle_radii_m
        self.params = params
        self.m_obstacles = m
        rr = params.robot_radius_m / u
        rho0 = params.influence_m / u
        sensing = params.sensing_range_m / u
        self.offset = np.concatenate(
            [np.asarray(obstacle_radii_m, dtype=np.float64) / u + rr, np.full(n_robots, 2 * rr)]
        )
        """Per other: what is subtracted from the centre distance (radius + robot radius)."""
        self.inv_influence = np.concatenate(
            [np.full(m, 1.0 / rho0), np.full(n_robots, 1.0 / sensing)]
        )
        limit = self.offset + np.concatenate([np.full(m, rho0), np.full(n_robots, sensing)])
        indicator = np.zeros((m + n_robots, 2))
        indicator[:m, 0] = 1.0
        indicator[m:, 1] = 1.0
        self.indicator = indicator
        self.indicator_c = indicator.astype(np.complex128)
        self.self_rows = np.arange(n_robots)
        self.self_cols = m + self.self_rows
        self.attraction_lut = np.array([params.k_att, params.k_att * params.safe_attraction_factor])
        """K_att outside / inside the safe zone, indexed by the safe-zone mask."""
        self.attraction_d_lut = self.attraction_lut * (params.distance_factor_m / u)
        """K_att d (eq. 5's conical magnitude) outside / inside the safe zone."""
        self.obstacle_lut = np.array([params.eta, 0.0])
        """eta outside the safe zone; obstacle repulsion is ignored inside."""
        self.robot_lut = np.array(
            [params.eta_robot, params.eta_robot * params.safe_robot_repulsion_factor]
        )
        pairs = n_robots * (m + n_robots)
        self.path = (
            "scalar"
            if pairs <= SCALAR_MAX_PAIRS
            else "dense"
            if pairs <= DENSE_MAX_PAIRS
            else "sparse"
        )
        """Which evaluation :func:`apf_step` uses: ``scalar`` (pure Python,
        :mod:`rrtapf_flight.apf.scalar`), ``dense`` (every pair at once) or ``sparse`` (only
        the pairs within reach). All give the same forces; the choice is speed only."""
        goal_factor = u / params.goal_scale_m if params.goal_distance == "final_scaled" else 1.0
        self.goal_term_factor = goal_factor if params.goal_gradient == "exact" else 1.0
        """What multiplies eq. 9's unit vector a2: d rho_g / d|q - q_g| for the exact gradient
        of eq. 8, 1 as printed."""
        self.scalar_constants = (
            params.distance_factor_m / u,
            self.attraction_d_lut.tolist(),
            self.obstacle_lut.tolist(),
            self.robot_lut.tolist(),
            params.goal_distance,
            goal_factor,
            float(params.n),
            0.5 * params.n,
            params.robot_repulsion == "eq9",
            self.goal_term_factor,
        )
        self.offset_list = self.offset.tolist()
        self.inv_influence_list = self.inv_influence.tolist()
        self.obstacle_limit = float(limit[:m].max()) if m else 0.0
        """The farthest centre distance at which an obstacle still pushes (eq. 10)."""
        self.robot_limit = 2 * rr + sensing
        """The farthest centre distance at which another robot still pushes."""

    def matches(self, n_robots: int, obstacle_radii_m: np.ndarray, params: ApfParams) -> bool:
        return (
            self.n_robots == n_robots
            and self.radii_ref is obstacle_radii_m
            and self.params is params
        )


def _repulsion_sums(
    p: np.ndarray,
    others: np.ndarray,
    ws: ApfWorkspace,
    rho_min: float,
    safe: np.ndarray,
    zero_self: bool,
    robots_apart: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Sums of eq. 9's two terms over obstacles (column 0) and robots (column 1).

    Returns ``(S1, S2)``, each (N, 2): ``S1[i, k] = sum_j A_ij / rho_ij^2 * a1_ij`` (complex,
    a1 the unit vector from other j to robot i) and ``S2[i, k] = sum_j A_ij^2`` with
    ``A = 1/rho - 1/rho_0`` for ``rho <= rho_0`` and 0 beyond (eq. 10), j over the obstacles
    (k = 0) or the other robots (k = 1). The large-scene path skips obstacle pairs of robots in
    the safe zone (``safe`` True); the dense path leaves that to the caller. A robot's pair
    with itself adds nothing to S1 (its a1 is 0) and, with ``zero_self``, nothing to S2.
    ``robots_apart``: the robot columns of ``others`` are not ``p`` (the robots repel from
    other positions, e.g. measured ones): every self pair is dropped, and large scenes pair
    each robot with the others' positions, not with ``p``.
    """
    if ws.path != "sparse":
        return _dense_repulsion_sums(p, others, ws, rho_min, zero_self)
    return _sparse_repulsion_sums(p, others, ws, rho_min, safe, robots_apart)


def _dense_repulsion_sums(
    p: np.ndarray, others: np.ndarray, ws: ApfWorkspace, rho_min: float, zero_self: bool
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_repulsion_sums` over every (robot, other) pair: one (N, M + N) matrix."""
    delta = p[:, None] - others
    dc = np.abs(delta)
    rho = dc - ws.offset
    np.maximum(rho, rho_min, out=rho)
    a = np.reciprocal(rho)
    a -= ws.inv_influence
    np.maximum(a, 0.0, out=a)
    if zero_self:
        a[ws.self_rows, ws.self_cols] = 0.0
    np.maximum(dc, _TINY, out=dc)
    rho *= rho
    rho *= dc
    np.divide(a, rho, out=rho)
    s1 = np.dot(rho * delta, ws.indicator_c)
    a *= a
    s2 = np.dot(a, ws.indicator)
    return s1, s2


def _sparse_repulsion_sums(
    p: np.ndarray,
    others: np.ndarray,
    ws: ApfWorkspace,
    rho_min: float,
    safe: np.ndarray,
    robots_apart: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_repulsion_sums` over the pairs within reach only, found with k-d trees (scipy's
    cKDTree), so that the cost grows with the pairs that push, not with N (M + N)."""
    n = p.shape[0]
    m = ws.m_obstacles
    xy = np.column_stack((p.real, p.imag))
    tree = cKDTree(xy)
    s1 = np.zeros((2, n), dtype=np.complex128)
    s2 = np.zeros((2, n))
    if m:
        near = tree.sparse_distance_matrix(
            cKDTree(np.column_stack((others.real[:m], others.imag[:m]))),
            ws.obstacle_limit,
            output_type="ndarray",
        )
        near = near[~safe[near["i"]]]
        _accumulate(
            near["i"],
            p[near["i"]] - others[near["j"]],
            near["v"],
            ws.offset[near["j"]],
            ws.inv_influence[near["j"]],
            rho_min,
            s1[0],
            s2[0],
        )
    if robots_apart:  # each robot against the others' given positions, its own left out
        robots = others[m:]
        near = tree.sparse_distance_matrix(
            cKDTree(np.column_stack((robots.real, robots.imag))),
            ws.robot_limit,
            output_type="ndarray",
        )
        near = near[near["i"] != near["j"]]
        rows, delta, dc = near["i"], p[near["i"]] - robots[near["j"]], near["v"]
    else:  # each pair of robots once, both ways
        pairs = tree.query_pairs(ws.robot_limit, output_type="ndarray")
        if not pairs.size:
            return s1.T, s2.T
        i, j = pairs[:, 0], pairs[:, 1]
        half = p[i] - p[j]
        rows, delta = np.concatenate((i, j)), np.concatenate((half, -half))
        dc = np.tile(np.abs(half), 2)
    _accumulate(rows, delta, dc, ws.offset[m], ws.inv_influence[m], rho_min, s1[1], s2[1])
    return s1.T, s2.T


def _accumulate(
    rows: np.ndarray,
    delta: np.ndarray,
    dc: np.ndarray,
    offset,
    inv_influence,
    rho_min: float,
    s1: np.ndarray,
    s2: np.ndarray,
) -> None:
    """Adds eq. 9's two pair terms (see :func:`_repulsion_sums`) of each pair to its row."""
    rho = dc - offset
    np.maximum(rho, rho_min, out=rho)
    a = np.reciprocal(rho)
    a -= inv_influence
    np.maximum(a, 0.0, out=a)
    dc = np.maximum(dc, _TINY)
    rho *= rho
    rho *= dc
    w1 = np.divide(a, rho, out=rho) * delta
    n = s1.shape[0]
    s1 += np.bincount(rows, w1.real, n) + 1j * np.bincount(rows, w1.imag, n)
    s2 += np.bincount(rows, a * a, n)


def apf_step(
    positions_m: np.ndarray,
    local_goals_m: np.ndarray,
    final_goal_m: np.ndarray,
    obstacle_centers_m: np.ndarray,
    obstacle_radii_m: np.ndarray,
    in_safe_zone: np.ndarray,
    params: ApfParams,
    rng: np.random.Generator | None = None,
    workspace: ApfWorkspace | None = None,
    robot_positions_m: np.ndarray | None = None,
) -> ApfForces:
    """Forces on all N robots: eq. 5 + eqs. 9-10 per obstacle and neighbour = eq. 11, + 6-7.

    :param positions_m: (N, 2) robot positions.
    :param local_goals_m: (N, 2) local goals (look-ahead points on each robot's smoothed path).
    :param final_goal_m: (2,) the common goal q_g.
    :param obstacle_centers_m: (M, 2) obstacle centres; ``obstacle_radii_m`` (M,) their radii.
    :param in_safe_zone: (N,) bool; inside, obstacle repulsion is ignored, attraction is scaled
        by ``safe_attraction_factor`` and robot repulsion by ``safe_robot_repulsion_factor``.
    :param rng: draws rand() of eqs. 6-7 as one (N, 2) array per call whenever the schedule is
        not "never" (so the stream does not depend on the state); None: no perturbation.
    :param workspace: per-scene constants (:class:`ApfWorkspace`); pass one to save time.
    :param robot_positions_m: (N, 2) where each robot repels the others *from* (default:
        ``positions_m``); the forces are still evaluated at ``positions_m``. A flight evaluates
        the APF at each UAV's reference and may let the others see its measured pose.
    """
    n_robots = positions_m.shape[0]
    ws = workspace
    if ws is None or not ws.matches(n_robots, obstacle_radii_m, params):
        ws = ApfWorkspace(n_robots, obstacle_radii_m, params)
    step = _scalar_step if ws.path == "scalar" else _vector_step
    return step(
        positions_m,
        local_goals_m,
        final_goal_m,
        obstacle_centers_m,
        in_safe_zone,
        params,
        rng,
        ws,
        robot_positions_m,
    )


def _vector_step(
    positions_m: np.ndarray,
    local_goals_m: np.ndarray,
    final_goal_m: np.ndarray,
    obstacle_centers_m: np.ndarray,
    in_safe_zone: np.ndarray,
    params: ApfParams,
    rng: np.random.Generator | None,
    ws: ApfWorkspace,
    robot_positions_m: np.ndarray | None,
) -> ApfForces:
    """The dense and sparse paths of :func:`apf_step`: positions as complex numbers in the
    APF's length unit, eq. 5, then eq. 9's goal terms and repulsion sums, then eq. 11."""
    u = params.length_unit_m
    p = as_complex(positions_m)
    lg = as_complex(local_goals_m)
    centers = as_complex(obstacle_centers_m)
    goal = complex(final_goal_m[0], final_goal_m[1])
    if u != 1.0:
        inv_u = 1.0 / u
        p = p * inv_u
        lg = lg * inv_u
        centers = centers * inv_u
        goal = goal * inv_u
    safe = np.asarray(in_safe_zone, dtype=bool)
    safe_index = safe.view(np.int8)
    e = lg - p
    dist_local = np.abs(e)
    f_att = _attraction(
        e, dist_local, ws.attraction_d_lut[safe_index], params.distance_factor_m / u
    )
    rho_g, a2, rho_g_n1 = _goal_terms(p, lg, goal, dist_local, params, ws, u)
    apart = robot_positions_m is not None
    robots = p if not apart else as_complex(robot_positions_m) * (1.0 / u)
    others = np.concatenate((centers, robots))
    eq9_robots = params.robot_repulsion == "eq9"
    s1, s2 = _repulsion_sums(
        p, others, ws, params.min_distance_m / u, safe, eq9_robots or apart, apart
    )
    half_n = 0.5 * params.n
    # eq. 9 = eta rho_g^(n-1) (rho_g S1 + n/2 S2 a2); zero in the safe zone.
    f_obs = rho_g * s1[:, 0]
    f_obs += (half_n * s2[:, 0]) * a2
    f_obs *= ws.obstacle_lut[safe_index] * rho_g_n1
    gain = ws.robot_lut[safe_index]
    if eq9_robots:
        f_rob = rho_g * s1[:, 1]
        f_rob += (half_n * s2[:, 1]) * a2
        f_rob *= gain * rho_g_n1
    else:
        f_rob = gain * s1[:, 1]
    unperturbed = f_att + f_obs
    unperturbed += f_rob
    return _finish(unperturbed, f_att, f_obs, f_rob, safe, params, rng)


def _attraction(e: np.ndarray, dist_local: np.ndarray, k_att_d: np.ndarray, d: float) -> np.ndarray:
    """Eq. 5, the gradient of eq. 4: K_att (q_g - q) within d, d K_att (q_g - q)/||q - q_g||
    beyond; ``e`` = local goal - q, ``k_att_d`` = K_att d per robot (scaled in the safe
    zone)."""
    scale = np.maximum(dist_local, d)
    np.divide(k_att_d, scale, out=scale)
    return scale * e


def _goal_terms(
    p: np.ndarray,
    lg: np.ndarray,
    goal: complex,
    dist_local: np.ndarray,
    params: ApfParams,
    ws: ApfWorkspace,
    u: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | float]:
    """rho(q, q_g) of eqs. 8-9, a2 (the unit vector towards the goal it measures, times
    d rho_g / d|q - q_g| for the exact gradient of eq. 8) and rho_g^(n-1), per robot."""
    if params.goal_distance == "local":
        to_goal = lg - p
        dist_goal = dist_local
        rho_g = dist_goal
    else:
        to_goal = goal - p
        dist_goal = np.abs(to_goal)
        rho_g = (
            dist_goal * (u / params.goal_scale_m)
            if params.goal_distance == "final_scaled"
            else dist_goal
        )
    a2 = to_goal / np.maximum(dist_goal, _TINY)
    if ws.goal_term_factor != 1.0:
        a2 = a2 * ws.goal_term_factor
    nn = params.n
    rho_g_n1 = rho_g if nn == 2.0 else rho_g ** (nn - 1.0)
    return rho_g, a2, rho_g_n1


def _finish(
    unperturbed: np.ndarray,
    f_att: np.ndarray,
    f_obs: np.ndarray,
    f_rob: np.ndarray,
    safe: np.ndarray,
    params: ApfParams,
    rng: np.random.Generator | None,
) -> ApfForces:
    """Equilibrium test on the unperturbed force, then eqs. 6-7's perturbation (complex (N,)
    arrays in); the same for every path of :func:`apf_step`."""
    n_robots = unperturbed.shape[0]
    norm = np.abs(unperturbed)
    at_eq = norm < params.equilibrium_threshold
    schedule = params.perturbation
    if rng is not None and schedule != "never":
        rand = rng.random((n_robots, 2))
        rand -= 0.5
        rand *= params.perturbation_amplitude
        f_pert = rand.view(np.complex128).ravel()
        if schedule == "when_stuck":
            f_pert *= at_eq & ~safe
        total = unperturbed + f_pert
    else:
        f_pert = np.zeros(n_robots, dtype=np.complex128)
        total = unperturbed
    return ApfForces(
        total=as_xy(total),
        attractive=as_xy(f_att),
        repulsive_obstacles=as_xy(f_obs),
        repulsive_robots=as_xy(f_rob),
        perturbation=as_xy(f_pert),
        unperturbed_norm=norm,
        at_equilibrium=at_eq,
    )


def _complex_list(points: np.ndarray, inv_u: float) -> list[complex]:
    return [complex(x * inv_u, y * inv_u) for x, y in np.asarray(points).tolist()]


def _scalar_step(
    positions_m: np.ndarray,
    local_goals_m: np.ndarray,
    final_goal_m: np.ndarray,
    obstacle_centers_m: np.ndarray,
    in_safe_zone: np.ndarray,
    params: ApfParams,
    rng: np.random.Generator | None,
    ws: ApfWorkspace,
    robot_positions_m: np.ndarray | None = None,
) -> ApfForces:
    """:func:`apf_step` for a small scene, through :func:`scalar_forces` (same results)."""
    inv_u = 1.0 / params.length_unit_m
    safe = np.asarray(in_safe_zone, dtype=bool)
    gx, gy = np.asarray(final_goal_m, dtype=np.float64).tolist()
    total, f_att, f_obs, f_rob = scalar_forces(
        _complex_list(positions_m, inv_u),
        _complex_list(local_goals_m, inv_u),
        complex(gx * inv_u, gy * inv_u),
        _complex_list(obstacle_centers_m, inv_u),
        ws.offset_list,
        ws.inv_influence_list,
        safe.tolist(),
        params.min_distance_m * inv_u,
        ws.scalar_constants,
        None if robot_positions_m is None else _complex_list(robot_positions_m, inv_u),
    )
    n = len(total)
    rows = np.array(total + f_att + f_obs + f_rob, dtype=np.complex128).reshape(4, n)
    return _finish(rows[0], rows[1], rows[2], rows[3], safe, params, rng)
