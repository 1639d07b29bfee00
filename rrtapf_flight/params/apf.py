"""Tunables of the improved APF (eqs. 4-11) and every open point the paper leaves.

Fields ending in ``_m`` are lengths in metres; in a mission file they are written without the
suffix, in the mission's units.

**Length unit.** Eqs. 8-9 are not scale-free (``1/rho^2`` and ``rho^n`` change by orders of
magnitude between centimetres and metres), so the equations are evaluated with every length
expressed in multiples of ``length_unit_m``: the paper's grid unit. ``paper-sim`` uses 1 m (the
grid units read as metres); the defaults below are the paper-sim values with a unit of 1 cm,
the unit the paper's flight experiment (Table III) is written in. Forces are therefore in
"paper force units" (``k_att`` times a length in units) everywhere, whatever the mission's
units, and Table I's gains and thresholds keep their meaning.

docs/method.md gives the evidence for each default.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

GoalDistance = Literal["local", "final", "final_scaled"]
GoalGradient = Literal["unit", "exact"]
RobotRepulsion = Literal["plain", "eq9"]
RobotRepulsionFrom = Literal["reference", "measured", "blend"]
PerturbationSchedule = Literal["every_step", "when_stuck", "never"]


@dataclass(frozen=True)
class ApfParams:
    length_unit_m: float = field(default=0.01, metadata={"min": 0.001, "max": 10.0})
    """The paper's length unit: all lengths enter eqs. 4-11 divided by this (see module doc)."""
    k_att: float = 0.5
    """K_att of eqs. 4-5 (Table I: 0.5)."""
    eta: float = 0.5
    """eta of eqs. 8-9 for obstacles (Table I: 0.5)."""
    influence_m: float = field(default=0.25, metadata={"min": 0.0, "min_exclusive": True})
    """rho_0 of eqs. 8-10, the influence distance (Table I: 25 units), from the surface."""
    n: float = 2.0
    """Exponent n of the goal-distance factor rho^n(q, q_g) of eqs. 8-9 (the paper: typically 2)."""
    goal_distance: GoalDistance = "final_scaled"
    """What rho(q, q_g) of eqs. 8-9 measures: "local" (distance to the local goal on the path),
    "final" (raw distance to the final goal, in units) or "final_scaled" (distance to the final
    goal divided by ``goal_scale_m``)."""
    goal_scale_m: float = field(default=0.25, metadata={"min": 0.0, "min_exclusive": True})
    """Length scale of ``goal_distance = "final_scaled"`` (default: the influence distance)."""
    goal_gradient: GoalGradient = "unit"
    """Eq. 9's second term, ``(n/2) eta A^2 rho_g^(n-1) a2``: "unit" takes a2 as a unit vector
    towards the goal, as printed, which is the gradient of eq. 8 only when rho_g is the raw
    distance; "exact" multiplies it by d rho_g / d|q - q_g| (1 / ``goal_scale`` for
    "final_scaled"), the true negative gradient of eq. 8 with the rho_g used."""
    distance_factor_m: float = field(default=0.02, metadata={"min": 0.0, "min_exclusive": True})
    """d of eqs. 4-5: quadratic attraction within d of the local goal, conical (|F| = d K_att)
    beyond. At least ``lookahead_m``, so that following the path uses the quadratic branch."""
    lookahead_m: float = 0.02
    """The local goal ("the second point of the smoothed path") lies this far ahead, along the
    path, of the path point nearest the robot."""
    follower_window_m: float = 0.04
    """How far ahead along the path the follower searches for the nearest point each step."""
    robot_radius_m: float = 0.01
    """Robot radius used by the APF: distances to obstacles and robots are measured surface to
    surface. paper-sim uses 1 unit: the robot's disc (0.5, half the collision distance) plus a
    0.5 margin (docs/method.md)."""
    min_distance_m: float = 0.001
    """Surface distances are clamped to at least this (eq. 9 is singular at contact)."""
    robot_repulsion: RobotRepulsion = "plain"
    """Law for robot-robot repulsion: "plain" = eta_robot (1/rho - 1/R) / rho^2 away from the
    neighbour (Khatib's, without the goal factor), or "eq9" = eq. 9 itself with rho_0 = R."""
    eta_robot: float = 0.5
    """Gain of robot-robot repulsion."""
    robot_repulsion_from: RobotRepulsionFrom = "reference"
    """In flight, where another UAV repels from: its "reference" (the point the APF moves,
    where its force is evaluated), its "measured" pose (a UAV pushed off its reference is seen
    where it is), or the midpoint of the two ("blend"). A UAV without a fresh pose repels from
    its reference. The paper simulation has no references: robots repel from their positions."""
    sensing_range_m: float = 0.1
    """R: other robots repel when their surface is within this distance (Fig. 1)."""
    safe_attraction_factor: float = 0.5
    """Inside the safe zone the attraction is multiplied by this (Section III-A: reduced)."""
    safe_robot_repulsion_factor: float = 3.0
    """Inside the safe zone robot-robot repulsion is multiplied by this (Section III-A)."""
    equilibrium_threshold: float = 0.03
    """Force equilibrium when the unperturbed total force is below this (Table I: 0.03 / 0.035).
    Also the force below which a robot counts as stuck for ``perturbation = "when_stuck"``."""
    perturbation_amplitude: float = 0.1
    """Eqs. 6-7: each force component gets (rand() - 0.5) * amplitude (the paper: 0.1)."""
    perturbation: PerturbationSchedule = "when_stuck"
    """When eqs. 6-7 apply: "every_step" (the paper's simulation), "when_stuck" (only to robots
    outside the safe zone whose unperturbed force is below the equilibrium threshold) or
    "never"."""
