"""A fixed-rate loop on an absolute schedule: tick k is due at ``t0 + k * period``.

Sleeping a fixed time after the work drifts (a ``work(); sleep(0.02)`` loop runs at ~47 Hz);
sleeping until the next absolute deadline does not. A tick that ends after the following
deadline is an overrun: the missed deadlines are skipped (no burst of catch-up ticks) and
counted. Time comes from an injected clock, so tests and replays need no wall time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on a monotonic scale."""

    def sleep_until(self, deadline_s: float) -> None:
        """Return at (or just after) ``deadline_s``; at once if it has passed."""


class MonotonicClock:
    """Wall time: ``time.monotonic`` and ``time.sleep`` (no busy wait)."""

    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, deadline_s: float) -> None:
        remaining = deadline_s - time.monotonic()
        if remaining > 0:
            time.sleep(remaining)


@dataclass(frozen=True)
class TickTiming:
    tick: int
    due_s: float
    """When this tick was due (absolute schedule)."""
    start_s: float
    """When it actually started."""
    period_s: float
    """Time since the previous tick's start (the nominal period for the first tick)."""
    skipped: int
    """Deadlines skipped because the previous tick overran."""
    overrun: bool
    """The previous tick's work ran past this tick's deadline."""


class RateSchedule:
    """Yields tick timings at ``rate_hz``; call :meth:`wait` before each tick's work."""

    def __init__(self, rate_hz: float, clock: Clock) -> None:
        if rate_hz <= 0:
            raise ValueError("rate_hz must be > 0")
        self.period_s = 1.0 / rate_hz
        self._clock = clock
        self._t0: float | None = None
        self._next = 0
        self._last_start: float | None = None
        self.overruns = 0

    def wait(self) -> TickTiming:
        """Sleep until the next deadline and return the timing of the tick that starts now."""
        clock = self._clock
        if self._t0 is None:
            self._t0 = clock.now()
        due = self._t0 + self._next * self.period_s
        now = clock.now()
        skipped = 0
        overrun = now > due and self._last_start is not None
        if overrun:
            # the previous tick's work ran past this deadline: start now, skip whole periods
            self.overruns += 1
            skipped = int((now - due) / self.period_s)
            self._next += skipped
            due = self._t0 + self._next * self.period_s
        clock.sleep_until(due)
        start = clock.now()
        period = start - self._last_start if self._last_start is not None else self.period_s
        self._last_start = start
        timing = TickTiming(self._next, due, start, period, skipped, overrun)
        self._next += 1
        return timing
