"""The flight log as the runner uses it: a failed write never interrupts flight control.

A full disk or an I/O error raises from whichever write hit it. In flight that write may sit in
the landing path, so the runner writes through :class:`GuardedLog`: the first failure is kept in
:attr:`GuardedLog.failure` and said once on stderr, later writes do nothing, and the 50 Hz loop
reacts to the failure by landing every UAV (a flight that can no longer be recorded ends).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TextIO

from rrtapf_flight.flightlog import FlightLogWriter


class GuardedLog:
    """``on_phase(phase, uav_id, message)``: told of every phase written (the live status)."""

    def __init__(
        self,
        log: FlightLogWriter,
        stream: TextIO | None = None,
        *,
        on_phase: Callable[[str, str | None, str], None] | None = None,
    ) -> None:
        self._log = log
        self.stream = stream
        """Where the runner's notes go (None: stderr)."""
        self._on_phase = on_phase
        self.failure: str | None = None
        self.path = log.path

    def phase(
        self, phase: str, *, uav_id: str | None = None, message: str = "", t_ns: int | None = None
    ) -> None:
        self._guarded("phase")(phase, uav_id=uav_id, message=message, t_ns=t_ns)
        if self._on_phase is not None:
            self._on_phase(phase, uav_id, message)

    def __getattr__(self, name: str) -> Callable[..., Any]:
        guarded = self._guarded(name)
        setattr(self, name, guarded)  # later calls skip __getattr__
        return guarded

    def _guarded(self, name: str) -> Callable[..., Any]:
        method = getattr(self._log, name)

        def guarded(*args: Any, **kwargs: Any) -> Any:
            if self.failure is not None:
                return None
            try:
                return method(*args, **kwargs)
            except Exception as exc:  # noqa: BLE001 - flight control must go on
                self.failure = f"{type(exc).__name__}: {exc}"
                print(
                    f"rrtapf: the flight log failed, nothing more is written: {self.failure}",
                    file=self.stream or sys.stderr,
                )
                return None

        return guarded
