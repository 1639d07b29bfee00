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

from rrtapf_flight.commands import args
from rrtapf_flight.errors import UsageError
from rrtapf_flight.link.realtime import DEFAULT_PRIORITY, MAX_PRIORITY
from rrtapf_flight.mission.loader import MAX_UAVS
from rrtapf_flight.mission.uris import uri_identity, uri_problem
from rrtapf_flight.runner.flight import FlightOptions, FlightSignal, fly_mission
from rrtapf_flight.runner.interrupts import SIGNALS
from rrtapf_flight.runner.live import DEFAULT_HOST, DEFAULT_PORT
from rrtapf_flight.runner.summary import format_summary, summarize


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "fly",
        help="fly a mission (real Crazyflies, or --sim for the simulated ones)",
        description="Plan, connect, preflight, take off, navigate with the improved APF at "
        "50 Hz and land. Ctrl-C once: land every UAV; twice: stop every motor.",
    )
    parser.add_argument("mission", metavar="MISSION", help="mission YAML file")
    parser.add_argument(
        "--sim",
        action="store_true",
        help="fly simulated Crazyflies (started here, at the start points)",
    )
    parser.add_argument(
        "--uri",
        action="append",
        default=[],
        metavar="ID=URI",
        help="override one UAV's URI, e.g. cf1=radio://0/80/2M/E7E7E7E701",
    )
    parser.add_argument(
        "--log",
        metavar="FILE.mcap",
        default=None,
        type=args.mcap_file,
        help="flight log path, in an existing directory (default: "
        "logs/<mission>-<UTC time>.mcap, logs/ created if needed)",
    )
    parser.add_argument(
        "--seed",
        type=args.non_negative_int,
        default=None,
        help="random seed, >= 0 (default: the mission's seed)",
    )
    parser.add_argument(
        "--time-limit",
        type=args.positive_seconds,
        default=None,
        metavar="S",
        help="navigation time limit in seconds (default: the mission's)",
    )
    parser.add_argument(
        "--connect-timeout",
        type=args.positive_seconds,
        default=10.0,
        metavar="S",
        help="how long each UAV may take to connect, in seconds "
        "(default 10); a UAV that has not connected by then is named and "
        "nothing takes off",
    )
    parser.add_argument(
        "--sim-fault",
        action="append",
        default=[],
        type=args.fault_spec,
        metavar="INDEX:KIND[=VALUE][@S]",
        help="--sim only: inject a fault into simulated UAV INDEX, S seconds into "
        "the navigation (default 0), e.g. 1:drop@3, 0:loss=0.5@2, "
        "2:lighthouse-loss@4, 0:low-battery=3.0, 1:stall=0.3@2. Kinds: " + args.fault_help(),
    )
    parser.add_argument(
        "--sim-link",
        choices=("udp", "radio"),
        default=None,
        help="--sim only: reach the simulated drones over cflib's udp:// driver, "
        "or over simradio:// (a Crazyradio's acknowledged uplink: sends block "
        "while a drone does not answer); default udp, radio with a stall fault",
    )
    parser.add_argument(
        "--link-workers",
        type=args.int_in(0, MAX_UAVS),
        default=None,
        metavar="N",
        help="processes that own the cflib links (every UAV of one Crazyradio "
        "in the same one); default one per 5 UAVs; 0: the links run in the "
        "flight process, beside the 50 Hz loop",
    )
    parser.add_argument(
        "--realtime-priority",
        type=args.int_in(0, MAX_PRIORITY),
        default=DEFAULT_PRIORITY,
        metavar="P",
        help="SCHED_FIFO priority of each link worker's thread that releases the "
        f"setpoints (default {DEFAULT_PRIORITY}; 0: normal scheduling). It needs root, "
        f"CAP_SYS_NICE or `ulimit -r` >= P, at most {MAX_PRIORITY}; refused, the flight goes "
        "on under normal scheduling and the log and the terminal say so. No effect with "
        "--link-workers 0 (the loop's thread sends)",
    )
    parser.add_argument(
        "--live",
        nargs="?",
        const=f"{DEFAULT_HOST}:{DEFAULT_PORT}",
        default=None,
        type=args.live_address,
        metavar="[HOST:]PORT",
        help="serve the flight's channels (the 3-D scene included) to Foxglove "
        "over a WebSocket while it flies; default 127.0.0.1:8765 (loopback: "
        "give a host to serve beyond this machine)",
    )
    parser.add_argument("--quiet", action="store_true", help="no live status")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(func=run)


