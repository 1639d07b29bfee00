"""``rrtapf bench``: every benchmark of the project, medians and tails, and the machine.

Sections (each also runs alone as ``python -m rrtapf_flight.bench.<name>``):

- ``apf``: one APF step for N = 3, 6, 30, 100 robots and M = 10, 20, 200 obstacles, beside a
  plain Python loop and a naive numpy version, and the curve over N = 1 to 300;
- ``planner``: RRT + smoothing per Table III UAV, success rates, OMPL's RRT when installed;
- ``papersim``: paper-sim runs (low and high density);
- ``sim``: the simulator's achieved log rate and CPU with 3 and 10 drones;
- ``flight``: the 50 Hz loop of ``rrtapf fly --sim`` with 3, 10, 20 and 30 UAVs, the tracking error
  with and without feed-forward, and a stalled radio link among ten (not with ``--quick``);
- ``flightlog``: the cost of writing each kind of flight-log record (10 UAVs).

Figures are printed, never asserted; ``--quick`` uses fewer repetitions.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import sys
import time
from typing import Any

SECTIONS = ("apf", "planner", "papersim", "sim", "flight", "flightlog")


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="run the benchmarks and print medians and tails",
        description="Run the project's benchmarks (APF step, planner, paper-sim, simulator, "
        "flight loop) and print medians and tails with the machine they ran on.",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        choices=SECTIONS,
        default=list(SECTIONS),
        metavar="SECTION",
        help=f"sections to run ({', '.join(SECTIONS)})",
    )
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (about 2 min)")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(func=run)


def machine() -> dict[str, Any]:
    import numpy

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "system": platform.platform(),
        "load_average": load,
    }


def _section(name: str, quick: bool) -> tuple[list[dict[str, Any]], str]:
    if name == "apf":
        from rrtapf_flight.bench import apf

        rows = apf.run(repeat=300 if quick else 2000)
        by_n = apf.curve(repeat=300 if quick else 1000)
        return [*rows, {"curve": by_n}], apf.format_rows(rows) + "\n" + apf.format_curve(by_n)
    if name == "planner":
        from rrtapf_flight.bench import planner

        rows = planner.run(repetitions=20 if quick else 100, naive=not quick)
        return rows, planner.format_rows(rows)
    if name == "papersim":
        from rrtapf_flight.bench import papersim

        rows = papersim.run(seeds=1 if quick else 3)
        return rows, papersim.format_rows(rows)
    if name == "sim":
        from rrtapf_flight.bench import sim

        rows = sim.run(duration_s=3.0 if quick else 10.0)
        return rows, sim.format_table(rows)
    if name == "flightlog":
        from rrtapf_flight.flightlog import bench as log_bench

        results = log_bench.run(2000 if quick else 20000, 10)
        table = "\n".join(
            [f"{'record':<40} {'median us':>10} {'p95 us':>10}"]
            + [
                f"{record:<40} {s['median_us']:>10.2f} {s['p95_us']:>10.2f}"
                for record, s in results.items()
            ]
        )
        return [{"record": k, **v} for k, v in results.items()], table
    from rrtapf_flight.bench import flight

    rows = flight.run()
    if quick:
        return rows, flight.format_rows(rows)
    track, stalled = flight.tracking(), flight.stall()
    return (
        [*rows, {"tracking": track, "stall": stalled}],
        flight.format_rows(rows) + flight.format_experiments(track, stalled),
    )


def run(args: argparse.Namespace) -> int:
    # cflib warns through logging (e.g. the sim benchmark's clients have no TOC cache); without
    # a handler Python would print every warning on stderr between the tables
    logging.getLogger("cflib").addHandler(logging.NullHandler())
    info = machine()
    results: dict[str, Any] = {"machine": info}
    if not args.json:
        print(
            f"machine: {info['cpu']}, {info['cores']} cores, Python {info['python']}, "
            f"numpy {info['numpy']}, load average {info['load_average']}"
        )
    for name in args.only:
        started = time.perf_counter()
        rows, table = _section(name, args.quick)
        results[name] = rows
        if not args.json:
            print(f"\n== {name} ({time.perf_counter() - started:.0f} s)\n{table}", flush=True)
    if args.json:
        json.dump(results, sys.stdout, indent=2, default=str)
        print()
    return 0
