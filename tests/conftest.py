"""Project-wide test settings: a hang fails the run instead of blocking CI.

cflib never retransmits on UDP and some of its waits have no timeout, so a lost datagram can
block a test forever. If any single test runs longer than ``HANG_LIMIT_S``, every thread's stack
is printed and the run exits with status 3.
"""

from __future__ import annotations

import faulthandler
import os
import sys
import threading

import pytest

HANG_LIMIT_S = 240.0


def _abort(nodeid: str) -> None:
    sys.stderr.write(f"\n{nodeid} still runs after {HANG_LIMIT_S:.0f} s: a hang. Stacks:\n")
    faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
    sys.stderr.flush()
    os._exit(3)


@pytest.fixture(autouse=True)
def _hang_guard(request: pytest.FixtureRequest):
    timer = threading.Timer(HANG_LIMIT_S, _abort, args=(request.node.nodeid,))
    timer.daemon = True
    timer.start()
    yield
    timer.cancel()
