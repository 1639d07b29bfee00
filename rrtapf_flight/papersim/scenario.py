"""Table I scenarios as missions, the simulation's own parameters, and Table II's values.

The scenarios are the mission files ``missions/paper-low.yaml`` and ``missions/paper-high.yaml``
(the paper's grid units read as metres, ``units: m``). What the mission model does not hold
(epoch length, step rate, epoch budget, what "near the goal" means) is in
:class:`PaperSimParams`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from rrtapf_flight.errors import UsageError
from rrtapf_flight.mission.loader import load_mission
from rrtapf_flight.mission.model import Mission

Scenario = Literal["low", "high"]
SCENARIOS: tuple[str, ...] = ("low", "high")

PAPER_TABLE2: dict[str, dict[str, object]] = {
    "low": {"smoothness": (0.2648, 0.2497, 0.1428), "collisions": 0.00},
    "high": {
        "smoothness": (0.3038, 0.2075, 0.2601, 0.1894, 0.1144, 0.0815),
        "collisions": 0.10,
    },
}
"""Table II: average path smoothness of each robot (rad) and average total collisions."""

PAPER_STEP_TIME_S: dict[str, tuple[float, float]] = {"low": (0.01, 0.02), "high": (0.02, 0.04)}
"""Section III-E1: the paper's per-step computation time range (MATLAB R2022a, i5-12400)."""


@dataclass(frozen=True)
class PaperSimParams:
    """The kinematic simulation of Section III (lengths in the mission's metres = grid units).

    One epoch is ``epoch_s`` = 1 s of simulated time, so speeds in the mission file
    (``obstacle_speed``) are grid units per epoch. Each epoch every robot moves by
    ``step_rate * F_total`` (Table I's "step rate" read as the integration gain), limited to
    ``max_step_m``; obstacles move by their velocity and bounce off the zone's walls and off the
    safe zone's border (they never enter it).
    """

    step_rate: float = 0.05
    """Table I: displacement per epoch = step_rate x force (units per force unit)."""
    max_epochs: int = 10000
    """Table I: the epoch budget of one run."""
    epoch_s: float = 1.0
    """Simulated time per epoch."""
    max_step_m: float = 0.1
    """Speed limit: largest displacement of a robot in one epoch (twice the cruise step of
    0.05 x |F_att| = 0.05; reached only near contact, where eq. 9 is too stiff for the step)."""
    obstacle_safe_margin_m: float = 1.0
    """Obstacles bounce off the safe zone grown by this margin (a robot disc inside the safe
    zone, which ignores obstacles, can then never touch one)."""
    equilibrium_force: Literal["unperturbed", "perturbed"] = "unperturbed"
    """Which force the end-of-run equilibrium test looks at; "perturbed" (eqs. 6-7 included)
    exists only to show why the unperturbed one is the right choice (docs/method.md)."""
    layout_attempts: int = 5
    """A layout in which the planner finds no path for some robot is redrawn (from the same
    seed's stream) up to this many times; the paper's layouts are all navigable."""
    goal_tolerance_m: float = 5.0
    """A robot is "near the goal" within this distance of it (and inside the safe zone)."""
    collision_distance_m: float = 1.0
    """Section III-E2: two robots closer than this (centre to centre) collide."""
    contact_radius_m: float = 0.5
    """A robot is a disc of this radius for robot-obstacle contacts (half the collision
    distance); the APF's own ``robot_radius_m`` may add a margin to it."""
    step: Literal["force", "unit"] = "force"
    """How the force becomes a move: "force" = ``step_rate * F_total`` (Table I's step rate as
    the integration gain, limited to ``max_step_m``); "unit" = ``step_rate * F_total /
    |F_total|``, a move of exactly ``step_rate`` units in the force's direction every epoch
    (the step rate as a speed, as in many APF codes)."""
    perturbation_into: Literal["force", "attraction", "step"] = "force"
    """Where eqs. 6-7's perturbation enters: "force" = added to the total force (eq. 11 + 6-7);
    "attraction" = added to F_att as eqs. 6-7 print it, so that the safe zone's reduced
    attraction (``safe_attraction_factor``) reduces it too; "step" = added, in units, to the
    move itself after the step rate (so it is 1 / step_rate = 20x larger)."""
    perturbation_components: Literal["independent", "shared"] = "independent"
    """"independent": one rand() per component, eqs. 6 and 7 each their own; "shared": the
    x draw used for both components (``F + (rand() - 0.5) * 0.1`` on a 2-vector in MATLAB),
    a perturbation along the diagonal (1, 1) only."""
    hold_at_equilibrium: bool = False
    """A robot at equilibrium near the goal holds still for that epoch (it is "considered to
    be in a state of force equilibrium", Section III-A2, and its update is saved, which would
    explain Fig. 5's compute time falling as the robots settle); False: every robot moves
    every epoch until all are at equilibrium."""
    smoothness_span: Literal["run", "to_arrival", "after_arrival"] = "run"
    """Which epochs Table II's smoothness averages over: the whole "run" (the jitter at the
    goal under the every-step perturbation included), "to_arrival" (from the start to the
    robot's first epoch near the goal: inside the safe zone and within ``goal_tolerance_m``)
    or "after_arrival" (the rest: the jitter at the goal alone)."""
    smoothness_spacing_m: float = field(default=0.0, metadata={"min": 0.0})
    """0: heading change between consecutive epochs' moves; > 0: between consecutive samples
    of the executed path resampled at this arc-length spacing (the angle per path sample
    rather than per epoch)."""
    perturbation_period: int = field(default=1, metadata={"min": 1})
    """The perturbation is applied every ``perturbation_period``-th epoch (Section II-B2:
    "periodically adding"); 1 = every epoch (with the APF's ``every_step`` schedule)."""


def missions_dir() -> Path:
    """The repository's ``missions/`` folder (the package is installed editable)."""
    return Path(__file__).resolve().parents[2] / "missions"


def scenario_path(scenario: str) -> Path:
    if scenario not in SCENARIOS:
        raise UsageError(f"unknown scenario {scenario!r} (known: {', '.join(SCENARIOS)})")
    return missions_dir() / f"paper-{scenario}.yaml"


def load_scenario(scenario: str) -> Mission:
    """The Table I mission of ``scenario`` ("low" or "high"), loaded and validated."""
    path = scenario_path(scenario)
    if not path.exists():
        raise UsageError(f"scenario file {path} is missing")
    mission = load_mission(str(path))
    if mission.random_layout is None:
        raise UsageError(f"{path}: a paper-sim scenario needs a random_layout")
    return mission
