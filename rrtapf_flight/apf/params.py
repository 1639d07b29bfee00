"""Tunables of the improved APF (eqs. 4-11) and every open point the paper leaves.

Fields ending in ``_m`` are lengths in metres; in a mission file they are written without the
suffix, in the mission's units. Force-valued fields are in the APF's force unit, which is
``k_att`` times a length in metres. docs/method.md gives the evidence for each default.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ApfParams:
    k_att: float = 0.5
    """K_att of eqs. 4-5 (Table I: 0.5)."""
    eta: float = 0.5
    """eta of eqs. 8-9 (Table I: 0.5)."""
    influence_m: float = 0.5
    """rho_0 of eqs. 8-10, the influence distance (Table I: 25 units)."""
    n: float = 2.0
    """Exponent n of the goal-distance factor of eqs. 8-9 (the paper: typically 2)."""
    distance_factor_m: float = 0.05
    """d of eqs. 4-5: quadratic attraction inside, conical outside."""
    lookahead_m: float = 0.05
    """The local goal ("second point of the smoothed path") lies this far ahead along the path."""
    sensing_range_m: float = 0.5
    """Other robots within this range repel (Fig. 1)."""
    equilibrium_threshold: float = 0.03
    """Force equilibrium when the unperturbed total force is below this (Table I: 0.03 / 0.035)."""
    perturbation_amplitude: float = 0.1
    """Eqs. 6-7: each force component gets (rand() - 0.5) * amplitude."""
    perturbation: str = "when_stuck"
    """When eqs. 6-7 apply: "every_step" (the paper's simulation), "when_stuck" or "never"."""
