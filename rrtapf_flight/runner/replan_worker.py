"""The re-planning worker process: ``python -m rrtapf_flight.runner.replan_worker FD``.

Receives the mission's (RrtParams, SmoothingParams) once, then :class:`ReplanRequest` after
request, and answers each with (:class:`ReplanResult`, planning time in s). A process of its
own, so that the planner's Python never holds the 50 Hz loop's interpreter lock. It ignores
Ctrl-C and the like (the flight process decides) and ends when its connection closes.
"""

from __future__ import annotations

import signal
import sys
import time
from multiprocessing.connection import Connection

from rrtapf_flight.planning.replan import replan


def main(argv: list[str]) -> int:
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_IGN)
    conn = Connection(int(argv[0]))
    try:
        rrt, smoothing = conn.recv()
        while True:
            request = conn.recv()
            t0 = time.perf_counter()
            result = replan(request, rrt, smoothing)
            conn.send((result, time.perf_counter() - t0))
    except (EOFError, OSError):
        return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
