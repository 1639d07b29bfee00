"""RRT-Connect (Kuffner and LaValle, ICRA 2000): two trees, one from the start and one from the
goal, that take turns to grow towards a sample and to connect to the other's newest node.

``planner.algorithm: rrt-connect``. The paper uses the plain RRT (:mod:`rrtapf_flight.planning.rrt`,
the default); this bidirectional variant finds a path in far fewer iterations on cluttered
maps, which is what a re-plan in flight needs. Each iteration draws one uniform sample from the
flight zone (no goal bias: the goal tree plays that part), EXTENDs the active tree one step
``step_m`` towards it (eq. 1 from the nearest node, eq. 2), and if that worked CONNECTs the other
tree to the new node by repeated steps until it reaches it or an obstacle stops it; then the
trees swap roles. Every edge keeps ``clearance_m`` (exact segment test) and lies in the zone.
The same seed gives the same path.
"""

from __future__ import annotations

import math

import numpy as np

from rrtapf_flight.params.planning import RrtParams
from rrtapf_flight.planning.broadphase import ShortMotionChecker
from rrtapf_flight.planning.rrt import _DRAW_BLOCK, PlannerStatus, RrtResult, _Tree, problem
from rrtapf_flight.planning.world import World2D

_NOT_YET = -math.inf
"""The clearance bound of a node a connect added, until an extension from it needs one."""


def plan_rrt_connect(
    start_m: np.ndarray,
    goal_m: np.ndarray,
    world: World2D,
    params: RrtParams,
    rng: np.random.Generator,
) -> RrtResult:
    """A path from ``start_m`` to ``goal_m`` grown from both ends; the status says what
    happened (never raises for "no path"). ``nodes_m`` / ``parents``: the start tree, then the
    goal tree (its root, the goal, has parent -1 too)."""
    sx, sy, gx, gy, margin, step = problem(start_m, goal_m, params)
    budget = max(int(params.max_iterations), 0)
    checks_before = world.counters.segment_checks
    trees = (_Tree(sx, sy), _Tree(gx, gy))
    lower: tuple[list[float], list[float]] = ([], [])
    """Per tree, a lower bound of each node's clearance (exact where computed, minus the
    steps since; clearance is 1-Lipschitz): a step that cannot reach an obstacle needs no
    segment test (as in :mod:`rrtapf_flight.planning.rrt`)."""

    def result(status: PlannerStatus, iterations: int, path: np.ndarray | None = None) -> RrtResult:
        a, b = trees
        nodes = np.concatenate((a.nodes, b.nodes))
        b_parents = b.parents
        parents = np.concatenate((a.parents, np.where(b_parents >= 0, b_parents + a.n, -1)))
        return RrtResult(
            status,
            np.zeros((0, 2)) if path is None else path,
            nodes,
            parents,
            iterations,
            world.counters.segment_checks - checks_before,
        )

    if not world.is_free(np.array([sx, sy]), margin):
        return result(PlannerStatus.INVALID_START, 0)
    if not world.is_free(np.array([gx, gy]), margin):
        return result(PlannerStatus.INVALID_GOAL, 0)
    lower[0].append(float(world.clearance(np.array([[sx, sy]]))[0]))
    lower[1].append(float(world.clearance(np.array([[gx, gy]]))[0]))
    checker = ShortMotionChecker.for_world(world, margin, step)
    distance = math.hypot(gx - sx, gy - sy)
    if distance == 0.0 or (distance <= step and checker.check(sx, sy, gx, gy, distance)[0]):
        return result(
            PlannerStatus.EXACT_SOLUTION,
            0,
            np.array([[sx, sy], [gx, gy]]) if distance else np.array([[sx, sy]]),
        )

    zone = (world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m)
    active = 0
    for b0 in range(0, budget, _DRAW_BLOCK):
        draws = rng.random((min(_DRAW_BLOCK, budget - b0), 2))
        xs = (zone[0] + (zone[1] - zone[0]) * draws[:, 0]).tolist()
        ys = (zone[2] + (zone[3] - zone[2]) * draws[:, 1]).tolist()
        for k in range(len(xs)):
            grown, other = trees[active], trees[1 - active]
            new = _extend(grown, lower[active], xs[k], ys[k], step, checker, zone, margin)
            joint = (
                None
                if new is None
                else _connect(
                    other,
                    lower[1 - active],
                    grown.xs[new],
                    grown.ys[new],
                    step,
                    zone,
                    world,
                    margin,
                )
            )
            if joint is not None:
                start_tree, goal_tree = trees
                joint_start, joint_goal = (new, joint) if active == 0 else (joint, new)
                path = np.concatenate(
                    (_chain(start_tree, joint_start)[::-1], _chain(goal_tree, joint_goal)[1:])
                )
                return result(PlannerStatus.EXACT_SOLUTION, b0 + k + 1, path)
            active = 1 - active
    return result(PlannerStatus.TIMEOUT, budget)


