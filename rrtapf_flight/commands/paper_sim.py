"""``rrtapf paper-sim --scenario low|high --seeds N``: the paper's simulation study (Section III).

Runs N random layouts of a Table I scenario (seeds S .. S + N - 1) in parallel worker processes
and prints Table II's metrics as distributions over the seeds, next to the paper's values.
``--plot DIR`` draws figures like the paper's Figs. 2, 4 and 5 for the first seed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from rrtapf_flight.commands import args as arg_types
from rrtapf_flight.errors import UsageError


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "paper-sim",
        help="reproduce the paper's simulation study (Table I scenarios, Table II metrics)",
        description="Simulate the paper's low / high density scenarios (Section III, Table I) "
        "for many random seeds and print Table II's metrics (path smoothness, collisions) "
        "beside the paper's values, with the share of runs that reach force equilibrium "
        "near the goal, the epochs used and the compute time per step.",
    )
    parser.add_argument(
        "--scenario",
        choices=("low", "high"),
        default="low",
        help="Table I scenario (missions/paper-<scenario>.yaml; default low)",
    )
    parser.add_argument(
        "--mission",
        metavar="FILE",
        default=None,
        help="use this mission file (with a random_layout) instead",
    )
    parser.add_argument(
        "--seeds",
        type=arg_types.int_in(1, 100_000),
        default=10,
        metavar="N",
        help="number of random layouts (default 10)",
    )
    parser.add_argument(
        "--first-seed",
        type=arg_types.non_negative_int,
        default=0,
        metavar="S",
        help="first seed (default 0)",
    )
    parser.add_argument(
        "--workers",
        type=arg_types.int_in(1, 256),
        default=None,
        metavar="K",
        help="worker processes (default: the number of CPUs)",
    )
    parser.add_argument(
        "--max-epochs",
        type=arg_types.int_in(1, 1_000_000),
        default=None,
        metavar="E",
        help="epoch budget per run (default: Table I's 10000)",
    )
    parser.add_argument(
        "--plot",
        metavar="DIR",
        type=arg_types.output_dir,
        default=None,
        help="write Fig. 2/4/5-like PNGs for the first seed into DIR",
    )
    parser.add_argument(
        "--preset",
        choices=("rrtapf", "paper-literal"),
        default="rrtapf",
        help="rrtapf: the scenario file's choices (docs/method.md); "
        "paper-literal: every open choice as the paper prints it",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        dest="settings",
        help="change one choice after the preset, e.g. goal_gradient=exact, "
        "sim.max_step_m=1, planner.goal_bias=0.1 (repeatable)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from rrtapf_flight.mission import load_mission
    from rrtapf_flight.papersim.presets import PRESETS, apply_preset, apply_settings
    from rrtapf_flight.papersim.report import format_summary, summarize
    from rrtapf_flight.papersim.runner import ProgressBar, run_seeds
    from rrtapf_flight.papersim.scenario import PaperSimParams, load_scenario
    from rrtapf_flight.papersim.sim import run_seed

    if args.plot is not None:
        from rrtapf_flight.plots.papersim_plot import require_matplotlib

        require_matplotlib()
    if args.mission is not None:
        mission = load_mission(args.mission)
        if mission.random_layout is None:
            raise UsageError(f"{args.mission}: paper-sim needs a mission with a random_layout")
        scenario = mission.name
    else:
        mission = load_scenario(args.scenario)
        scenario = args.scenario
    params = PaperSimParams()
    if args.max_epochs is not None:
        params = dataclasses.replace(params, max_epochs=args.max_epochs)
    mission, params = apply_preset(mission, params, args.preset)
    mission, params = apply_settings(mission, params, args.settings)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    bar = ProgressBar(len(seeds), f"paper-sim {scenario}")
    results = run_seeds(
        mission, seeds, params, args.workers or os.cpu_count(), on_result=lambda _r: bar.update()
    )
    bar.close()
    summary = summarize(args.scenario if args.mission is None else scenario, results)
    summary["preset"] = args.preset
    summary["settings"] = [*PRESETS[args.preset], *args.settings]
    if args.plot is not None:
        from rrtapf_flight.plots.papersim_plot import plot_all

        recorded = run_seed(mission, seeds[0], params, record=True)
        try:
            summary["plots"] = plot_all(args.plot, recorded)
        except OSError as exc:
            raise UsageError(f"--plot {args.plot}: cannot write: {exc.strerror or exc}") from None
    if args.json:
        summary["runs"] = [r.deterministic() for r in results]
        json.dump(summary, sys.stdout, indent=1, default=float)
        sys.stdout.write("\n")
    else:
        print(format_summary(summary))
        for path in summary.get("plots", []):
            print(f"wrote {path}")
    return 0
