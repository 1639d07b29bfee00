"""The improved APF (eqs. 4-11) for a small scene, one robot and one pair at a time.

For a handful of robots and obstacles, numpy's fixed cost per operation (a few hundred
nanoseconds, some thirty operations a step) outweighs the arithmetic: Python's own floats and
complex numbers do the same work faster. :func:`rrtapf_flight.apf.forces.apf_step` takes this
path when a scene has at most ``SCALAR_MAX_PAIRS`` (robot, other) pairs; it computes what the
array paths compute, term by term in the same order (the tests hold the two to 1e-12).
"""

from __future__ import annotations

from collections.abc import Sequence

SCALAR_MAX_PAIRS = 128
"""Scenes with at most this many (robot, obstacle or other robot) pairs take this path
(measured crossover with the dense numpy path: ``rrtapf bench --only apf``)."""
_TINY = 1e-12


def scalar_forces(
    p: Sequence[complex],
    lg: Sequence[complex],
    goal: complex,
    centers: Sequence[complex],
    offsets: Sequence[float],
    inv_influence: Sequence[float],
    safe: Sequence[bool],
    rho_min: float,
    constants: tuple,
    robots: Sequence[complex] | None = None,
) -> tuple[list[complex], list[complex], list[complex], list[complex]]:
    """(unperturbed, attractive, obstacle repulsion, robot repulsion) per robot, complex.

    ``p``, ``lg``, ``goal``, ``centers``: robots, local goals, the goal and obstacle centres as
    complex numbers, in length units; ``offsets``, ``inv_influence``: per other (obstacles, then
    robots) what the surface distance subtracts and 1/rho_0 (eq. 10's cut-off);
    ``constants``: see :meth:`rrtapf_flight.apf.forces.ApfWorkspace.scalar_constants`;
    ``robots``: where the robots repel from (default ``p``).
    """
    (
        d,
        att_lut,
        obs_lut,
        rob_lut,
        goal_mode,
        goal_factor,
        nn,
        half_n,
        eq9_robots,
        goal_term_factor,
    ) = constants
    m = len(centers)
    others = list(centers) + list(p if robots is None else robots)
    total, attractive, obstacle, robot = [], [], [], []
    for i, q in enumerate(p):
        s = 1 if safe[i] else 0
        e = lg[i] - q
        dist_local = abs(e)
        f_att = (att_lut[s] / (dist_local if dist_local > d else d)) * e  # eq. 5
        if goal_mode == "local":
            to_goal, dist_goal = e, dist_local
            rho_g = dist_goal
        else:
            to_goal = goal - q
            dist_goal = abs(to_goal)
            rho_g = dist_goal * goal_factor
        a2 = to_goal / (dist_goal if dist_goal > _TINY else _TINY)
        if goal_term_factor != 1.0:
            a2 *= goal_term_factor
        rho_g_n1 = rho_g if nn == 2.0 else rho_g ** (nn - 1.0)
        s1o = s1r = 0j
        s2o = s2r = 0.0
        for j in range(0 if not s else m, m + len(p)):
            if j == m + i:
                continue  # a robot's pair with itself adds nothing
            delta = q - others[j]
            dc = abs(delta)
            rho = dc - offsets[j]
            if rho < rho_min:
                rho = rho_min
            a = 1.0 / rho - inv_influence[j]
            if a <= 0.0:
                continue  # eq. 10: beyond the influence (sensing) distance
            w = a / (rho * rho * (dc if dc > _TINY else _TINY))
            if j < m:
                s1o += w * delta
                s2o += a * a
            else:
                s1r += w * delta
                s2r += a * a
        # eq. 9 = eta rho_g^(n-1) (rho_g S1 + n/2 S2 a2), for obstacles and (eq9) robots.
        f_obs = (rho_g * s1o + (half_n * s2o) * a2) * (obs_lut[s] * rho_g_n1)
        gain = rob_lut[s]
        if eq9_robots:
            f_rob = (rho_g * s1r + (half_n * s2r) * a2) * (gain * rho_g_n1)
        else:
            f_rob = gain * s1r
        total.append(f_att + f_obs + f_rob)
        attractive.append(f_att)
        obstacle.append(f_obs)
        robot.append(f_rob)
    return total, attractive, obstacle, robot
