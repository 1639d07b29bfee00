"""Parameter sweeps of the paper simulation: the evidence behind docs/method.md's defaults.

``python -m rrtapf_flight.papersim.sweep --scenario high --seeds 30 goal_distance=local,final``
runs every value of every ``FIELD=V1,V2,...`` (one field at a time, the others at the preset's
values, ``--preset rrtapf`` by default: the scenario file's, then any ``--set FIELD=VALUE``)
and prints a Markdown table; its last column counts the seeds whose run (every deterministic
result) differs from the first row's, so that "gives the same runs" is measured, not assumed
(``--set perturbation=when_stuck perturbation=when_stuck,never`` compares those two).
``FIELD`` is an :class:`ApfParams` field (``lookahead_m=0.1,1,2``), ``sim.FIELD`` a
:class:`PaperSimParams` field, ``planner.FIELD`` a planner parameter, or ``speed`` (the
obstacle speed range ``LO:HI``). Pairs such as ``lookahead_m+distance_factor_m=1,2`` set
several fields to the same value (:func:`rrtapf_flight.papersim.presets.apply`).
"""

from __future__ import annotations

import argparse
import os
import sys

from rrtapf_flight.papersim.presets import apply, apply_preset, apply_settings
from rrtapf_flight.papersim.report import summarize
from rrtapf_flight.papersim.runner import ProgressBar, run_seeds
from rrtapf_flight.papersim.scenario import PaperSimParams, load_scenario


def sweep(
    scenario: str,
    seeds: int,
    specs: list[str],
    workers: int | None,
    preset: str = "rrtapf",
    settings: tuple[str, ...] = (),
) -> list[dict]:
    base, base_sim = apply_preset(load_scenario(scenario), PaperSimParams(), preset)
    base, base_sim = apply_settings(base, base_sim, settings)
    rows = []
    for spec in specs:
        field, _, values = spec.partition("=")
        for text in values.split(","):
            mission, sim = apply(base, base_sim, field, text)
            bar = ProgressBar(seeds, f"{scenario} {field}={text}")
            results = run_seeds(
                mission, range(seeds), sim, workers, on_result=lambda _r, b=bar: b.update()
            )
            bar.close()
            s = summarize(scenario, results)
            runs = {r.seed: r.deterministic() for r in results}
            rows.append({"field": field, "value": text, **s, "runs_by_seed": runs})
    first = rows[0]["runs_by_seed"] if rows else {}
    for row in rows:
        row["runs_differing_from_first"] = sum(
            run != first.get(seed) for seed, run in row["runs_by_seed"].items()
        )
    return rows


def format_markdown(scenario: str, rows: list[dict]) -> str:
    lines = [
        f"| {scenario}: setting | success | collisions/run | contacts/run (runs) "
        "| smoothness median [p5, p95] | epochs median | min clearance median "
        "| min robot distance median [p5] | runs unlike the first row's |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        sm = r["smoothness_all_rad"]
        lines.append(
            f"| {r['field']}={r['value']} | {100 * r['success_share']:.0f} % "
            f"| {r['robot_collisions_mean']:.2f} | {r['obstacle_contacts_mean']:.2f} "
            f"({r['runs_with_obstacle_contact']}) | {sm['median']:.3f} "
            f"[{sm['p5']:.3f}, {sm['p95']:.3f}] | {r['epochs']['median']:.0f} "
            f"| {r['min_obstacle_clearance_m']['median']:.2f} "
            f"| {r['min_robot_distance_m']['median']:.2f} [{r['min_robot_distance_m']['p5']:.2f}] "
            f"| {r['runs_differing_from_first']} of {r['seeds']} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rrtapf_flight.papersim.sweep")
    parser.add_argument("--scenario", choices=("low", "high"), default="low")
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--preset", default="rrtapf", help="the settings swept from")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        dest="settings",
        metavar="FIELD=VALUE",
        help="a base setting after the preset",
    )
    parser.add_argument("specs", nargs="+", metavar="FIELD=V1,V2")
    args = parser.parse_args(argv)
    rows = sweep(
        args.scenario, args.seeds, args.specs, args.workers, args.preset, tuple(args.settings)
    )
    print(format_markdown(args.scenario, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
