"""When a datagram reached a drone's socket: the kernel's receive timestamp (Linux
``SO_TIMESTAMPNS``), not when the simulator's thread got round to reading it.

The simulator's own wake-up delay is not the drone's: a Crazyflie's radio task handles a packet
within microseconds of its arrival. Stamping setpoints at the kernel's receive time lets the
period the drones see be measured without the simulator's scheduling in it. Where the option is
missing (not Linux, a 32-bit userland, or an architecture whose socket option numbers differ),
:func:`enable` says so and the caller reads with ``recvfrom`` and uses its own clock. The
stamps are on ``CLOCK_REALTIME``: a step of the wall clock during a run (not a slew) shifts
every later one.
"""

from __future__ import annotations

import math
import platform
import socket
import struct
import sys
import time
from collections.abc import Callable
from typing import Any

SO_TIMESTAMPNS = 35
"""``SO_TIMESTAMPNS_OLD`` in Linux's asm-generic/socket.h (x86, arm, riscv); its control
message type is the same number. Python's socket module does not name it."""
_TIMESPEC = struct.Struct("@qq")
_ANCILLARY_BYTES = socket.CMSG_SPACE(_TIMESPEC.size) if hasattr(socket, "CMSG_SPACE") else 0
_GENERIC_MACHINES = ("x86_64", "amd64", "aarch64", "arm64", "riscv64")
"""64-bit machines of asm-generic's socket options (a 16-byte timespec in the message)."""


def enable(sock: socket.socket) -> bool:
    """Ask the kernel to stamp every datagram ``sock`` receives; False where it cannot (then
    read it with ``recvfrom``, not :func:`receive`)."""
    if (
        not sys.platform.startswith("linux")
        or platform.machine().lower() not in _GENERIC_MACHINES
        or struct.calcsize("P") != 8
        or not hasattr(socket.socket, "recvmsg")
    ):
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    except OSError:
        return False
    return True


def minus_monotonic_s(clock: Callable[[], float], tries: int = 5) -> float:
    """``clock() - time.monotonic()``, from the tightest of ``tries`` readings of ``clock``
    between two of the monotonic clock (a preemption inside one would shift every time
    converted with it)."""
    best_width, best = math.inf, 0.0
    for _ in range(tries):
        before = time.monotonic()
        reading = clock()
        after = time.monotonic()
        if after - before < best_width:
            best_width, best = after - before, reading - (before + after) / 2.0
    return best


def receive(sock: socket.socket, size: int) -> tuple[bytes, Any, float | None]:
    """One datagram from a socket :func:`enable` was called on: (data, sender, the kernel's
    receive time in seconds on ``time.time``'s clock, or None if it sent none)."""
    data, ancillary, _flags, address = sock.recvmsg(size, _ANCILLARY_BYTES)
    for level, kind, payload in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= 16:
            seconds, nanoseconds = _TIMESPEC.unpack_from(payload)
            return data, address, seconds + nanoseconds * 1e-9
    return data, address, None