def _check_distinct_crazyflies(mission: Any, overrides: dict[str, str]) -> None:
    """After ``--uri``, every UAV and tracked obstacle still reaches a Crazyflie of its own."""
    owners: dict[tuple, str] = {}
    reached = [(u.id, overrides.get(u.id, u.uri)) for u in mission.uavs]
    reached += [(o.id, o.tracked.uri) for o in mission.obstacles if o.tracked is not None]
    for name, uri in reached:
        other = owners.setdefault(uri_identity(uri), name)
        if other != name:
            raise UsageError(f"--uri: {name} and {other} would reach the same Crazyflie ({uri})")


def run(ns: argparse.Namespace) -> int:
    from rrtapf_flight.mission import load_mission

    mission = load_mission(ns.mission)
    if not mission.uavs:
        raise UsageError(
            f"{ns.mission}: the mission has no UAVs to fly (a random_layout is "
            "for rrtapf paper-sim)"
        )
    overrides = {}
    known = {u.id for u in mission.uavs}
    for item in ns.uri:
        uav_id, sep, uri = item.partition("=")
        if not sep or uav_id not in known:
            raise UsageError(f"--uri {item}: expected ID=URI with ID one of {sorted(known)}")
        problem = uri_problem(uri)
        if problem is not None:
            raise UsageError(f"--uri {item}: {problem}")
        if uav_id in overrides:
            raise UsageError(f"--uri {item}: {uav_id} is given a URI twice")
        overrides[uav_id] = uri
    _check_distinct_crazyflies(mission, overrides)
    if ns.sim and overrides:
        raise UsageError("--uri and --sim exclude each other")
    time_limit = ns.time_limit or mission.control.time_limit_s
    faults = tuple(_sim_fault(spec, mission, time_limit) for spec in ns.sim_fault)
    if faults and not ns.sim:
        raise UsageError("--sim-fault needs --sim")
    if ns.sim_link is not None and not ns.sim:
        raise UsageError("--sim-link needs --sim")
    stalls = any(spec.kind == "stall" for spec in ns.sim_fault)
    sim_link = ns.sim_link or ("radio" if stalls else "udp")
    options = FlightOptions(
        sim=ns.sim,
        uri_overrides=overrides,
        log_path=ns.log,
        seed=ns.seed,
        time_limit_s=ns.time_limit,
        connect_timeout_s=ns.connect_timeout,
        status=not ns.quiet,
        sim_faults=faults,
        sim_link=sim_link,
        link_workers=ns.link_workers,
        pump_priority=ns.realtime_priority,
        live=ns.live,
    )
    # Outside the flight, a signal has nothing left to stop: the flight's own handlers (see
    # rrtapf_flight/runner/interrupts.py) give way to "ignore" on their exit, so that a late
    # second Ctrl-C cannot turn the exit status and the summary into a traceback.
    for signum in SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
    try:
        report = fly_mission(mission, options)
    except FlightSignal as sig:
        print(f"rrtapf: {sig} before takeoff: nothing flew", file=sys.stderr)
        return 128 + sig.signum
    summary = summarize(report)
    if ns.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
    if report.outcome == "interrupted":
        return 128 + int(signal.Signals[report.signal_name or "SIGINT"])
    return 0 if report.success else 1


def _sim_fault(spec: args.FaultSpec, mission: Any, time_limit_s: float) -> tuple[int, int, Any]:
    """A parsed ``--sim-fault`` -> (navigation tick, index, fault)."""
    fault = spec.build(len(mission.uavs), "--sim-fault")
    if spec.at_s > time_limit_s:
        raise UsageError(
            f"--sim-fault {spec.text}: @{spec.at_s:g} s is after the navigation's "
            f"time limit ({time_limit_s:g} s): it would never be injected"
        )
    return int(round(spec.at_s * mission.control.rate_hz)), spec.index, fault
