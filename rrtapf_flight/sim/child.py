"""Entry point of the simulator's child process: ``python -m rrtapf_flight.sim.child FD``.

FD is this end of the socket pair :class:`rrtapf_flight.sim.process.SimProcess` made; the first
message on it holds the drones, obstacles and options of the :class:`SimServer` to run.
"""

from __future__ import annotations

import signal
import sys
from multiprocessing.connection import Connection

from rrtapf_flight.sim.process import serve


def main(argv: list[str]) -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    conn = Connection(int(argv[0]))
    try:
        drones, obstacles, options = conn.recv()
    except (EOFError, OSError):
        return 1
    serve(conn, drones, obstacles, options)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