def _extend(
    tree: _Tree,
    lower: list[float],
    qx: float,
    qy: float,
    step: float,
    checker: ShortMotionChecker,
    zone: tuple[float, float, float, float],
    margin: float,
) -> int | None:
    """One step of ``tree`` from its nearest node (eq. 2) towards the sample (eq. 1); the new
    node's index, or None when the step is blocked. Written out in one function: it runs once
    per iteration, and a call costs as much as the arithmetic."""
    near = tree.nearest_one(qx, qy)
    nx = tree.xs[near]
    ny = tree.ys[near]
    dx = qx - nx
    dy = qy - ny
    dist = math.hypot(dx, dy)
    if dist == 0.0:
        return None
    if dist > step:
        scale = step / dist
        px = nx + dx * scale
        py = ny + dy * scale
        length = step
    else:
        px, py, length = qx, qy, dist
    x_lo, x_hi, y_lo, y_hi = zone  # rounding must not leave the (convex) zone
    px = x_lo if px < x_lo else (x_hi if px > x_hi else px)
    py = y_lo if py < y_lo else (y_hi if py > y_hi else py)
    known = lower[near]
    if known == _NOT_YET:  # a node a connect added: its clearance bound, once, when needed
        known = lower[near] = checker.clearance_bound(nx, ny)
    bound = known - length
    if bound < margin:
        free, bound = checker.check(nx, ny, px, py, length)
        if not free:
            return None
    tree.add(px, py, near)
    lower.append(bound)
    return tree.n - 1


def _connect(
    tree: _Tree,
    lower: list[float],
    qx: float,
    qy: float,
    step: float,
    zone: tuple[float, float, float, float],
    world: World2D,
    margin: float,
) -> int | None:
    """Steps of ``tree`` from its nearest node towards (qx, qy) until a node of it is that point
    (its index) or a step is blocked (None). One exact test gives how far the straight line is
    free (:meth:`World2D.segment_free_fraction`); the steps that fit are added at once: the
    nodes that stepping along the line, one test per step, would add."""
    near = tree.nearest_one(qx, qy)
    nx, ny = tree.xs[near], tree.ys[near]
    dx, dy = qx - nx, qy - ny
    dist = math.hypot(dx, dy)
    if dist == 0.0:
        return near  # the node is the point itself
    free = world.segment_free_fraction(nx, ny, qx, qy, margin)
    reached = free >= 1.0
    short_steps = math.ceil(dist / step) - 1  # whole steps before the point
    count = short_steps if reached else min(short_steps, math.floor(free * dist / step))
    x_lo, x_hi, y_lo, y_hi = zone
    for k in range(1, count + 1):
        f = k * step / dist
        px = nx + f * dx
        py = ny + f * dy
        px = x_lo if px < x_lo else (x_hi if px > x_hi else px)  # rounding must not leave it
        py = y_lo if py < y_lo else (y_hi if py > y_hi else py)
        tree.add(px, py, near)
        near = tree.n - 1
    if reached:
        tree.add(qx, qy, near)
        near = tree.n - 1
    lower.extend([_NOT_YET] * (count + reached))
    return near if reached else None


def _chain(tree: _Tree, last: int) -> np.ndarray:
    """Nodes from ``last`` back to the tree's root."""
    parents = tree.parent_list
    chain = [last]
    while parents[chain[-1]] >= 0:
        chain.append(parents[chain[-1]])
    return np.array([(tree.xs[i], tree.ys[i]) for i in chain])
