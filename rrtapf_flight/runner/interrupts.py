"""Ctrl-C during a flight: the first lands every UAV, the second stops every motor.

Before takeoff Ctrl-C keeps Python's default (KeyboardInterrupt: nothing flies, the links
close). From takeoff on, :class:`FlightInterrupts` replaces the SIGINT handler with one that
only counts; the runner's loops read the count and react. The old handler comes back on exit.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType


class FlightInterrupts:
    """Counts SIGINTs while active; usable only from the main thread (else it counts nothing)."""

    def __init__(self) -> None:
        self.count = 0
        self._previous: object = None
        self._installed = False

    def _handle(self, _signum: int, _frame: FrameType | None) -> None:
        self.count += 1

    def __enter__(self) -> FlightInterrupts:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._installed = True
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)  # type: ignore[arg-type]
            self._installed = False
