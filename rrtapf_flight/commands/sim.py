"""``rrtapf sim MISSION | --count N``: run simulated Crazyflies standalone until Ctrl-C.

Drone i answers on UDP port BASE+i (cflib's ``udp://`` and our ``simradio://``); faults come
from ``--fault INDEX:KIND[=VALUE][@S]``, the syntax of ``rrtapf fly --sim-fault`` (``@S``:
seconds after the simulator starts).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from typing import Any

from rrtapf_flight.commands import args as arg_types
from rrtapf_flight.errors import UsageError
from rrtapf_flight.mission.loader import MAX_UAVS

DESCRIPTION = """Run simulated Crazyflies that answer CRTP over UDP like the firmware does,
until Ctrl-C (or --duration). Drone i listens on UDP port BASE+i: connect cflib or the
Crazyflie client to udp://127.0.0.1:BASE+i (their scans probe only 19850-19859; other ports
work by URI), or rrtapf fly --uri to simradio://127.0.0.1:BASE+i for a radio's acknowledged
uplink. Faults: --fault INDEX:KIND[=VALUE][@S], S seconds after the start; kinds: """


COUNT_SPACING_M = 1.0
"""``--count N`` puts the drones this far apart in a row along x: cflib's example scripts fly
up to about 0.5 m from their start (the figure-8 +-0.99 m of ``autonomous_sequence_high_level``
runs in x alone), so scripts run against neighbouring drones keep clear."""


MAX_COUNT = MAX_UAVS
"""Most drones ``--count`` simulates (a mission flies at most as many UAVs)."""


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "sim",
        help="run simulated Crazyflies (CRTP over UDP) until Ctrl-C",
        description=DESCRIPTION + arg_types.fault_help(),
    )
    p.add_argument("mission", nargs="?", help="mission YAML: one drone per UAV at its start")
    p.add_argument(
        "--count",
        type=arg_types.positive_int,
        help=f"N drones in a row along x, {COUNT_SPACING_M:g} m apart (without a mission)",
    )
    p.add_argument(
        "--host",
        type=arg_types.ipv4_host,
        default="127.0.0.1",
        help="IPv4 address to bind (default 127.0.0.1)",
    )
    p.add_argument(
        "--base-port",
        type=arg_types.port,
        default=19850,
        help="UDP port of drone 0; drone i is on base+i (default 19850)",
    )
    p.add_argument(
        "--allow-remote", action="store_true", help="allow binding a non-loopback address"
    )
    p.add_argument(
        "--seed",
        type=arg_types.non_negative_int,
        default=0,
        help="seed of noise and packet loss (>= 0)",
    )
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        type=arg_types.fault_spec,
        metavar="INDEX:KIND[=VALUE][@S]",
        help="inject a fault, e.g. 0:loss=0.2, 1:drop@10, 2:low-battery=3.1@5",
    )
    p.add_argument(
        "--require-arming",
        action="store_true",
        help="drones that need an arming request before they fly (like a Bolt)",
    )
    p.add_argument(
        "--duration",
        type=arg_types.positive_seconds,
        default=None,
        help="stop after this many seconds (default: run until Ctrl-C)",
    )
    p.add_argument("--json", action="store_true", help="print the URIs as one JSON document")
    p.set_defaults(func=run)


def parse_fault(text: str, count: int, option: str = "--fault") -> tuple[int, Any]:
    """``INDEX:KIND[=VALUE]`` -> (index, fault), for ``count`` drones; errors name ``option``
    (the ``@S`` of the text is not applied here: see :func:`arg_types.fault_spec`)."""
    try:
        spec = arg_types.fault_spec(text)
    except argparse.ArgumentTypeError as err:
        raise UsageError(f"{option} {err}") from None
    return spec.index, spec.build(count, option)


def build_server(args: argparse.Namespace) -> Any:
    from rrtapf_flight.sim import SimDroneSpec, SimServer

    opts = {
        "host": args.host,
        "allow_remote": args.allow_remote,
        "seed": args.seed,
        "require_arming": args.require_arming,
    }
    if args.mission and args.count is not None:
        raise UsageError("give either MISSION or --count, not both")
    if args.mission:
        from rrtapf_flight.mission import load_mission

        mission = load_mission(args.mission)
        _check_ports(args.base_port, len(mission.uavs) + len(mission.tracked_indices()))
        return SimServer.from_mission(mission, base_port=args.base_port, **opts)
    if args.count is None:
        raise UsageError("give a MISSION file or --count N (N >= 1)")
    if args.count > MAX_COUNT:
        raise UsageError(f"--count {args.count}: at most {MAX_COUNT} drones")
    _check_ports(args.base_port, args.count)
    drones = [SimDroneSpec(start_m=(COUNT_SPACING_M * i, 0.0, 0.0)) for i in range(args.count)]
    return SimServer(drones, base_port=args.base_port, **opts)


def _check_ports(base_port: int, count: int) -> None:
    if base_port + count - 1 > 65535:
        raise UsageError(f"{count} drones from --base-port {base_port} need UDP ports past 65535")


def run(args: argparse.Namespace) -> int:
    server = build_server(args)
    faults = [
        (spec.at_s, spec.index, spec.build(len(server.specs), "--fault")) for spec in args.fault
    ]
    stop = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    timers: list[threading.Timer] = []
    try:
        with server:
            for at_s, index, fault in faults:
                timer = threading.Timer(at_s, server.inject, args=(index, fault))
                timer.daemon = True
                timer.start()
                timers.append(timer)
            if args.json:
                print(json.dumps({"uris": server.uris}))
            else:
                for i, uri in enumerate(server.uris):
                    print(f"drone {i}: {uri}")
                print("simulating; Ctrl-C to stop", file=sys.stderr)
            sys.stdout.flush()
            stop.wait(args.duration)
            for timer in timers:
                timer.cancel()
    finally:
        signal.signal(signal.SIGINT, previous)
    return 0
