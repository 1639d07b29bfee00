"""Evidence for the flight controller's defaults (docs/flight.md), as three small experiments.

1. ``spacing``: horizontal distance between the Table III UAVs at the goal for APF robot radii
   of 5 and 12 cm (navigator only, perfect tracking: each UAV at its reference).
2. ``gain``: Table III in ``--sim`` with cf1's link dropped 2 s into the navigation and the
   ``continue`` policy, for velocity gains 2.0 and 0.5: does the mission reach its end
   condition, and how long does it take?
3. ``settle``: ``missions/swarm10.yaml`` in ``--sim`` with the settle test off (distance 0) and
   on (the default): does the crowd at the goal end the mission?

    python -m rrtapf_flight.bench.flight_choices [--only spacing gain settle]

Experiments 2 and 3 fly the simulator (about 3 minutes together).
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.mission import Mission, load_mission
from rrtapf_flight.planning.plan import plan_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.sim import LinkDrop

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def goal_spacing_m(mission: Mission, max_ticks: int = 3000) -> tuple[float, float]:
    """(closest horizontal pair distance, seconds) when every UAV is at the goal."""
    navigator = Navigator(mission, [p.smooth_path_m for p in plan_mission(mission)], mission.seed)
    measured = mission.starts_m()[:, :2].copy()
    for _ in range(max_ticks):
        out = navigator.tick(measured)
        measured = out.references.position_m.copy()
        if out.at_goal.all():
            break
    delta = measured[:, None, :] - measured[None, :, :]
    distance = np.hypot(delta[..., 0], delta[..., 1])
    distance[np.diag_indices(len(measured))] = np.inf
    return float(distance.min()), navigator.ticks / mission.control.rate_hz


def _fly(mission: Mission, time_limit_s: float, faults: tuple = ()) -> tuple[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        report = fly_mission(
            mission,
            FlightOptions(
                sim=True,
                status=False,
                log_path=str(Path(tmp) / "f.mcap"),
                time_limit_s=time_limit_s,
                sim_faults=faults,
            ),
        )
    duration = report.navigation.duration_s if report.navigation else float("nan")
    return report.outcome, duration


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rrtapf_flight.bench.flight_choices", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--only",
        nargs="+",
        choices=("spacing", "gain", "settle"),
        default=["spacing", "gain", "settle"],
    )
    args = parser.parse_args(argv)
    table3 = load_mission(str(MISSIONS / "table3.yaml"))
    if "spacing" in args.only:
        print("1. Table III at the goal (navigator, perfect tracking)")
        for radius_m in (0.05, 0.12):
            mission = replace(table3, apf=replace(table3.apf, robot_radius_m=radius_m))
            spacing, seconds = goal_spacing_m(mission)
            print(
                f"   robot radius {radius_m * 100:.0f} cm: closest pair {spacing:.3f} m apart "
                f"horizontally, at the goal after {seconds:.1f} s"
            )
    if "gain" in args.only:
        print("2. Table III --sim, cf1's link dropped at 2 s, policy continue, limit 40 s")
        keep_going = replace(table3, safety=replace(table3.safety, on_link_loss="continue"))
        drop = ((int(2 * table3.control.rate_hz), 0, LinkDrop()),)
        for gain in (2.0, 0.5):
            mission = replace(keep_going, control=replace(keep_going.control, velocity_gain=gain))
            outcome, seconds = _fly(mission, 40.0, drop)
            print(f"   velocity gain {gain}: {outcome} after {seconds:.1f} s")
    if "settle" in args.only:
        print("3. swarm10 --sim, limit 60 s")
        swarm = load_mission(str(MISSIONS / "swarm10.yaml"))
        for label, distance_m in (("off", 0.0), ("on (default)", swarm.control.settle_distance_m)):
            mission = replace(swarm, control=replace(swarm.control, settle_distance_m=distance_m))
            outcome, seconds = _fly(mission, 60.0)
            print(f"   settle test {label}: {outcome} after {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
