"""One seed of the paper's 2-D kinematic simulation (Section III).

Per seed: a random layout (``random_layout`` of the mission: robot starts in the start zone,
obstacles off the starts and out of the safe zone), RRT + Catmull-Rom per robot
(:func:`rrtapf_flight.planning.plan.plan_paths`), then epochs of: follower -> local goals, one
:func:`rrtapf_flight.apf.apf_step` for all robots, ``q += step_rate * F_total`` (clamped to the
zone), obstacles move. The run ends when every robot is at force equilibrium (unperturbed force
below the threshold) near the goal, or after ``max_epochs``.

Deterministic per seed: ``SeedSequence(seed)`` is spawned into the layout, the planner and the
perturbation streams. Only the per-step compute times (``perf_counter``) differ between runs,
and they are kept apart in :attr:`SeedResult.step_time_s`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from rrtapf_flight import metrics
from rrtapf_flight.apf import ApfForces, ApfWorkspace, PathFollower, apf_step, in_box_mask
from rrtapf_flight.errors import PlanningError
from rrtapf_flight.mission.model import Mission
from rrtapf_flight.papersim.obstacles import move_obstacles, random_velocities
from rrtapf_flight.papersim.scenario import PaperSimParams
from rrtapf_flight.params.apf import ApfParams
from rrtapf_flight.planning.plan import plan_paths
from rrtapf_flight.planning.random_map import random_scenario
from rrtapf_flight.planning.world import World2D


@dataclass(frozen=True, eq=False)
class Trace:
    """Everything one run did, for plots: positions per epoch and the plans."""

    positions_m: np.ndarray
    """(E + 1, N, 2) robot positions, the start first."""
    obstacle_centers_m: np.ndarray
    """(E + 1, M, 2) obstacle centres."""
    obstacle_radii_m: np.ndarray
    smooth_paths_m: list[np.ndarray]
    raw_paths_m: list[np.ndarray]
    goal_m: np.ndarray
    safe_zone_m: tuple[float, float, float, float]
    zone_m: tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class SeedResult:
    """The deterministic outcome of one seed, plus its compute times (kept apart)."""

    seed: int
    planned: bool
    """False when the planner found no path for some robot (``error`` says which)."""
    success: bool
    """Every robot reached force equilibrium near the goal within the epoch budget."""
    epochs: int
    smoothness_rad: tuple[float, ...]
    """Table II's path smoothness of each robot (average angular change per epoch, over the
    whole run unless ``PaperSimParams.smoothness_span`` / ``smoothness_spacing_m`` say
    otherwise)."""
    robot_collisions: int
    obstacle_contacts: int
    min_robot_distance_m: float
    min_obstacle_clearance_m: float
    """Smallest robot-centre-to-obstacle-surface distance over the run."""
    path_length_m: tuple[float, ...]
    clipped_steps: int
    """Robot-epochs whose displacement was limited to ``max_step_m``."""
    layout_attempts: int = 1
    """Layouts drawn until the planner found every path (see PaperSimParams.layout_attempts)."""
    start_goal_distance_m: tuple[float, ...] = ()
    """Each robot's start distance to the goal."""
    arrival_epoch: tuple[int, ...] = ()
    """Each robot's first epoch near the goal (inside the safe zone, within
    ``goal_tolerance_m``); the run's last epoch when it never got there."""
    error: str = ""
    step_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Per-epoch compute time of follower + APF step (perf_counter); not deterministic."""
    trace: Trace | None = None

    def deterministic(self) -> dict[str, object]:
        """The fields that must be identical for the same seed (for tests and comparisons)."""
        return {
            "seed": self.seed,
            "planned": self.planned,
            "success": self.success,
            "epochs": self.epochs,
            "smoothness_rad": self.smoothness_rad,
            "robot_collisions": self.robot_collisions,
            "obstacle_contacts": self.obstacle_contacts,
            "min_robot_distance_m": self.min_robot_distance_m,
            "min_obstacle_clearance_m": self.min_obstacle_clearance_m,
            "path_length_m": self.path_length_m,
            "clipped_steps": self.clipped_steps,
            "layout_attempts": self.layout_attempts,
            "start_goal_distance_m": self.start_goal_distance_m,
            "arrival_epoch": self.arrival_epoch,
            "error": self.error,
        }


def _box(b) -> tuple[float, float, float, float]:
    return (float(b.x_min_m), float(b.x_max_m), float(b.y_min_m), float(b.y_max_m))


def _grown_safe_zone(mission: Mission, margin_m: float) -> Mission:
    """The mission with its safe zone grown by ``margin_m`` (where obstacles may not start)."""
    b = mission.safe_zone
    grown = dataclasses.replace(
        b,
        x_min_m=b.x_min_m - margin_m,
        x_max_m=b.x_max_m + margin_m,
        y_min_m=b.y_min_m - margin_m,
        y_max_m=b.y_max_m + margin_m,
    )
    return dataclasses.replace(mission, safe_zone=grown)


@dataclass
class _Layout:
    """A random layout that planned: robots' starts, obstacles and their velocities, plans."""

    starts: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    velocities: np.ndarray
    plans: list
    attempts: int


