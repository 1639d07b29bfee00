"""Real-time scheduling of a link worker's setpoint pump (issue 8, item 5): the thread that asks
gets ``SCHED_FIFO`` where the OS permits it, the threads it starts do not inherit it, and a
refusal is a reason, never an exception."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import pytest
from realtime_rights import without_cap_sys_nice

from rrtapf_flight.link.realtime import Scheduling, raise_to_realtime

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or not hasattr(os, "SCHED_RESET_ON_FORK"),
    reason="Linux thread scheduling",
)


def policy_of_this_thread() -> tuple[int, int]:
    """(policy without the reset-on-fork flag, priority) of the calling thread."""
    policy = os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK
    return policy, os.sched_getparam(0).sched_priority


def in_a_thread(fn):
    out = {}

    def run():
        out["value"] = fn()

    thread = threading.Thread(target=run)
    thread.start()
    thread.join(5.0)
    return out["value"]


def test_that_the_thread_that_asks_is_the_only_one_raised_and_its_children_are_not():
    def ask() -> tuple[Scheduling, tuple[int, int], tuple[int, int]]:
        scheduling = raise_to_realtime(20)
        return scheduling, policy_of_this_thread(), in_a_thread(policy_of_this_thread)

    scheduling, mine, child = in_a_thread(ask)
    if scheduling.realtime:
        assert mine == (os.SCHED_FIFO, 20)
        assert scheduling.priority == 20 and scheduling.detail == "SCHED_FIFO priority 20"
    else:  # this machine refuses (no CAP_SYS_NICE, no rtprio limit): the reason is given
        assert mine == (os.SCHED_OTHER, 0)
        assert scheduling.detail.startswith("normal scheduling (SCHED_FIFO 20")
    assert child == (os.SCHED_OTHER, 0)  # SCHED_RESET_ON_FORK: a thread it starts is normal
    assert policy_of_this_thread() == (os.SCHED_OTHER, 0)  # the asking thread only


def test_that_priority_zero_leaves_the_thread_under_normal_scheduling():
    scheduling, policy = in_a_thread(lambda: (raise_to_realtime(0), policy_of_this_thread()))
    assert scheduling == Scheduling(False, 0, "normal scheduling (real-time priority off)")
    assert policy == (os.SCHED_OTHER, 0)


def test_that_a_process_without_the_right_is_told_why_and_goes_on():
    """Without ``CAP_SYS_NICE`` and with an rtprio limit of 0, Linux refuses
    (``realtime_rights``)."""
    command = without_cap_sys_nice([sys.executable, "-c", REFUSED])
    if command is None:
        pytest.skip("CAP_SYS_NICE, and no setpriv to drop it with")
    done = subprocess.run(command, capture_output=True, text=True, timeout=60)
    if command[0] != sys.executable and done.returncode != 0 and not done.stdout:
        pytest.skip(f"setpriv could not drop CAP_SYS_NICE: {done.stderr.strip()}")
    assert done.returncode == 0, done.stderr
    realtime, policy, detail = done.stdout.strip().split(" ", 2)
    if realtime == "True":
        pytest.skip("SCHED_FIFO granted with CAP_SYS_NICE dropped (a file capability?)")
    assert int(policy) == os.SCHED_OTHER
    assert detail == (
        "normal scheduling (SCHED_FIFO 20 not permitted: it needs CAP_SYS_NICE "
        "or an rtprio limit of at least 20, `ulimit -r`, and real-time runtime in its "
        "control group)"
    )


def test_that_a_priority_that_is_not_a_number_is_refused_without_raising():
    for bad in ("twenty", None, float("nan")):
        scheduling = raise_to_realtime(bad)  # type: ignore[arg-type]
        assert not scheduling.realtime
        assert scheduling.detail == f"normal scheduling (no such priority: {bad!r})"
    assert in_a_thread(lambda: raise_to_realtime(20.0).priority) in (0, 20)


REFUSED = """
import os, resource
resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
from rrtapf_flight.link.realtime import raise_to_realtime
s = raise_to_realtime(20)
print(s.realtime, os.sched_getscheduler(0), s.detail)
"""
