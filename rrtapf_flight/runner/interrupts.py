"""Signals during a flight: before takeoff they stop the run; from takeoff on they are counted.

SIGINT (Ctrl-C), SIGTERM (``kill``) and SIGHUP (the terminal or ssh session went away) are
handled alike, from the moment :class:`FlightInterrupts` is entered (before connecting):

- while nothing flies, a signal raises :class:`FlightSignal` (a ``KeyboardInterrupt``), so the
  run unwinds, closes its links and writes its outcome; the command exits with 128 + the signal
  number, as a process killed by it would. Only the first one raises: later ones are counted,
  so that a second Ctrl-C cannot break off the unwinding;
- after :meth:`FlightInterrupts.count_from_now` (takeoff) the handler only counts; the runner's
  loops read the count and react (first: land every UAV; second: stop every motor).

The old handlers come back on exit.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class FlightSignal(KeyboardInterrupt):
    """A signal arrived while nothing was flying."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class FlightInterrupts:
    """Usable only from the main thread (elsewhere it changes no handler and counts nothing)."""

    def __init__(self) -> None:
        self.count = 0
        self.last_signum: int | None = None
        self._counting = False
        self._previous: dict[int, object] = {}

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        self.last_signum = signum
        if not self._counting:
            self._counting = True  # once: a second signal must not break off the unwinding
            raise FlightSignal(signum)
        self.count += 1

    def count_from_now(self) -> None:
        """From now on a signal is counted, never raised (something may be flying)."""
        self._counting = True

    @property
    def name(self) -> str:
        """The last signal's name ('SIGINT' when none came)."""
        return signal.Signals(self.last_signum or signal.SIGINT).name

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