@dataclass
class _Run:
    """What the epoch loop leaves: trajectories of robots and obstacles, and its counters."""

    traj: np.ndarray
    obs_traj: np.ndarray
    step_times: np.ndarray
    epochs: int
    success: bool
    clipped: int


def run_seed(
    mission: Mission,
    seed: int,
    params: PaperSimParams | None = None,
    record: bool = False,
) -> SeedResult:
    """Simulate one random layout of ``mission`` (which must have a ``random_layout``):
    draw and plan a layout, run the APF epochs (eqs. 4-11) until every robot is at force
    equilibrium near the goal or the epoch budget ends, and measure the run."""
    sim = params or PaperSimParams()
    if mission.random_layout is None:
        raise ValueError(f"mission {mission.name} has no random_layout")
    layout_ss, plan_ss, noise_ss = np.random.SeedSequence(seed).spawn(3)
    layout, attempts, error = _plan_layout(mission, sim, np.random.default_rng(layout_ss), plan_ss)
    if layout is None:
        nan = float("nan")
        return SeedResult(
            seed, False, False, 0, (), 0, 0, nan, nan, (), 0, layout_attempts=attempts, error=error
        )
    run = _simulate(mission, sim, layout, np.random.default_rng(noise_ss))
    return _measure(mission, sim, seed, layout, run, record)


def _plan_layout(
    mission: Mission,
    sim: PaperSimParams,
    layout_rng: np.random.Generator,
    plan_ss: np.random.SeedSequence,
) -> tuple[_Layout | None, int, str]:
    """Draw layouts until one plans (at most ``sim.layout_attempts``): (layout or None,
    attempts, the last planning error)."""
    speed_range = mission.random_layout.obstacle_speed_mps
    grown = _grown_safe_zone(mission, sim.obstacle_safe_margin_m)
    zone = _box(mission.zone)
    goal = np.asarray(mission.goal_m, dtype=float)
    error = ""
    for attempts in range(1, sim.layout_attempts + 1):
        starts, centers, radii = random_scenario(grown, layout_rng)
        velocities = random_velocities(layout_rng, len(radii), speed_range)
        ids = [f"robot{i + 1}" for i in range(len(starts))]
        world = World2D(*zone, centers_m=centers, radii_m=radii)
        try:
            plans = plan_paths(
                ids,
                starts,
                goal,
                world,
                mission.planner,
                mission.smoothing,
                int(plan_ss.generate_state(attempts)[-1]),
            )
        except PlanningError as err:
            error = f"layout {attempts}: {err}"
            continue
        return (
            _Layout(starts, centers, np.ascontiguousarray(radii), velocities, plans, attempts),
            attempts,
            error,
        )
    return None, sim.layout_attempts, error


