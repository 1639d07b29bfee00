"""RRT of the paper's Section II-A (eqs. 1-2), seeded, with a goal bias and a clearance margin.

The algorithm is the paper's, step by step: start the tree at the robot's position; each
iteration draws a point uniformly from the flight zone (or, with probability ``goal_bias``, the
goal itself), finds the nearest tree node by the Euclidean distance of eq. 2, and extends it by
the step epsilon of eq. 1 towards the drawn point. The extension is kept only if the whole
segment keeps ``clearance_m`` from every obstacle (exact segment-versus-circle test). The search
stops when a new node is within ``goal_tolerance_m`` (default: one step) of the goal and the
segment to the goal is free; the goal is then the last node.

What makes it fast, without changing a single result:

* random numbers are drawn a block of iterations at a time (the same stream as one draw per
  iteration, with no start-up cost that grows with the iteration budget);
* nodes live in arrays that double when full; the nearest-node search (eq. 2) for a chunk of
  samples is one k-d tree query (scipy's cKDTree, rebuilt as the tree doubles) over the older
  nodes, one vectorised argmin over the nodes added since the last rebuild and a plain Python
  scan over those added during the chunk, so its cost per node stays flat as the tree grows;
* an exact broad phase skips the segment test when it cannot fail: every node carries a lower
  bound of its clearance (exact where it was computed, minus the lengths of the steps since),
  and clearance is 1-Lipschitz, so a step of length ``l`` from a node with bound ``c >= l +
  margin`` is free;
* the remaining segment tests look only at the few circles that a one-step motion from the
  node's grid cell can reach (:class:`~rrtapf_flight.planning.broadphase.ShortMotionChecker`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from rrtapf_flight.params.planning import RrtParams
from rrtapf_flight.planning.broadphase import ShortMotionChecker
from rrtapf_flight.planning.world import World2D

_CHUNK = 16
"""Samples whose nearest-node search against the existing tree is done in one numpy call."""
_DRAW_BLOCK = 1024
"""Iterations whose random numbers are drawn in one ``rng.random`` call."""
_TREE_MIN_NODES = 512
"""Below this many nodes the nearest-node search is a plain argmin (no k-d tree)."""
_NEAREST_LOOP_MAX = 24
"""Up to this many nodes a Python loop finds :meth:`_Tree.nearest_one` fastest."""
_NEAREST_NUMPY_MAX = 4096
"""Up to this many nodes one numpy distance over all of them beats a k-d tree query."""


class PlannerStatus(enum.Enum):
    """Outcome of one planner call (OMPL's ``PlannerStatus``, the subset an RRT can return)."""

    EXACT_SOLUTION = "exact solution"
    TIMEOUT = "timeout"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"


@dataclass
class RrtResult:
    """A tree and, when ``status`` is ``EXACT_SOLUTION``, the path through it (start first)."""

    status: PlannerStatus
    path_m: np.ndarray
    """(K, 2) start-first path, empty (0, 2) unless the status is ``EXACT_SOLUTION``."""
    nodes_m: np.ndarray
    """(n, 2) tree nodes; node 0 is the start."""
    parents: np.ndarray
    """(n,) index of each node's parent; -1 for the root."""
    iterations: int
    """Iterations (samples) used; the budget when the status is ``TIMEOUT``."""
    segment_checks: int = 0
    """Exact segment tests the search needed (the broad phase settled the other extensions)."""

    @property
    def solved(self) -> bool:
        return self.status is PlannerStatus.EXACT_SOLUTION


def steer(nearest_m: np.ndarray, sample_m: np.ndarray, step_m: float) -> np.ndarray:
    """Eq. 1: ``x_new = x_nearest + eps (x_rand - x_nearest) / ||x_rand - x_nearest||``.

    When the sample is closer than one step, ``x_new`` is the sample itself (eq. 1 would
    overshoot it, possibly out of the zone).
    """
    nearest = np.asarray(nearest_m, dtype=float)
    delta = np.asarray(sample_m, dtype=float) - nearest
    dist = float(np.hypot(delta[0], delta[1]))
    if dist <= step_m:
        return np.asarray(sample_m, dtype=float).copy()
    return nearest + delta * (step_m / dist)


def nearest_node(nodes_m: np.ndarray, sample_m: np.ndarray) -> int:
    """Eq. 2: index of the node with the smallest Euclidean distance to the sample."""
    d = np.asarray(nodes_m, dtype=float) - np.asarray(sample_m, dtype=float)
    return int(np.argmin(np.einsum("ij,ij->i", d, d)))


def problem(
    start_m: np.ndarray, goal_m: np.ndarray, params: RrtParams
) -> tuple[float, float, float, float, float, float]:
    """(start x, y, goal x, y, clearance, step) as floats; a step that is not positive is a
    ValueError."""
    sx, sy = (float(v) for v in np.asarray(start_m, dtype=float).reshape(2))
    gx, gy = (float(v) for v in np.asarray(goal_m, dtype=float).reshape(2))
    step = float(params.step_m)
    if not step > 0.0:
        raise ValueError(f"RRT step must be positive, got {step}")
    return sx, sy, gx, gy, float(params.clearance_m), step


def plan_rrt(
    start_m: np.ndarray,
    goal_m: np.ndarray,
    world: World2D,
    params: RrtParams,
    rng: np.random.Generator,
) -> RrtResult:
    """Grow an RRT (eqs. 1-2) from ``start_m`` until it reaches ``goal_m`` or the budget ends.

    Never raises for "no path" and never returns None: the status says what happened.
    """
    sx, sy, gx, gy, margin, step = problem(start_m, goal_m, params)
    tolerance = float(params.goal_tolerance_m) if params.goal_tolerance_m > 0.0 else step
    budget = max(int(params.max_iterations), 0)
    checks_before = world.counters.segment_checks

    tree = _Tree(sx, sy)
    if not world.is_free(np.array([sx, sy]), margin):
        return _result(tree, PlannerStatus.INVALID_START, 0, world, checks_before)
    if not world.is_free(np.array([gx, gy]), margin):
        return _result(tree, PlannerStatus.INVALID_GOAL, 0, world, checks_before)

    lower = [float(world.clearance(np.array([[sx, sy]]))[0])]

    checker = ShortMotionChecker.for_world(world, margin, max(step, tolerance))
    tolerance2 = tolerance * tolerance
    if math.hypot(gx - sx, gy - sy) <= tolerance and _reaches_goal(checker, sx, sy, gx, gy):
        return _finish(tree, 0, gx, gy, 0, world, checks_before)

    grow = _Growth(tree, lower, checker, world, margin, step, tolerance2, gx, gy)
    x_lo, x_hi, y_lo, y_hi = world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m
    for b0 in range(0, budget, _DRAW_BLOCK):
        # Column 0 decides goal bias, columns 1-2 the uniform sample.
        draws = rng.random((min(_DRAW_BLOCK, budget - b0), 3))
        goal_drawn = (draws[:, 0] < params.goal_bias).tolist()
        sample_x = (x_lo + (x_hi - x_lo) * draws[:, 1]).tolist()
        sample_y = (y_lo + (y_hi - y_lo) * draws[:, 2]).tolist()
        for c0 in range(0, len(goal_drawn), _CHUNK):
            c1 = min(c0 + _CHUNK, len(goal_drawn))
            qx_chunk = [gx if goal_drawn[j] else sample_x[j] for j in range(c0, c1)]
            qy_chunk = [gy if goal_drawn[j] else sample_y[j] for j in range(c0, c1)]
            reached = _grow_chunk(grow, qx_chunk, qy_chunk)
            if reached is not None:
                return _finish(
                    tree, tree.n - 1, gx, gy, b0 + c0 + reached + 1, world, checks_before
                )
    return _result(tree, PlannerStatus.TIMEOUT, budget, world, checks_before)


@dataclass
class _Growth:
    """What growing the tree needs besides the samples (one per :func:`plan_rrt` call)."""

    tree: _Tree
    lower: list[float]
    """lower[i] <= clearance of node i (exact where computed; see the module docstring)."""
    checker: ShortMotionChecker
    world: World2D
    margin: float
    step: float
    tolerance2: float
    gx: float
    gy: float


def _grow_chunk(grow: _Growth, qx_chunk: list[float], qy_chunk: list[float]) -> int | None:
    """Eqs. 1-2 for a chunk of samples in order: nearest node, a step towards the sample, the
    motion check, the new node. Returns the index in the chunk of the sample whose node
    reached the goal, or None.

    Eq. 2 runs for the whole chunk against the nodes that exist at its start (one k-d tree
    call); nodes added during the chunk are compared here in Python: the same argmin, in the
    same order, as one nearest-node search per sample."""
    tree, lower, checker = grow.tree, grow.lower, grow.checker
    margin, step, tolerance2, gx, gy = grow.margin, grow.step, grow.tolerance2, grow.gx, grow.gy
    xs, ys = tree.xs, tree.ys
    world = grow.world
    x_lo, x_hi, y_lo, y_hi = world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m
    n0 = tree.n
    best_old, best_old_d2 = tree.nearest(qx_chunk, qy_chunk)
    for j in range(len(qx_chunk)):
        qx = qx_chunk[j]
        qy = qy_chunk[j]
        best = best_old[j]
        best_d2 = best_old_d2[j]
        for i in range(n0, tree.n):
            ddx = xs[i] - qx
            ddy = ys[i] - qy
            d2 = ddx * ddx + ddy * ddy
            if d2 < best_d2:
                best_d2 = d2
                best = i
        nx_, ny_ = xs[best], ys[best]
        # Eq. 1: step towards the sample (the sample itself when closer than a step).
        dx = qx - nx_
        dy = qy - ny_
        dist = math.hypot(dx, dy)
        if dist == 0.0:
            continue
        if dist > step:
            scale = step / dist
            px = nx_ + dx * scale
            py = ny_ + dy * scale
            length = step
        else:
            px, py = qx, qy
            length = dist
        # Rounding must not leave the (convex) zone.
        px = x_lo if px < x_lo else (x_hi if px > x_hi else px)
        py = y_lo if py < y_lo else (y_hi if py > y_hi else py)
        bound = lower[best] - length
        if bound < margin:
            free, bound = checker.check(nx_, ny_, px, py, length)
            if not free:
                continue
        tree.add(px, py, best)
        lower.append(bound)
        ddx = gx - px
        ddy = gy - py
        if ddx * ddx + ddy * ddy <= tolerance2 and _reaches_goal(checker, px, py, gx, gy):
            return j
    return None


def nearest_by_loop(xs: list[float], ys: list[float], qx: float, qy: float) -> int:
    """Eq. 2 by a Python loop over the nodes' coordinates (the lowest index on a tie): the
    fastest way for a few nodes."""
    best, best_d2 = 0, math.inf
    for i in range(len(xs)):
        dx = xs[i] - qx
        dy = ys[i] - qy
        d2 = dx * dx + dy * dy
        if d2 < best_d2:
            best, best_d2 = i, d2
    return best


def nearest_by_distance(zs: np.ndarray, qx: float, qy: float) -> int:
    """Eq. 2 by one numpy distance over the nodes as complex numbers (the lowest index on a
    tie)."""
    return int(np.abs(zs - complex(qx, qy)).argmin())


class _Tree:
    """The RRT's nodes: Python lists of the coordinates and parents for the scalar loop, the
    nodes as complex numbers in an array that doubles when full (for numpy's distances), and a
    k-d tree over the older nodes for eq. 2's nearest-node search. Adding a node writes one
    array element: each numpy write costs about a microsecond, as much as the rest of an
    iteration's arithmetic."""

    def __init__(self, sx: float, sy: float) -> None:
        self.zs = np.empty(1024, dtype=np.complex128)
        """The nodes as complex numbers (x + iy): one numpy call finds a distance to each."""
        self.zs[0] = complex(sx, sy)
        self.xs = [sx]
        self.ys = [sy]
        self.parent_list = [-1]
        self.n = 1
        self._kd: cKDTree | None = None
        self._kd_size = 0
        """Nodes [0, _kd_size) are in the k-d tree."""

    @property
    def nodes(self) -> np.ndarray:
        """(n, 2) the nodes (a new array)."""
        z = self.zs[: self.n]
        return np.column_stack((z.real, z.imag))

    @property
    def parents(self) -> np.ndarray:
        """(n,) each node's parent, -1 for the root (a new array)."""
        return np.array(self.parent_list, dtype=np.intp)

    def add(self, x: float, y: float, parent: int) -> None:
        n = self.n
        if n == self.zs.shape[0]:
            self.zs = np.concatenate((self.zs, np.empty_like(self.zs)))
        self.zs[n] = complex(x, y)
        self.xs.append(x)
        self.ys.append(y)
        self.parent_list.append(parent)
        self.n = n + 1

    def _refresh_kd(self) -> int:
        """Rebuild the k-d tree once the nodes have doubled since; how many nodes it holds."""
        n = self.n
        if n >= _TREE_MIN_NODES and n >= 2 * self._kd_size:
            self._kd = cKDTree(self.nodes)
            self._kd_size = n
        return self._kd_size if self._kd is not None else 0

    def nearest_one(self, qx: float, qy: float) -> int:
        """Eq. 2 for one point (RRT-Connect's queries, one at a time): the nearest node (up to
        ``_NEAREST_NUMPY_MAX`` nodes the lowest index on a tie). A Python loop for a few nodes;
        then one numpy distance over all of them (faster than a scipy k-d tree query up to
        thousands of nodes: ``python -m rrtapf_flight.bench.planner --nearest``); the k-d tree
        over the older nodes beyond."""
        n = self.n
        if n <= _NEAREST_LOOP_MAX:
            return nearest_by_loop(self.xs, self.ys, qx, qy)
        if n <= _NEAREST_NUMPY_MAX:
            return nearest_by_distance(self.zs[:n], qx, qy)
        q = complex(qx, qy)
        k = self._refresh_kd()
        dist, found = self._kd.query((qx, qy))
        if k == n:  # just rebuilt: every node is in the k-d tree
            return int(found)
        recent = np.abs(self.zs[k:n] - q)
        j = int(recent.argmin())
        return j + k if recent[j] < dist else int(found)

    def nearest(self, qx: list[float], qy: list[float]) -> tuple[list[int], list[float]]:
        """Per sample, the nearest node (lowest index on a tie) and its squared distance."""
        n = self.n
        k = self._refresh_kd()
        best = np.zeros(len(qx), dtype=np.intp)
        best_d2 = np.full(len(qx), np.inf)
        if k:
            dist, best = self._kd.query(np.column_stack((qx, qy)))
            best_d2 = dist * dist
        if n > k:
            recent_z = self.zs[k:n]
            dxm = np.subtract.outer(qx, recent_z.real)
            dym = np.subtract.outer(qy, recent_z.imag)
            d2m = dxm * dxm + dym * dym
            recent = d2m.argmin(axis=1)
            recent_d2 = d2m[np.arange(len(qx)), recent]
            closer = recent_d2 < best_d2
            best = np.where(closer, recent + k, best)
            best_d2 = np.where(closer, recent_d2, best_d2)
        return best.tolist(), best_d2.tolist()


def _result(
    tree: _Tree,
    status: PlannerStatus,
    iterations: int,
    world: World2D,
    checks_before: int,
    path: np.ndarray | None = None,
) -> RrtResult:
    return RrtResult(
        status=status,
        path_m=np.zeros((0, 2)) if path is None else path,
        nodes_m=tree.nodes,
        parents=tree.parents,
        iterations=iterations,
        segment_checks=world.counters.segment_checks - checks_before,
    )


def _reaches_goal(checker: ShortMotionChecker, px: float, py: float, gx: float, gy: float) -> bool:
    """Step 6 of the paper's algorithm, for a node within the tolerance: it sees the goal."""
    if px == gx and py == gy:
        return True
    return checker.check(px, py, gx, gy, math.hypot(gx - px, gy - py))[0]


def _finish(
    tree: _Tree,
    last: int,
    gx: float,
    gy: float,
    iterations: int,
    world: World2D,
    checks_before: int,
) -> RrtResult:
    """Append the goal after node ``last`` (unless it is the goal) and read the path back."""
    if last == 0 or (tree.xs[last], tree.ys[last]) != (gx, gy):
        tree.add(gx, gy, last)
        last = tree.n - 1
    parents = tree.parent_list
    chain = [last]
    while parents[chain[-1]] >= 0:
        chain.append(parents[chain[-1]])
    path = np.array([(tree.xs[i], tree.ys[i]) for i in reversed(chain)])
    return _result(tree, PlannerStatus.EXACT_SOLUTION, iterations, world, checks_before, path)
