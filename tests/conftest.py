"""Project-wide test settings: a hang fails the run instead of blocking CI; real-time tests
first.

cflib never retransmits on UDP and some of its waits have no timeout, so a lost datagram can
block a test forever. If any single test runs longer than ``HANG_LIMIT_S`` (the setup of the
fixtures it is the first to use included: a module's shared flight), every thread's stack is
printed and the run exits with status 3.

Tests marked ``realtime`` (they fly real cflib against simulated drones in real time: seconds
each, mostly waiting) are collected first, groups of tests that share one flight or simulator
(``xdist_group``) first of all, so that the test processes start on them and the quick tests
fill the gaps at the end, instead of a few long flights running on after everything else.
``pytest -m "not realtime"`` runs only the quick ones.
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


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):
    """The hang guard, round a test's setup, call and teardown (a function-scoped autouse
    fixture would start after the module-scoped fixtures: their flights went unguarded)."""
    timer = threading.Timer(HANG_LIMIT_S, _abort, args=(item.nodeid,))
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def _start_order(item: pytest.Item) -> int:
    if item.get_closest_marker("xdist_group") is not None:
        return 0
    return 1 if item.get_closest_marker("realtime") is not None else 2


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    items.sort(key=_start_order)  # stable: file order within each kind
