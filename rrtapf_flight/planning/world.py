"""The planner's 2-D world: a rectangular flight zone with circular obstacles (OMPL-style checks).

Planning acts in the horizontal plane (docs/architecture.md, section 3): every obstacle is a
vertical cylinder, seen from above as a circle. The checks are split the way OMPL splits them:

* :meth:`World2D.clearance` / :meth:`World2D.is_free` for points (a *state validity checker*),
* :meth:`World2D.segment_is_free` for straight motions (a *motion validator*), an exact
  segment-versus-circle test, not a sampled one, with call counters for benchmarks.

Clearance is the distance to the nearest obstacle *surface* only; the zone boundary is not an
obstacle. Staying inside the zone is a separate, hard constraint: a point is free only if it
lies in the closed zone, and a segment only if both its ends do (the zone is convex). Keeping
a margin to the geofence in flight is the controller's job, and starts may legitimately lie
close to the zone's edge (the paper's start zone is ``[0, 20]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

_PYTHON_LOOP_MAX_OBSTACLES = 32
"""Below this many circles a plain Python loop beats numpy's per-call overhead."""


@dataclass
class CheckCounters:
    """How many checks a :class:`World2D` answered (OMPL's ``MotionValidator`` counters)."""

    point_checks: int = 0
    segment_checks: int = 0
    segments_valid: int = 0
    segments_invalid: int = 0

    def reset(self) -> None:
        self.point_checks = 0
        self.segment_checks = 0
        self.segments_valid = 0
        self.segments_invalid = 0


