"""One navigation tick for all UAVs: poses in, APF forces, references and setpoints out.

Pure and deterministic: the only state is the path follower's progress, the references and the
perturbation RNG (seeded from the mission's seed), and every input of :meth:`Navigator.tick` is
logged by the runner, so a replay that feeds the recorded inputs to a new Navigator reproduces
the recorded outputs exactly (issue 5, ``rrtapf replay --rerun``).

Structure (docs/architecture.md, control structure): the APF is evaluated at each UAV's
*reference* position; its total force (eq. 11, plus eqs. 6-7 by the perturbation schedule) moves
the reference (:func:`step_references`); the reference, at the UAV's altitude and inside the
geofence, is the setpoint. A UAV is *at the goal* when its unperturbed force is below the
equilibrium threshold inside the safe zone (Section III-A), or when its reference has settled
there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rrtapf_flight.apf.follower import PathFollower
from rrtapf_flight.apf.forces import ApfForces, ApfWorkspace, apf_step, in_box_mask
from rrtapf_flight.controller.braking import brake_for_obstacles
from rrtapf_flight.controller.obstacles import ObstacleScene
from rrtapf_flight.controller.reference import (
    References,
    initial_references,
    setpoints,
    step_references,
    zone_limits,
)
from rrtapf_flight.mission.model import Mission

PERTURBATION_STREAM = 1
"""The APF's RNG is child ``PERTURBATION_STREAM`` of ``SeedSequence([seed, ...])``, apart from
the planner's streams."""


@dataclass(frozen=True)
class NavigatorTick:
    local_goals_m: np.ndarray
    """(N, 2) look-ahead points on the smoothed paths."""
    forces: ApfForces
    references: References
    setpoints_m: np.ndarray
    """(N, 3) position setpoints, inside the zone minus the margin."""
    at_goal: np.ndarray
    """(N,) bool: inside the safe zone, at force equilibrium or settled (see ControlParams)."""
    in_safe_zone: np.ndarray
    """(N,) bool: the reference was inside the safe zone when the forces were computed."""


