"""cflib's connection lifecycle, tamed: pick the driver from our table, and stop a
``Crazyflie`` quickly without the zero-thrust packet that ``Crazyflie.close_link`` sends."""

from __future__ import annotations

import logging
import threading

import cflib.crtp
from cflib.crazyflie import Crazyflie
from cflib.crtp.udpdriver import UdpDriver

from rrtapf_flight.link.uri import LinkUri

_DRIVER_LOCK = threading.Lock()


def register_driver(link_uri: LinkUri) -> None:
    """Make exactly the driver of this URI's scheme known to cflib (once, whatever the order).

    cflib keeps its drivers in the global list ``cflib.crtp.CLASSES``; ``init_drivers()`` appends
    all of them again on every call. Registering per scheme keeps the choice in our table.
    """
    with _DRIVER_LOCK:
        cflib_logger = logging.getLogger("cflib")
        if not cflib_logger.handlers:
            # cflib logs link errors as warnings with tracebacks; without this handler Python's
            # last-resort handler prints them on stderr. They still reach any handler the
            # application configures on the root logger.
            cflib_logger.addHandler(logging.NullHandler())
        if link_uri.scheme.driver not in cflib.crtp.CLASSES:
            cflib.crtp.CLASSES.append(link_uri.scheme.driver)


def first_paragraph(message: str) -> str:
    """cflib's failure messages end in a traceback; keep the human part on one line."""
    head = message.split("\n\n", 1)[0]
    return " ".join(line.strip() for line in head.splitlines() if line.strip())


def stop_crazyflie(cf: Crazyflie, driver: object | None) -> None:
    """Stop cflib's threads and close the driver, sending nothing to the drone.

    ``driver`` is the driver ``open_link`` created (cflib forgets it when the driver fails, but
    its receive handler may still be waiting on it). Takes up to ~0.1 s on a live link (cflib's
    ping thread sleeps 100 ms), about 1 s on one that never answered (the UDP receive thread's
    socket timeout).
    """
    incoming = cf.incoming
    incoming.stop()
    in_queue = getattr(cf.link or driver, "in_queue", None)
    if in_queue is not None:
        in_queue.put(None)  # wakes cflib's handler from its 1 s wait; it skips a None
    if incoming.is_alive() and incoming is not threading.current_thread():
        incoming.join(timeout=2.0)
    if isinstance(cf.link, UdpDriver) and cf.link.socket is not None:
        # Stop the UDP receive thread while cflib's 100 ms pings still draw echoes that wake it
        # from its 1 s recv timeout (UdpDriver.pause is its public stop).
        cf.link.pause()
    # Detach the driver under cflib's send lock, so that close_link below finds no link and
    # sends no zero-thrust packet, and no other thread sends on a closing driver.
    with cf._send_lock:
        live, cf.link = cf.link, None
    if live is not None:
        live.close()
    cf.close_link()