def _simulate(
    mission: Mission, sim: PaperSimParams, layout: _Layout, noise_rng: np.random.Generator
) -> _Run:
    """The epoch loop: APF forces at every robot, a step of ``step_rate`` times the force
    (clipped to ``max_step_m``, kept in the zone), the obstacles moved."""
    apf = mission.apf
    zone, safe_box = _box(mission.zone), _box(mission.safe_zone)
    margin = sim.obstacle_safe_margin_m
    keep_out = (
        safe_box[0] - margin,
        safe_box[1] + margin,
        safe_box[2] - margin,
        safe_box[3] + margin,
    )
    goal = np.asarray(mission.goal_m, dtype=float)
    follower = PathFollower.for_params([p.smooth_path_m for p in layout.plans], apf)
    radii, centers, velocities = layout.radii, layout.centers, layout.velocities
    n, max_epochs = len(layout.starts), sim.max_epochs
    workspace = ApfWorkspace(n, radii, apf)
    traj = np.empty((max_epochs + 1, n, 2))
    obs_traj = np.empty((max_epochs + 1, len(radii), 2))
    step_times = np.empty(max_epochs)
    pos = np.ascontiguousarray(layout.starts, dtype=float)
    traj[0], obs_traj[0] = pos, centers
    lo = np.array([zone[0], zone[2]]) + apf.robot_radius_m
    hi = np.array([zone[1], zone[3]]) - apf.robot_radius_m
    tol_sq = sim.goal_tolerance_m**2
    clipped = epochs = 0
    success = False
    perf = time.perf_counter
    while epochs < max_epochs:
        t0 = perf()
        safe = in_box_mask(pos, *safe_box)
        local_goals = follower.advance(pos)
        forces = apf_step(pos, local_goals, goal, centers, radii, safe, apf, noise_rng, workspace)
        step_times[epochs] = perf() - t0
        d = pos - goal
        near = safe & (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= tol_sq)
        total, nudge = _perturbed(forces, sim, apf, safe, epochs)
        settled = _at_equilibrium(forces, total, sim, apf) & near
        if np.all(settled):
            success = True
            break
        step, n_clipped = _move(total, sim)
        clipped += n_clipped
        if nudge is not None:
            step += nudge
        if sim.hold_at_equilibrium:
            step[settled] = 0.0
        pos = np.clip(pos + step, lo, hi)
        centers, velocities = move_obstacles(
            centers, velocities, radii, zone, keep_out, sim.epoch_s
        )
        epochs += 1
        traj[epochs], obs_traj[epochs] = pos, centers
    return _Run(traj[: epochs + 1], obs_traj[: epochs + 1], step_times, epochs, success, clipped)


def _perturbed(
    forces: ApfForces, sim: PaperSimParams, apf: ApfParams, safe: np.ndarray, epoch: int
) -> tuple[np.ndarray, np.ndarray | None]:
    """The total force with eqs. 6-7's perturbation read as ``sim`` says, and the part of the
    perturbation that goes into the move directly (``perturbation_into: step``) or None.

    The draw is always the APF's own (``forces.perturbation``), so the random stream is the
    same under every reading."""
    default = (
        sim.perturbation_into == "force"
        and sim.perturbation_components == "independent"
        and sim.perturbation_period == 1
    )
    if default:
        return forces.total, None
    pert = forces.perturbation.copy()
    if sim.perturbation_components == "shared":
        pert[:, 1] = pert[:, 0]
    if epoch % sim.perturbation_period:
        pert[:] = 0.0
    unperturbed = forces.total - forces.perturbation
    if sim.perturbation_into == "step":
        return unperturbed, pert
    if sim.perturbation_into == "attraction":
        pert[safe] *= apf.safe_attraction_factor
    return unperturbed + pert, None


def _move(total: np.ndarray, sim: PaperSimParams) -> tuple[np.ndarray, int]:
    """One epoch's move from the force (``sim.step``), limited to ``max_step_m``; returns the
    moves and how many were limited."""
    step = sim.step_rate * total
    length = np.hypot(step[:, 0], step[:, 1])
    if sim.step == "unit":
        moving = length > 0.0
        step[moving] *= (sim.step_rate / length[moving])[:, None]
        length = np.where(moving, sim.step_rate, 0.0)
    too_long = length > sim.max_step_m
    if too_long.any():
        step[too_long] *= (sim.max_step_m / length[too_long])[:, None]
    return step, int(too_long.sum())


