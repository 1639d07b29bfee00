"""Where every obstacle is at one tick: fixed ones where the mission puts them, tracked ones
where their latest pose says, conservatively grown when that pose is stale.

Pure: the poses and their ages come in, arrays go out. A tracked obstacle is placed at its last
measured centre, moved on by its measured velocity over the pose's age when ``predict`` is set
(constant velocity: the APF sees it where it is now, not where it was when the pose left the
Crazyflie). A pose older than ``stale_after_s`` is stale: the obstacle keeps its last place
(no prediction on an old velocity) and its radius grows by ``max_speed_mps`` times the age, the
farthest it can have gone, up to :data:`MAX_INFLATION_M`. It is never dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrtapf_flight.mission.model import Mission

MAX_INFLATION_M = 1.0
"""The most a stale obstacle grows (an obstacle unseen for longer is as big as that): past it
the APF would push every UAV out of a room-sized disc."""


@dataclass(frozen=True)
class ObstacleScene:
    """The obstacles of one tick, in mission order."""

    centers_m: np.ndarray
    """(M, 2)."""
    radii_m: np.ndarray
    """(M,) radius the APF avoids (grown while stale)."""
    ages_s: np.ndarray
    """(M,) age of the pose each tracked obstacle's centre comes from; NaN for fixed ones."""
    stale: np.ndarray
    """(M,) bool: a tracked obstacle whose pose is older than its ``stale_after_s``."""
    velocities_mps: np.ndarray | None = None
    """(M, 2) measured velocity of each obstacle (0: fixed, stale or unknown); None: not
    known (a scene read back from a log)."""

    def swept(
        self, indices: np.ndarray, horizon_s: float, steps: int = 4
    ) -> tuple[np.ndarray, np.ndarray]:
        """Every obstacle, plus circles where the ``indices`` ones will be over the next
        ``horizon_s`` at their velocities: (centres (M + S, 2), radii (M + S,))."""
        velocity = self.velocities_mps
        if velocity is None or not len(indices) or horizon_s <= 0.0:
            return self.centers_m, self.radii_m
        times = horizon_s * np.arange(1, steps + 1) / steps
        ahead = (
            self.centers_m[indices][None] + times[:, None, None] * velocity[indices][None]
        ).reshape(-1, 2)
        radii = np.tile(self.radii_m[indices], steps)
        return np.vstack([self.centers_m, ahead]), np.concatenate([self.radii_m, radii])


class ObstacleTracks:
    """The constant part of a mission's obstacles, and :meth:`scene` for the live part."""

    def __init__(self, mission: Mission) -> None:
        self.ids = [o.id for o in mission.obstacles]
        self.tracked = np.array(mission.tracked_indices(), dtype=int)
        self.centers_m = mission.obstacle_centers_m()
        self.radii_m = mission.obstacle_radii_m()
        specs = [mission.obstacles[i].tracked for i in self.tracked]
        self._max_speed = np.array([t.max_speed_mps for t in specs])
        self._stale_after = np.array([t.stale_after_s for t in specs])
        self._predict = np.array([t.predict for t in specs], dtype=bool)
        m = len(self.radii_m)
        self.moving = np.zeros(m, dtype=bool)
        """(M,) bool: the tracked obstacles."""
        self.moving[self.tracked] = True
        fixed = [
            self.centers_m.copy(),
            self.radii_m.copy(),
            np.full(m, np.nan),
            np.zeros(m, dtype=bool),
            np.zeros((m, 2)),
        ]
        for array in fixed:
            array.setflags(write=False)  # shared by every tick that has no tracked obstacle
        self._fixed = ObstacleScene(*fixed)

    @property
    def any_tracked(self) -> bool:
        return len(self.tracked) > 0

    def fixed_scene(self) -> ObstacleScene:
        """Every obstacle where the mission puts it (no poses); one object, never changed."""
        return self._fixed

    def scene(
        self, positions_m: np.ndarray, velocities_mps: np.ndarray, ages_s: np.ndarray
    ) -> ObstacleScene:
        """The obstacles now, from the (T, 2+) positions and velocities of the tracked ones
        (their latest poses, NaN where none arrived) and the (T,) ages of those poses (inf:
        none)."""
        if not self.any_tracked:
            return self.fixed_scene()
        centers = self.centers_m.copy()
        radii = self.radii_m.copy()
        position = np.asarray(positions_m, dtype=float)[:, :2]
        velocity = np.asarray(velocities_mps, dtype=float)[:, :2]
        age = np.asarray(ages_s, dtype=float)
        seen = np.all(np.isfinite(position), axis=1)
        stale = ~seen | ~(age <= self._stale_after)
        fresh = seen & ~stale
        moved = np.where(
            (fresh & self._predict & np.all(np.isfinite(velocity), axis=1))[:, None],
            position + velocity * np.where(np.isfinite(age), age, 0.0)[:, None],
            position,
        )
        rows = self.tracked
        centers[rows[seen]] = moved[seen]
        growth = np.minimum(
            self._max_speed * np.where(np.isfinite(age), age, np.inf), MAX_INFLATION_M
        )
        radii[rows[stale]] += growth[stale]
        ages = np.full(len(radii), np.nan)
        ages[rows] = age
        stale_all = np.zeros(len(radii), dtype=bool)
        stale_all[rows] = stale
        velocities = np.zeros((len(radii), 2))
        velocities[rows[fresh]] = np.where(np.isfinite(velocity[fresh]), velocity[fresh], 0.0)
        return ObstacleScene(centers, radii, ages, stale_all, velocities)
