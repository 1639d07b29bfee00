"""When a datagram reached a drone's socket: the kernel's receive timestamp (Linux
``SO_TIMESTAMPNS``), not when the simulator's thread got round to reading it.

The simulator's own wake-up delay is not the drone's: a Crazyflie's radio task handles a packet
within microseconds of its arrival. Stamping setpoints at the kernel's receive time lets the
period the drones see be measured without the simulator's scheduling in it. Where the option is
missing (not Linux, or an architecture whose socket option numbers differ), :func:`receive`
returns no timestamp and the caller uses its own clock.
"""

from __future__ import annotations

import platform
import socket
import struct
import sys
from typing import Any

SO_TIMESTAMPNS = 35
"""``SO_TIMESTAMPNS_OLD`` in Linux's asm-generic/socket.h (x86, arm, riscv); its control
message type is the same number. Python's socket module does not name it."""
_TIMESPEC = struct.Struct("@qq")
_ANCILLARY_BYTES = socket.CMSG_SPACE(_TIMESPEC.size) if hasattr(socket, "CMSG_SPACE") else 0
_GENERIC_MACHINES = ("x86_64", "amd64", "i686", "aarch64", "arm64", "armv7l", "riscv64")


def enable(sock: socket.socket) -> bool:
    """Ask the kernel to stamp every datagram ``sock`` receives; False where it cannot."""
    if not sys.platform.startswith("linux") or platform.machine().lower() not in _GENERIC_MACHINES:
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    except OSError:
        return False
    return True


def receive(sock: socket.socket, size: int) -> tuple[bytes, Any, float | None]:
    """One datagram from a socket :func:`enable` was called on: (data, sender, the kernel's
    receive time in seconds on ``time.time``'s clock, or None if it sent none)."""
    data, ancillary, _flags, address = sock.recvmsg(size, _ANCILLARY_BYTES)
    for level, kind, payload in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= 16:
            seconds, nanoseconds = _TIMESPEC.unpack_from(payload)
            return data, address, seconds + nanoseconds * 1e-9
    return data, address, None
