"""``rrtapf replay LOG``: what a flight log says happened, figures, CSV, a re-run of the controller.

Modes (they combine): the flight report (default; ``--json`` for one JSON document), ``--plot
DIR`` (the paper's figures), ``--export csv DIR`` (one CSV per channel), ``--rerun`` (the
recorded inputs through today's controller; its comparison replaces the report on stdout).
Exit status: 0; 1 when ``--rerun`` finds a difference above ``--tolerance``; 2 for a file that is
not a flight log, or one from a newer format (one line on stderr, from the CLI).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from rrtapf_flight.commands import args as arg_types
from rrtapf_flight.errors import UsageError


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "replay",
        help="report, plot, export or re-run a flight log",
        description="Turn a flight log written by 'rrtapf fly' into a flight report (metrics of "
        "the paper's Table II and Fig. 8, loop and packet statistics, safety events), figures "
        "like the paper's, CSV files, or a re-run of the controller on the recorded poses.",
    )
    parser.add_argument("log", metavar="LOG", help="flight log (.mcap)")
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the report (or with --rerun its comparison) as JSON",
    )
    parser.add_argument(
        "--plot",
        metavar="DIR",
        type=arg_types.output_dir,
        default=None,
        help="write Figs. 2/3, 4, 5, 7, 8 as PNG files into DIR",
    )
    parser.add_argument(
        "--export",
        nargs=2,
        metavar=("FORMAT", "DIR"),
        default=None,
        help="write one file per channel into DIR (FORMAT: csv)",
    )
    parser.add_argument(
        "--rerun",
        action="store_true",
        help="re-run today's controller on the recorded inputs and compare",
    )
    parser.add_argument(
        "--tolerance",
        type=arg_types.non_negative_number,
        default=0.0,
        metavar="X",
        help="--rerun: largest difference that still matches (default 0: exact)",
    )
    parser.add_argument(
        "--collision-distance",
        type=arg_types.positive_number,
        default=None,
        metavar="M",
        help="collision rule: horizontal centre distance below M metres "
        "(default: the mission's control.min_separation)",
    )
    parser.add_argument(
        "--spacing",
        type=arg_types.non_negative_number,
        default=None,
        metavar="M",
        help="measure path smoothness and distance flown on points M metres "
        "apart (default 0.05; 0: every sample)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rrtapf_flight.flightlog import read_flight_log
    from rrtapf_flight.replay.report import (
        DEFAULT_SPACING_M,
        ReplayOptions,
        build_report,
        format_report,
        time_origin_ns,
    )
    from rrtapf_flight.replay.series import flight_series

    if args.export is not None and args.export[0].lower() != "csv":
        raise UsageError(f"--export {args.export[0]}: the only format is csv")
    if args.plot is not None:
        from rrtapf_flight.plots.replay_plot import require_matplotlib

        require_matplotlib()

    log = read_flight_log(args.log)
    series = flight_series(log)
    if log.truncated:
        print(
            f"rrtapf: {log.path}: the log is truncated (its writer did not close it); "
            "replaying up to its last complete record",
            file=sys.stderr,
        )
    options = ReplayOptions(
        collision_distance_m=args.collision_distance,
        smoothness_spacing_m=DEFAULT_SPACING_M if args.spacing is None else args.spacing,
    )
    files: list[str] = []
    if args.plot is not None:
        from rrtapf_flight.plots.replay_plot import moving_overlay, plot_all

        mission = log.mission()
        plans = [log.paths(u.id) for u in mission.uavs if u.id in log.plans()]
        try:
            files += plot_all(args.plot, mission, plans, series, moving_overlay(log, series))
        except OSError as exc:
            raise UsageError(f"--plot {args.plot}: cannot write: {exc.strerror or exc}") from None
    if args.export is not None:
        from rrtapf_flight.replay.export import export_csv

        files += export_csv(log, args.export[1], time_origin_ns(log, series))

    status = 0
    if args.rerun:
        from rrtapf_flight.replay.rerun import format_rerun, rerun

        result = rerun(log, args.tolerance, series)
        document = {"log": str(log.path), "truncated": log.truncated, **result.as_dict()}
        text = format_rerun(document)
        status = 0 if result.matches else 1
    else:
        document = build_report(log, options, series)
        text = format_report(document)
    if files:
        document["files"] = files
    if args.json:
        print(json.dumps(_json_safe(document), indent=2, allow_nan=False))
    else:
        print(text)
        for path in files:
            print(f"wrote {path}")
    return status


def _json_safe(value: Any) -> Any:
    """Strict JSON: non-finite floats become null."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value
