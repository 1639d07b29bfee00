"""The mission as the rest of the program sees it: frozen dataclasses, SI units (m, s, rad).

Built only by :func:`rrtapf_flight.mission.load_mission`, which validates a YAML file and converts
its units once. The world frame is the Lighthouse frame: x, y on the floor, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rrtapf_flight.mission.motion import ObstacleMotion
from rrtapf_flight.params.apf import ApfParams
from rrtapf_flight.params.control import ControlParams, SafetyParams
from rrtapf_flight.params.planning import ReplanParams, RrtParams, SmoothingParams


@dataclass(frozen=True)
class Box:
    """An axis-aligned box; ``z_*`` are ignored by 2-D users (the safe zone is a floor area)."""

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    z_min_m: float = 0.0
    z_max_m: float = float("inf")

    def contains_xy(self, x_m: float, y_m: float) -> bool:
        return self.x_min_m <= x_m <= self.x_max_m and self.y_min_m <= y_m <= self.y_max_m

    def contains(self, x_m: float, y_m: float, z_m: float) -> bool:
        return self.contains_xy(x_m, y_m) and self.z_min_m <= z_m <= self.z_max_m


@dataclass(frozen=True)
class Tracked:
    """The live poses of a tracked obstacle: a Crazyflie with a Lighthouse deck, motors off,
    carried by a person or a cart, read through cflib's log blocks like a UAV's (never
    commanded)."""

    uri: str
    max_speed_mps: float = 1.5
    """The fastest it can move (walking pace): how much a stale pose grows the obstacle."""
    stale_after_s: float = 0.2
    """A pose older than this is stale: the obstacle is inflated by what it may have moved."""
    predict: bool = True
    """Place the obstacle where its last pose and velocity put it now (constant velocity over
    the pose's age)."""


@dataclass(frozen=True)
class Obstacle:
    """A vertical cylinder standing on the floor (``height_m`` None: floor to ceiling).

    A *tracked* obstacle moves: ``center_m`` is where it is expected at the start (the planner
    plans around it there), its live poses come from ``tracked``; ``motion`` is how it moves
    in ``fly --sim`` (:mod:`rrtapf_flight.mission.motion`)."""

    center_m: tuple[float, float]
    radius_m: float
    height_m: float | None = None
    motion: ObstacleMotion | None = None
    tracked: Tracked | None = None
    id: str = ""
    """Its name in logs and messages (default ``obstacle<index>``)."""


@dataclass(frozen=True)
class Uav:
    id: str
    uri: str
    start_m: tuple[float, float, float]
    """Start point; its z is the altitude the UAV holds while navigating (Table III)."""
    yaw_rad: float | None = None
    """Heading to take off to and hold; None: the yaw the drone has on the floor."""


@dataclass(frozen=True)
class RandomLayout:
    """Per-seed random layout of the paper's simulation study (Section III-A, Table I).

    Robots start uniformly in ``start_zone_m`` (a square [lo, hi] on both axes); obstacles are
    placed uniformly in the zone, outside the safe zone, not overlapping robots or each other.
    """

    robots: int
    obstacles: int
    start_zone_m: tuple[float, float]
    obstacle_radius_m: tuple[float, float]
    """Radius range (min, max), drawn uniformly per obstacle."""
    obstacle_speed_mps: tuple[float, float]
    """Speed range (min, max) of the moving obstacles, drawn uniformly, random heading."""
    altitude_m: float = 0.0


@dataclass(frozen=True)
class Mission:
    name: str
    source_path: str
    zone: Box
    goal_m: tuple[float, float]
    safe_zone: Box
    uavs: tuple[Uav, ...]
    obstacles: tuple[Obstacle, ...]
    planner: RrtParams = field(default_factory=RrtParams)
    smoothing: SmoothingParams = field(default_factory=SmoothingParams)
    replan: ReplanParams = field(default_factory=ReplanParams)
    apf: ApfParams = field(default_factory=ApfParams)
    control: ControlParams = field(default_factory=ControlParams)
    safety: SafetyParams = field(default_factory=SafetyParams)
    seed: int = 0
    random_layout: RandomLayout | None = None
    units: str = "m"
    """The units the file was written in (everything here is already SI)."""

    def obstacle_centers_m(self) -> np.ndarray:
        """(M, 2) array of obstacle centres."""
        return np.array([o.center_m for o in self.obstacles], dtype=float).reshape(-1, 2)

    def obstacle_radii_m(self) -> np.ndarray:
        """(M,) array of obstacle radii."""
        return np.array([o.radius_m for o in self.obstacles], dtype=float)

    def tracked_indices(self) -> list[int]:
        """Indices of the tracked obstacles, in mission order."""
        return [i for i, o in enumerate(self.obstacles) if o.tracked is not None]

    def starts_m(self) -> np.ndarray:
        """(N, 3) array of UAV start points."""
        return np.array([u.start_m for u in self.uavs], dtype=float).reshape(-1, 3)
