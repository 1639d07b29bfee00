"""Real-time scheduling for the thread that releases the setpoints of a link worker.

A worker's pump sleeps until each setpoint's release time (``control.setpoint_phase``). Under
the OS's normal scheduling it may then wait for a core behind the simulator, the other workers
and the flight loop, and the setpoint leaves that much late. Under ``SCHED_FIFO`` the OS runs
it as soon as it wakes, ahead of every normally scheduled thread (it may still wait for its
process's GIL, which cflib's threads take to parse packets). It sleeps between releases, so it
takes a core for microseconds per tick.

Linux lets a process raise one of its threads to ``SCHED_FIFO`` when it has ``CAP_SYS_NICE``
(root) or an ``RLIMIT_RTPRIO`` of at least the priority (``ulimit -r``; set for a user or group
in ``/etc/security/limits.d/``, as audio and ROS 2 real-time setups do), and when its control
group has real-time runtime. Otherwise the thread keeps normal scheduling, and
:class:`Scheduling` says why (the flight log records it). ``SCHED_RESET_ON_FORK`` is a guard:
a thread or process the raised thread started would not inherit the policy (the pump starts
none).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

DEFAULT_PRIORITY = 20
"""``SCHED_FIFO`` priority of a pump: above every normally scheduled thread."""
MAX_PRIORITY = 49
"""Below the kernel's threaded interrupt handlers (50), the Crazyradio's USB among them."""


@dataclass(frozen=True)
class Scheduling:
    """How a thread is scheduled, as :func:`raise_to_realtime` left it."""

    realtime: bool
    priority: int
    """The ``SCHED_FIFO`` priority (0: normal scheduling)."""
    detail: str
    """One phrase for the log: the policy, or why real-time priority was not taken."""


def raise_to_realtime(priority: int) -> Scheduling:
    """Put the calling thread under ``SCHED_FIFO`` at ``priority`` (1 to ``MAX_PRIORITY``;
    0: leave it under normal scheduling). Never raises: a refusal is returned, with its
    reason."""
    try:
        priority = min(int(priority), MAX_PRIORITY)
    except (TypeError, ValueError, OverflowError):
        return Scheduling(False, 0, f"normal scheduling (no such priority: {priority!r})")
    if priority <= 0:
        return Scheduling(False, 0, "normal scheduling (real-time priority off)")
    if not hasattr(os, "sched_setscheduler") or not hasattr(os, "SCHED_RESET_ON_FORK"):
        return Scheduling(False, 0, "normal scheduling (this OS has no SCHED_FIFO for threads)")
    try:
        # pid 0: the calling thread only (Linux schedules threads, not processes)
        os.sched_setscheduler(0, os.SCHED_FIFO | os.SCHED_RESET_ON_FORK, os.sched_param(priority))
    except PermissionError:
        return Scheduling(
            False,
            0,
            f"normal scheduling (SCHED_FIFO {priority} not permitted: it needs CAP_SYS_NICE "
            f"or an rtprio limit of at least {priority}, `ulimit -r`, and real-time runtime "
            "in its control group)",
        )
    except OSError as exc:
        return Scheduling(False, 0, f"normal scheduling (SCHED_FIFO {priority}: {exc})")
    return Scheduling(True, priority, f"SCHED_FIFO priority {priority}")
