"""``rrtapf rehearse MISSION... [--quick] [--case LABEL]... [--list] [--jobs K] [--json]``: every
fault, on the simulator.

Before flying a mission on real Crazyflies, fly it on the simulated ones under every fault kind
the simulator injects (at several times, on several UAVs) and under every signal in every phase,
and check that each run ends with every UAV on the floor (ground truth), no crash, no traceback,
a readable log with its outcome, and an exit status that says what happened
(:mod:`rrtapf_flight.rehearsal`). Exit status 0 when every run passed, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from rrtapf_flight.commands import args as arg_types

DEFAULT_JOBS = max(1, (os.cpu_count() or 2) // 2)
"""A flight uses about two CPUs (its loop, cflib's threads, the simulated drones): on a 2-CPU
machine two at a time made swarm10's loop overrun 25 times in a row and abort (land_all)."""


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "rehearse",
        help="fly a mission on the simulator under every fault and signal",
        description="Fly MISSION with rrtapf fly --sim once per fault (link drop, radio stall, "
        "packet loss, latency, Lighthouse loss, low battery; several times and UAVs) and per "
        "signal and phase, and check that every run lands every UAV (ground truth), without "
        "a crash or a traceback, with a readable log whose outcome the exit status matches.",
    )
    parser.add_argument("missions", nargs="+", metavar="MISSION", help="mission YAML file(s)")
    parser.add_argument(
        "--quick", action="store_true", help="six cases on the first mission (what CI runs)"
    )
    parser.add_argument(
        "--case",
        action="append",
        default=[],
        metavar="LABEL",
        help="fly only the case of this label, as --list prints it (repeatable), e.g. to fly "
        "a failed case again",
    )
    parser.add_argument(
        "--list", action="store_true", help="print the cases' labels, one per line; fly nothing"
    )
    parser.add_argument(
        "--jobs",
        type=arg_types.int_in(1, 64),
        default=DEFAULT_JOBS,
        metavar="K",
        help="flights at a time (default: one per two CPUs, "
        f"{DEFAULT_JOBS} here; more starve each flight's 50 Hz loop)",
    )
    parser.add_argument(
        "--keep-logs",
        metavar="DIR",
        type=arg_types.output_dir,
        default=None,
        help="keep every run's flight log in DIR (default: discarded)",
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rrtapf_flight.mission import load_mission
    from rrtapf_flight.rehearsal import cases, rehearse, select, table

    for mission in args.missions:
        load_mission(mission)  # a bad file is one line, exit 2, before anything runs
    if args.list:
        todo = cases(args.missions, args.quick)
        for case in select(todo, args.case) if args.case else todo:
            print(case.label)
        return 0

    def progress(result: Any) -> None:
        verdict = "ok" if result.ok else "FAIL " + "; ".join(result.problems)
        print(
            f"{result.case.label}: exit {result.exit_status}, {result.outcome}, "
            f"{result.duration_s:.0f} s: {verdict}",
            file=sys.stderr,
        )

    results = rehearse(
        args.missions,
        quick=args.quick,
        jobs=args.jobs,
        progress=progress,
        logs_dir=args.keep_logs,
        only=args.case,
    )
    if args.json:
        print(json.dumps([r.as_dict() for r in results], indent=2))
    else:
        print(table(results))
    return 0 if all(r.ok for r in results) else 1
