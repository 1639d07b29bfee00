"""Command-line entry point: ``rrtapf plan | fly | replay | sim | paper-sim | bench``."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("rrtapf: not yet", file=sys.stderr)
    return 2
