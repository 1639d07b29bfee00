"""Helpers of the link tests: real cflib against the simulator over loopback UDP."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable

from rrtapf_flight.link import CrazyflieLink
from rrtapf_flight.mission.model import Box

ZONE = Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5)


def open_link(
    uav_id: str, uri: str, toc_cache: str | None, *, telemetry: bool = True, **options: object
) -> CrazyflieLink:
    link = CrazyflieLink(uav_id, uri, toc_cache_dir=toc_cache, **options)
    link.open(5.0)
    if telemetry:
        link.start_telemetry()
    return link


def unused_udp_port() -> int:
    """A loopback UDP port that nothing listens on (bound once by us, then released)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_until(condition: Callable[[], bool], timeout_s: float, poll_s: float = 0.02) -> bool:
    """Poll ``condition`` until it holds or ``timeout_s`` passes; returns whether it held."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(poll_s)
    return condition()
