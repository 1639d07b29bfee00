"""Ctrl-C during a flight: the first lands every UAV, the second stops every motor.

Before takeoff Ctrl-C keeps Python's default (KeyboardInterrupt: nothing flies, the links
close). From takeoff on, :class:`FlightInterrupts` replaces the handlers of SIGINT, SIGTERM
(``kill``) and SIGHUP (the terminal or ssh session went away) with one that only counts; the
runner's loops read the count and react. The old handlers come back on exit.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class FlightInterrupts:
    """Counts SIGINTs while active; usable only from the main thread (else it counts nothing)."""

    def __init__(self) -> None:
        self.count = 0
        self._previous: dict[int, object] = {}

    def _handle(self, _signum: int, _frame: FrameType | None) -> None:
        self.count += 1

    def __enter__(self) -> FlightInterrupts:
        if threading.current_thread() is threading.main_thread():
            for signum in SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)  # type: ignore[arg-type]
        self._previous = {}