class Navigator:
    """The flight controller of all UAVs of a mission."""

    def __init__(self, mission: Mission, smooth_paths_m: Sequence[np.ndarray], seed: int) -> None:
        if len(smooth_paths_m) != len(mission.uavs):
            raise ValueError("one smoothed path per UAV is needed")
        self.mission = mission
        self.dt_s = 1.0 / mission.control.rate_hz
        starts = mission.starts_m()
        self.altitudes_m = starts[:, 2].copy()
        self.paths_m = [np.asarray(p, dtype=float) for p in smooth_paths_m]
        """Each UAV's smoothed path (a re-plan replaces one: :meth:`replace_path`)."""
        self.follower = PathFollower.for_params(self.paths_m, mission.apf)
        self.references = initial_references(starts[:, :2])
        seq = np.random.SeedSequence([int(seed), PERTURBATION_STREAM])
        self.rng = np.random.default_rng(seq)
        self._goal = np.asarray(mission.goal_m, dtype=float)
        self._centers = mission.obstacle_centers_m()
        self._radii = mission.obstacle_radii_m()
        self._moving: np.ndarray = np.zeros(0, dtype=int)
        """Indices of the obstacles that move this tick (a measured velocity not zero)."""
        self._velocities: np.ndarray | None = None
        self.ticks = 0
        self._workspaces: dict[int, ApfWorkspace] = {}
        """APF constants per number of robots counted (the count drops as UAVs land)."""
        self._limits = zone_limits(mission.zone, mission.control.zone_margin_m)
        window = max(1, int(round(mission.control.settle_window_s * mission.control.rate_hz)))
        self._history = np.full((window, len(starts), 2), np.nan)
        """Ring buffer of the last ``window`` reference positions (the settle test)."""
        self._held = np.zeros((window, len(starts)), dtype=bool)
        """Ring buffer of the ``waiting`` flags: a held reference has not settled."""

    def tick(
        self,
        measured_xy_m: np.ndarray,
        active: np.ndarray | None = None,
        present: np.ndarray | None = None,
        obstacles: ObstacleScene | None = None,
    ) -> NavigatorTick:
        """Advance one control period with the latest measured (N, 2) positions (NaN: none).

        ``active`` (N,) marks the UAVs under navigation (default: all). The reference of any
        other UAV is pinned to its last measured position. ``present`` (N,) marks the UAVs the
        APF counts as robots (default: all; the active ones always): a UAV that is landing
        still repels the others, one standing on the floor does not. ``obstacles``: where the
        obstacles are this tick (:mod:`rrtapf_flight.controller.obstacles`; default: where the
        mission puts them).
        """
        mission = self.mission
        if obstacles is not None:
            self._use_obstacles(obstacles)
        refs = self.references
        if active is not None and not np.all(active):
            idle = ~np.asarray(active, dtype=bool) & np.all(np.isfinite(measured_xy_m), axis=1)
            if idle.any():
                position = refs.position_m.copy()
                velocity = refs.velocity_mps.copy()
                position[idle] = measured_xy_m[idle]
                velocity[idle] = 0.0
                acceleration = refs.acceleration_mps2
                if acceleration is not None:  # the others' low-pass keeps its state
                    acceleration = acceleration.copy()
                    acceleration[idle] = 0.0
                refs = replace(
                    refs, position_m=position, velocity_mps=velocity, acceleration_mps2=acceleration
                )
        local_goals = self.follower.advance(refs.position_m)
        zone = mission.safe_zone
        safe = in_box_mask(refs.position_m, zone.x_min_m, zone.x_max_m, zone.y_min_m, zone.y_max_m)
        counted = None
        if present is not None:
            counted = np.asarray(present, dtype=bool) | (
                True if active is None else np.asarray(active, dtype=bool)
            )
        forces = self._forces(
            refs.position_m,
            local_goals,
            safe,
            counted,
            self._repelling_positions(refs.position_m, measured_xy_m),
        )
        control = mission.control
        refs = step_references(
            refs,
            forces.total,
            measured_xy_m,
            control,
            mission.zone,
            self.dt_s,
            self._limits,
            self._brake
            if len(self._radii)
            and (control.moving_obstacle_brake_mps2 > 0 or control.fixed_obstacle_brake_mps2 > 0)
            else None,
        )
        self.references = refs
        slot = self.ticks % len(self._history)
        oldest = self._history[slot].copy()  # the position one window ago (NaN before that)
        self._history[slot] = refs.position_m
        self._held[slot] = refs.waiting
        self.ticks += 1
        moved = np.hypot(*(refs.position_m - oldest).T)
        # False while the window fills (NaN), and for a reference held in the window
        settled = (moved < control.settle_distance_m) & ~self._held.any(axis=0)
        return NavigatorTick(
            local_goals_m=local_goals,
            forces=forces,
            references=refs,
            setpoints_m=setpoints(
                refs, self.altitudes_m, mission.zone, control.zone_margin_m, self._limits
            ),
            at_goal=(forces.at_equilibrium | settled) & safe,
            in_safe_zone=safe,
        )

    def _repelling_positions(
        self, references: np.ndarray, measured: np.ndarray
    ) -> np.ndarray | None:
        """Where each UAV repels the others from (``apf.robot_repulsion_from``); None: from
        its reference. A UAV without a measured pose (NaN) repels from its reference."""
        source = self.mission.apf.robot_repulsion_from
        if source == "reference":
            return None
        seen = np.where(np.isfinite(measured), measured, references)
        return seen if source == "measured" else 0.5 * (seen + references)

    def _forces(
        self,
        positions: np.ndarray,
        local_goals: np.ndarray,
        safe: np.ndarray,
        counted: np.ndarray | None,
        repelling: np.ndarray | None = None,
    ) -> ApfForces:
        """The APF over the counted robots; zero force for the others. ``repelling``: where
        the robots repel from (default: ``positions``)."""
        apf = self.mission.apf
        if counted is None or counted.all():
            return apf_step(
                positions,
                local_goals,
                self._goal,
                self._centers,
                self._radii,
                safe,
                apf,
                self.rng,
                self._workspace(len(positions)),
                robot_positions_m=repelling,
            )
        rows = np.nonzero(counted)[0]
        some = apf_step(
            positions[rows],
            local_goals[rows],
            self._goal,
            self._centers,
            self._radii,
            safe[rows],
            apf,
            self.rng,
            self._workspace(len(rows)),
            robot_positions_m=None if repelling is None else repelling[rows],
        )
        n = len(positions)

        def full(values: np.ndarray, fill: float | bool) -> np.ndarray:
            out = np.full((n, *values.shape[1:]), fill, dtype=values.dtype)
            out[rows] = values
            return out

        return ApfForces(
            total=full(some.total, 0.0),
            attractive=full(some.attractive, 0.0),
            repulsive_obstacles=full(some.repulsive_obstacles, 0.0),
            repulsive_robots=full(some.repulsive_robots, 0.0),
            perturbation=full(some.perturbation, 0.0),
            unperturbed_norm=full(some.unperturbed_norm, 0.0),
            at_equilibrium=full(some.at_equilibrium, False),
        )

    def replace_path(self, index: int, path_m: np.ndarray) -> None:
        """Follow ``path_m`` (a re-plan from UAV ``index``'s reference) from its start on; the
        other UAVs keep their paths and their progress."""
        indices = self.follower.indices.copy()
        self.paths_m[index] = np.asarray(path_m, dtype=float)
        self.follower = PathFollower.for_params(self.paths_m, self.mission.apf)
        indices[index] = 0
        self.follower.indices = indices

    def _brake(self, desired_mps: np.ndarray, positions_m: np.ndarray) -> np.ndarray:
        """The desired velocities capped towards the obstacles (controller/braking.py):
        towards the moving ones as far as ``apf.robot_radius``, towards the others as far as
        ``safety.uav_radius + 2 safety.min_obstacle_clearance``."""
        control, safety = self.mission.control, self.mission.safety
        count = len(self._radii)
        moving = np.zeros(count, dtype=bool)
        moving[self._moving] = True
        velocities = np.zeros((count, 2)) if self._velocities is None else self._velocities
        return brake_for_obstacles(
            desired_mps,
            positions_m,
            self._centers,
            self._radii,
            np.where(moving[:, None], velocities, 0.0),
            np.where(moving, self.mission.apf.robot_radius_m, safety.braking_keep_out_m),
            np.where(moving, control.moving_obstacle_brake_mps2, control.fixed_obstacle_brake_mps2),
            control.max_speed_mps,
        )

    def _use_obstacles(self, scene: ObstacleScene) -> None:
        self._centers = scene.centers_m
        velocity = scene.velocities_mps
        if velocity is None:
            self._moving = np.zeros(0, dtype=int)
        else:
            self._velocities = np.asarray(velocity, dtype=float)
            self._moving = np.flatnonzero(np.any(self._velocities != 0.0, axis=1))
        if not np.array_equal(scene.radii_m, self._radii):
            self._radii = np.array(scene.radii_m, dtype=float)  # the APF's constants follow
            self._workspaces.clear()

    def _workspace(self, count: int) -> ApfWorkspace:
        workspace = self._workspaces.get(count)
        if workspace is None:
            workspace = ApfWorkspace(count, self._radii, self.mission.apf)
            self._workspaces[count] = workspace
        return workspace
