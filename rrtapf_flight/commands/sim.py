"""``rrtapf sim MISSION | --count N``: run simulated Crazyflies standalone until Ctrl-C.

Faults from the command line: ``--fault INDEX:KIND[=VALUE]`` (repeatable), KIND one of
``loss=P`` (packet loss on streams), ``latency=S``, ``drop[=AT_S]`` (link drop at simulator
time AT_S, default now), ``stall=S`` (the drone neither hears nor answers for S seconds: over
``simradio://`` the client's sends block, as on a radio that gets no ACK),
``lighthouse-loss[=AT_S]``, ``low-battery=V``.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from typing import Any

from rrtapf_flight.errors import UsageError

FAULT_KINDS = ("loss", "latency", "drop", "stall", "lighthouse-loss", "low-battery")


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser("sim", help="run simulated Crazyflies (CRTP over UDP) until Ctrl-C",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mission", nargs="?", help="mission YAML: one drone per UAV at its start")
    p.add_argument("--count", type=int, help="N drones in a row (without a mission)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--base-port", type=int, default=19850,
                   help="UDP port of drone 0; drone i is on base+i (default 19850)")
    p.add_argument("--allow-remote", action="store_true",
                   help="allow binding a non-loopback address")
    p.add_argument("--seed", type=int, default=0, help="seed of noise and packet loss")
    p.add_argument("--fault", action="append", default=[], metavar="INDEX:KIND[=VALUE]",
                   help="inject a fault, e.g. 0:loss=0.2, 1:drop=10, 2:low-battery=3.1")
    p.add_argument("--duration", type=float, default=None,
                   help="stop after this many seconds (default: run until Ctrl-C)")
    p.add_argument("--json", action="store_true", help="print the URIs as one JSON document")
    p.set_defaults(func=run)


def parse_fault(text: str, count: int, option: str = "--fault") -> tuple[int, Any]:
    """``INDEX:KIND[=VALUE]`` -> (index, fault); errors name ``option``."""
    from rrtapf_flight.sim import Latency, LighthouseLoss, LinkDrop, LowBattery, PacketLoss

    index_text, _, spec = text.partition(":")
    kind, _, value_text = spec.partition("=")
    try:
        index = int(index_text)
        value = float(value_text) if value_text else None
    except ValueError:
        raise UsageError(f"{option} {text}: expected INDEX:KIND[=VALUE]") from None
    if not 0 <= index < count:
        raise UsageError(f"{option} {text}: drone index must be in 0..{count - 1}")
    needs_value = {"loss", "latency", "low-battery", "stall"}
    if kind not in FAULT_KINDS:
        raise UsageError(f"{option} {text}: unknown kind {kind!r}; valid: {', '.join(FAULT_KINDS)}")
    if kind in needs_value and value is None:
        raise UsageError(f"{option} {text}: {kind} needs a value ({kind}=...)")
    try:
        fault = {
            "loss": lambda: PacketLoss(value),
            "latency": lambda: Latency(value),
            "drop": lambda: LinkDrop(at_s=value),
            "stall": lambda: LinkDrop(duration_s=value),
            "lighthouse-loss": lambda: LighthouseLoss(at_s=value),
            "low-battery": lambda: LowBattery(value),
        }[kind]()
    except ValueError as err:
        raise UsageError(f"{option} {text}: {err}") from None
    return index, fault


def build_server(args: argparse.Namespace) -> Any:
    from rrtapf_flight.sim import SimDroneSpec, SimServer

    opts = {"host": args.host, "allow_remote": args.allow_remote, "seed": args.seed}
    if args.mission and args.count is not None:
        raise UsageError("give either MISSION or --count, not both")
    if args.mission:
        from rrtapf_flight.mission import load_mission

        return SimServer.from_mission(load_mission(args.mission), base_port=args.base_port,
                                      **opts)
    if args.count is None or args.count < 1:
        raise UsageError("give a MISSION file or --count N (N >= 1)")
    drones = [SimDroneSpec(start_m=(0.5 * i, 0.0, 0.0)) for i in range(args.count)]
    return SimServer(drones, base_port=args.base_port, **opts)


def run(args: argparse.Namespace) -> int:
    server = build_server(args)
    faults = [parse_fault(text, len(server.specs)) for text in args.fault]
    stop = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        with server:
            for index, fault in faults:
                server.inject(index, fault)
            if args.json:
                print(json.dumps({"uris": server.uris}))
            else:
                for i, uri in enumerate(server.uris):
                    print(f"drone {i}: {uri}")
                print("simulating; Ctrl-C to stop", file=sys.stderr)
            sys.stdout.flush()
            stop.wait(args.duration)
    finally:
        signal.signal(signal.SIGINT, previous)
    return 0
