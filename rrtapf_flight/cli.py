"""Command-line entry point: ``rrtapf plan | fly | replay | sim | paper-sim | bench``.

Each command is a module of :mod:`rrtapf_flight.commands` with ``add_parser(subparsers)`` and
``run(args) -> int``. Errors the program raises on purpose (:class:`RrtapfError`) become one line
on stderr and the error's exit status (2 for bad input), never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from rrtapf_flight import __version__
from rrtapf_flight.commands.args import OneLineParser
from rrtapf_flight.errors import MissionError, RrtapfError

COMMAND_MODULES: tuple[str, ...] = (
    "plan",
    "fly",
    "rehearse",
    "sim",
    "replay",
    "paper_sim",
    "bench",
)
"""Subcommands, in the order the help lists them (module names under rrtapf_flight.commands)."""


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="rrtapf",
        description="Plan and fly Crazyflie swarms with RRT + Catmull-Rom + improved APF.",
    )
    parser.add_argument("--version", action="version", version=f"rrtapf {__version__}")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=OneLineParser
    )
    for name in COMMAND_MODULES:
        importlib.import_module(f"rrtapf_flight.commands.{name}").add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except MissionError as err:
        print(err, file=sys.stderr)
        return err.exit_status
    except RrtapfError as err:
        print(f"rrtapf: {err}", file=sys.stderr)
        return err.exit_status
    except KeyboardInterrupt:
        print("rrtapf: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":
    sys.exit(main())