def _at_equilibrium(
    forces: ApfForces, total: np.ndarray, sim: PaperSimParams, apf: ApfParams
) -> np.ndarray:
    """Each robot's equilibrium test: the unperturbed force (the APF's own test) or, with
    ``equilibrium_force: perturbed``, the force the robot moves by (``total``, the
    perturbation included as ``sim`` reads it) below the threshold."""
    if sim.equilibrium_force == "perturbed":
        return np.hypot(total[:, 0], total[:, 1]) < apf.equilibrium_threshold
    return forces.at_equilibrium


def _measure(
    mission: Mission, sim: PaperSimParams, seed: int, layout: _Layout, run: _Run, record: bool
) -> SeedResult:
    """The paper's measures of a run (smoothness, collisions, contacts, distances, lengths)."""
    traj, obs_traj, radii = run.traj, run.obs_traj, layout.radii
    n = traj.shape[1]
    pair = metrics.robot_pair_distances_m(traj) if n > 1 else np.full((1, 1), np.inf)
    clear = metrics.obstacle_clearances_m(traj, obs_traj, radii) if len(radii) else None
    trace = None
    if record:
        trace = Trace(
            traj,
            obs_traj,
            radii,
            [p.smooth_path_m for p in layout.plans],
            [p.raw_path_m for p in layout.plans],
            np.asarray(mission.goal_m, dtype=float),
            _box(mission.safe_zone),
            _box(mission.zone),
        )
    goal = np.asarray(mission.goal_m, dtype=float)
    arrival = _arrival_epochs(traj, goal, _box(mission.safe_zone), sim.goal_tolerance_m)
    return SeedResult(
        seed=seed,
        planned=True,
        success=run.success,
        epochs=run.epochs,
        smoothness_rad=_smoothness(traj, arrival, sim),
        robot_collisions=metrics.count_robot_collisions(traj, sim.collision_distance_m),
        obstacle_contacts=metrics.count_obstacle_contacts(
            traj, obs_traj, radii, sim.contact_radius_m
        ),
        min_robot_distance_m=float(pair.min()),
        min_obstacle_clearance_m=float(clear.min()) if clear is not None else float("inf"),
        path_length_m=tuple(metrics.path_length_m(traj[:, i]) for i in range(n)),
        clipped_steps=run.clipped,
        layout_attempts=layout.attempts,
        start_goal_distance_m=tuple(float(v) for v in np.hypot(*(traj[0] - goal).T)),
        arrival_epoch=tuple(int(e) for e in arrival),
        step_time_s=run.step_times[: min(run.epochs + 1, sim.max_epochs)],
        trace=trace,
    )


def _arrival_epochs(
    traj: np.ndarray, goal: np.ndarray, safe_box: tuple[float, float, float, float], tol_m: float
) -> np.ndarray:
    """(N,) each robot's first epoch inside the safe zone within ``tol_m`` of the goal (the
    run's last epoch if never)."""
    x, y = traj[..., 0], traj[..., 1]
    d = np.hypot(x - goal[0], y - goal[1])
    x0, x1, y0, y1 = safe_box
    near = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1) & (d <= tol_m)
    return np.where(near.any(axis=0), np.argmax(near, axis=0), traj.shape[0] - 1)


def _resampled(path: np.ndarray, spacing_m: float) -> np.ndarray:
    """A ``(T, 2)`` path resampled at ``spacing_m`` of arc length (its first point first)."""
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    t = np.arange(0.0, s[-1], spacing_m)
    return np.stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])], axis=1)


def _smoothness(traj: np.ndarray, arrival: np.ndarray, sim: PaperSimParams) -> tuple[float, ...]:
    """Table II's smoothness of each robot over ``sim.smoothness_span``, per epoch or per path
    sample (``sim.smoothness_spacing_m``)."""
    out = []
    for i in range(traj.shape[1]):
        path = traj[:, i]
        if sim.smoothness_span == "to_arrival":
            path = path[: arrival[i] + 1]
        elif sim.smoothness_span == "after_arrival":
            path = path[arrival[i] :]
        if sim.smoothness_spacing_m > 0.0 and len(path) > 1:
            path = _resampled(path, sim.smoothness_spacing_m)
        out.append(float(metrics.path_smoothness(path)))
    return tuple(out)
