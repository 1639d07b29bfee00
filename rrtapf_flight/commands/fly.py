"""``rrtapf fly MISSION [--sim]``: fly a mission on real Crazyflies, or on the simulated ones.

Plans before connecting (a mission that does not validate or plan never flies), connects all
UAVs in parallel, runs the preflight checks, takes off, navigates at 50 Hz and lands. Prints a
live status on stderr and a summary on stdout; every run writes a flight log (MCAP).
Exit status: 0 when every UAV reached the goal and landed, 1 otherwise (``partial``: some UAV
landed en route), 128 + N after signal N (130 after Ctrl-C, 143 after ``kill``), 2 for bad
input.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from typing import Any

from rrtapf_flight.errors import UsageError
from rrtapf_flight.runner.flight import FlightOptions, FlightSignal, fly_mission
from rrtapf_flight.runner.summary import format_summary, summarize


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "fly",
        help="fly a mission (real Crazyflies, or --sim for the simulated ones)",
        description="Plan, connect, preflight, take off, navigate with the improved APF at "
        "50 Hz and land. Ctrl-C once: land every UAV; twice: stop every motor.",
    )
    parser.add_argument("mission", metavar="MISSION", help="mission YAML file")
    parser.add_argument("--sim", action="store_true",
                        help="fly simulated Crazyflies (started here, at the start points)")
    parser.add_argument("--uri", action="append", default=[], metavar="ID=URI",
                        help="override one UAV's URI, e.g. cf1=radio://0/80/2M/E7E7E7E701")
    parser.add_argument("--log", metavar="FILE.mcap", default=None,
                        help="flight log path (default: logs/<mission>-<UTC time>.mcap)")
    parser.add_argument("--seed", type=int, default=None, help="default: the mission's seed")
    parser.add_argument("--time-limit", type=float, default=None, metavar="S",
                        help="navigation time limit in seconds (default: the mission's)")
    parser.add_argument("--connect-timeout", type=float, default=10.0, metavar="S")
    parser.add_argument("--sim-fault", action="append", default=[],
                        metavar="INDEX:KIND[=VALUE][@S]",
                        help="--sim only: inject a fault into simulated UAV INDEX, S seconds into "
                        "the navigation (default 0), e.g. 1:drop@3, 0:loss=0.5@2, "
                        "2:lighthouse-loss@4, 0:low-battery=3.0, 1:stall=0.3@2 (kinds as for "
                        "rrtapf sim)")
    parser.add_argument("--sim-link", choices=("udp", "radio"), default=None,
                        help="--sim only: reach the simulated drones over cflib's udp:// driver, "
                        "or over simradio:// (a Crazyradio's acknowledged uplink: sends block "
                        "while a drone does not answer); default udp, radio with a stall fault")
    parser.add_argument("--quiet", action="store_true", help="no live status")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rrtapf_flight.mission import load_mission

    mission = load_mission(args.mission)
    overrides = {}
    known = {u.id for u in mission.uavs}
    for item in args.uri:
        uav_id, sep, uri = item.partition("=")
        if not sep or uav_id not in known:
            raise UsageError(f"--uri {item}: expected ID=URI with ID one of {sorted(known)}")
        overrides[uav_id] = uri
    if args.sim and overrides:
        raise UsageError("--uri and --sim exclude each other")
    if args.time_limit is not None and not args.time_limit > 0:
        raise UsageError("--time-limit must be > 0")
    faults = tuple(_sim_fault(text, mission) for text in args.sim_fault)
    if faults and not args.sim:
        raise UsageError("--sim-fault needs --sim")
    if args.sim_link is not None and not args.sim:
        raise UsageError("--sim-link needs --sim")
    stalls = any("stall" in text.partition("@")[0] for text in args.sim_fault)
    sim_link = args.sim_link or ("radio" if stalls else "udp")
    options = FlightOptions(sim=args.sim, uri_overrides=overrides, log_path=args.log,
                            seed=args.seed, time_limit_s=args.time_limit,
                            connect_timeout_s=args.connect_timeout, status=not args.quiet,
                            sim_faults=faults, sim_link=sim_link)
    try:
        report = fly_mission(mission, options)
    except FlightSignal as sig:
        print(f"rrtapf: {sig} before takeoff: nothing flew", file=sys.stderr)
        return 128 + sig.signum
    summary = summarize(report)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
    if report.outcome == "interrupted":
        return 128 + int(signal.Signals[report.signal_name or "SIGINT"])
    return 0 if report.success else 1


def _sim_fault(text: str, mission: Any) -> tuple[int, int, Any]:
    """``INDEX:KIND[=VALUE][@S]`` -> (navigation tick, index, fault)."""
    from rrtapf_flight.commands.sim import parse_fault

    spec, _, at = text.partition("@")
    try:
        at_s = float(at) if at else 0.0
    except ValueError:
        raise UsageError(f"--sim-fault {text}: @S must be seconds, not {at!r}") from None
    if at_s < 0:
        raise UsageError(f"--sim-fault {text}: @S must be >= 0")
    index, fault = parse_fault(spec, len(mission.uavs), option="--sim-fault")
    return int(round(at_s * mission.control.rate_hz)), index, fault
