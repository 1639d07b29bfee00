"""Table I scenarios as missions, the simulation's own parameters, and Table II's values.

The scenarios are the mission files ``missions/paper-low.yaml`` and ``missions/paper-high.yaml``
(the paper's grid units read as metres, ``units: m``). What the mission model does not hold
(epoch length, step rate, epoch budget, what "near the goal" means) is in
:class:`PaperSimParams`.
"""

from __future__ import annotations

from dataclasses import dataclass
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
