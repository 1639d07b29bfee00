"""Run every benchmark: the same as ``rrtapf bench`` (pass its options, e.g. ``--quick``)."""

import sys

from rrtapf_flight.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