@dataclass(frozen=True, eq=False)
class World2D:
    """Flight zone ``[x_min, x_max] x [y_min, y_max]`` and circles ``centers_m`` / ``radii_m``."""

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    centers_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radii_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    counters: CheckCounters = field(
        default_factory=CheckCounters, compare=False, repr=False, hash=False
    )
    """Mutable check counters (benchmarks only; they never influence a result)."""
    derived: dict = field(default_factory=dict, init=False, compare=False, repr=False)
    """What the planners derive from the world and keep with it (the motion checker's grid),
    keyed by its parameters; a world is immutable, so nothing in it goes stale."""

    def __post_init__(self) -> None:
        centers = np.asarray(self.centers_m, dtype=float).reshape(-1, 2)
        radii = np.asarray(self.radii_m, dtype=float).reshape(-1)
        if centers.shape[0] != radii.shape[0]:
            raise ValueError(f"{centers.shape[0]} obstacle centres but {radii.shape[0]} radii")
        if not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise ValueError("the flight zone is empty")
        centers.setflags(write=False)
        radii.setflags(write=False)
        object.__setattr__(self, "centers_m", centers)
        object.__setattr__(self, "radii_m", radii)
        # Plain-float copies for the scalar fast path of segment_is_free.
        object.__setattr__(
            self,
            "_circles",
            tuple(zip(centers[:, 0].tolist(), centers[:, 1].tolist(), radii.tolist(), strict=True)),
        )

    @classmethod
    def from_mission(cls, mission: Any) -> World2D:
        """The mission's flight zone and obstacles (cylinders seen from above)."""
        zone = mission.zone
        return cls(
            x_min_m=float(zone.x_min_m),
            x_max_m=float(zone.x_max_m),
            y_min_m=float(zone.y_min_m),
            y_max_m=float(zone.y_max_m),
            centers_m=mission.obstacle_centers_m(),
            radii_m=mission.obstacle_radii_m(),
        )

    @property
    def obstacle_count(self) -> int:
        return int(self.radii_m.shape[0])

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """(K,) bool: which of the (K, 2) points lie in the closed flight zone."""
        p = np.asarray(points_m, dtype=float).reshape(-1, 2)
        return (
            (p[:, 0] >= self.x_min_m)
            & (p[:, 0] <= self.x_max_m)
            & (p[:, 1] >= self.y_min_m)
            & (p[:, 1] <= self.y_max_m)
        )

    def clearance(self, points_m: np.ndarray) -> np.ndarray:
        """(K,) distance of each (K, 2) point to the nearest obstacle surface (< 0: inside one).

        ``inf`` when the world has no obstacles. The zone boundary does not count (module doc).
        """
        p = np.asarray(points_m, dtype=float).reshape(-1, 2)
        if self.obstacle_count == 0:
            return np.full(p.shape[0], np.inf)
        diff = p[:, None, :] - self.centers_m[None, :, :]
        dist = np.sqrt(np.einsum("kmi,kmi->km", diff, diff)) - self.radii_m[None, :]
        return dist.min(axis=1)

    def is_free(self, point_m: np.ndarray, margin_m: float = 0.0) -> bool:
        """True if the point is in the zone and at least ``margin_m`` from every obstacle."""
        self.counters.point_checks += 1
        p = np.asarray(point_m, dtype=float).reshape(1, 2)
        return bool(self.contains(p)[0] and self.clearance(p)[0] >= margin_m)

    def segment_is_free(self, a_m: np.ndarray, b_m: np.ndarray, margin_m: float = 0.0) -> bool:
        """Exact test: the whole segment a-b lies in the zone and keeps ``margin_m`` clearance.

        For each circle the closest point of the segment to the centre is found in closed form
        (projection clamped to the segment), so no thin obstacle can slip between samples.
        """
        c = self.counters
        c.segment_checks += 1
        ax, ay = float(a_m[0]), float(a_m[1])
        bx, by = float(b_m[0]), float(b_m[1])
        if not (
            self.x_min_m <= ax <= self.x_max_m
            and self.y_min_m <= ay <= self.y_max_m
            and self.x_min_m <= bx <= self.x_max_m
            and self.y_min_m <= by <= self.y_max_m
        ):
            c.segments_invalid += 1
            return False
        if self.obstacle_count <= _PYTHON_LOOP_MAX_OBSTACLES:
            free = _segment_clear_loop(self._circles, ax, ay, bx, by, margin_m)  # type: ignore[attr-defined]
        else:
            free = bool(
                self.segment_clearances(np.array([[ax, ay]]), np.array([[bx, by]]))[0] >= margin_m
            )
        if free:
            c.segments_valid += 1
        else:
            c.segments_invalid += 1
        return free

    def segment_free_fraction(
        self, ax: float, ay: float, bx: float, by: float, margin_m: float = 0.0
    ) -> float:
        """How far the motion a -> b keeps ``margin_m`` clearance: the largest s in [0, 1] such
        that the segment from a to a + s (b - a) keeps it (OMPL's ``checkMotion`` with its last
        valid state). 1.0: the whole segment; 0.0 also when a itself is within the margin. The
        zone is not looked at (between two points of the convex zone a motion stays in it).

        Per circle of radius r: the first t >= 0 with ``|a + t (b - a) - c| = r + margin``, the
        smaller root of a quadratic, in the cancellation-free form ``t = C / (-B + sqrt(B^2 -
        A C))``; a tangent motion (the discriminant 0) touches the ring without entering it.
        Counted as one segment check.
        """
        self.counters.segment_checks += 1
        dx = bx - ax
        dy = by - ay
        a2 = dx * dx + dy * dy
        if self.obstacle_count <= _PYTHON_LOOP_MAX_OBSTACLES:
            best = 1.0
            for cx, cy, r in self._circles:  # type: ignore[attr-defined]
                fx = ax - cx
                fy = ay - cy
                ring = r + margin_m
                c = fx * fx + fy * fy - ring * ring
                if c < 0.0:
                    return 0.0
                b = fx * dx + fy * dy
                if b < 0.0:
                    disc = b * b - a2 * c
                    if disc > 0.0:
                        t = c / (math.sqrt(disc) - b)
                        if t < best:
                            best = t
            return best
        fx = ax - self.centers_m[:, 0]
        fy = ay - self.centers_m[:, 1]
        ring = self.radii_m + margin_m
        c = fx * fx + fy * fy - ring * ring
        if c.min() < 0.0:
            return 0.0
        b = fx * dx + fy * dy
        disc = b * b - a2 * c
        hit = (b < 0.0) & (disc > 0.0)
        if not hit.any():
            return 1.0
        t = c[hit] / (np.sqrt(disc[hit]) - b[hit])
        return min(1.0, float(t.min()))

    def segment_clearances(self, a_m: np.ndarray, b_m: np.ndarray) -> np.ndarray:
        """(K,) exact clearance of each segment a[k]-b[k] from every obstacle surface (vectorised).

        The zone is not looked at; ``inf`` when there are no obstacles.
        """
        a = np.asarray(a_m, dtype=float).reshape(-1, 2)
        b = np.asarray(b_m, dtype=float).reshape(-1, 2)
        if self.obstacle_count == 0:
            return np.full(a.shape[0], np.inf)
        ab = b - a  # (K, 2)
        len2 = np.einsum("ki,ki->k", ab, ab)  # (K,)
        ac = self.centers_m[None, :, :] - a[:, None, :]  # (K, M, 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.einsum("kmi,ki->km", ac, ab) / len2[:, None]
        t = np.where(len2[:, None] > 0.0, np.clip(t, 0.0, 1.0), 0.0)
        closest = ac - t[:, :, None] * ab[:, None, :]
        dist = np.sqrt(np.einsum("kmi,kmi->km", closest, closest)) - self.radii_m[None, :]
        return dist.min(axis=1)

    def segments_are_free(
        self, a_m: np.ndarray, b_m: np.ndarray, margin_m: float = 0.0
    ) -> np.ndarray:
        """(K,) bool: :meth:`segment_is_free` for K segments at once (counted as K checks)."""
        a = np.asarray(a_m, dtype=float).reshape(-1, 2)
        b = np.asarray(b_m, dtype=float).reshape(-1, 2)
        free = (self.segment_clearances(a, b) >= margin_m) & self.contains(a) & self.contains(b)
        c = self.counters
        c.segment_checks += int(free.shape[0])
        valid = int(np.count_nonzero(free))
        c.segments_valid += valid
        c.segments_invalid += int(free.shape[0]) - valid
        return free

    def path_clearance(self, path_m: np.ndarray) -> float:
        """Smallest clearance along a polyline, segments included (``inf``: no obstacles)."""
        p = np.asarray(path_m, dtype=float).reshape(-1, 2)
        if p.shape[0] == 1:
            return float(self.clearance(p)[0])
        return float(self.segment_clearances(p[:-1], p[1:]).min())


def _segment_clear_loop(
    circles: tuple[tuple[float, float, float], ...],
    ax: float,
    ay: float,
    bx: float,
    by: float,
    margin_m: float,
) -> bool:
    """Scalar form of :meth:`World2D.segment_clearances` for a handful of circles."""
    dx = bx - ax
    dy = by - ay
    len2 = dx * dx + dy * dy
    for cx, cy, r in circles:
        acx = cx - ax
        acy = cy - ay
        if len2 > 0.0:
            t = (acx * dx + acy * dy) / len2
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            acx -= t * dx
            acy -= t * dy
        if math.sqrt(acx * acx + acy * acy) - r < margin_m:
            return False
    return True
