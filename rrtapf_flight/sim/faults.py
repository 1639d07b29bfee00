"""Faults that can be injected into one simulated drone (``SimServer.inject(index, fault)``).

Times ``at_s`` are simulator time (seconds since ``SimServer.start()``, the clock of
``DroneTruth.time_s``); ``None`` means now.  ``duration_s`` None means until cleared.
"""

from __future__ import annotations

from dataclasses import dataclass

STREAMS = frozenset({"log", "setpoint", "ping"})
"""Stream kinds packet loss may hit: log data (drone to client), setpoints and external poses
(client to drone), link pings (the 100 ms echo).  Request/reply pairs are never dropped, because
cflib does not resend on UDP and would hang."""


@dataclass(frozen=True)
class PacketLoss:
    """Drop each packet of the chosen streams with ``probability`` (independently, seeded)."""

    probability: float
    streams: frozenset[str] = STREAMS

    def __post_init__(self) -> None:
        if not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"probability must be in [0, 1], got {self.probability}")
        unknown = set(self.streams) - STREAMS
        if unknown:
            raise ValueError(f"unknown streams {sorted(unknown)}; valid: {sorted(STREAMS)}")


@dataclass(frozen=True)
class Latency:
    """Delay every packet, in both directions, by ``delay_s`` (round trip grows by 2x)."""

    delay_s: float

    def __post_init__(self) -> None:
        if self.delay_s < 0.0:
            raise ValueError(f"delay_s must be >= 0, got {self.delay_s}")


@dataclass(frozen=True)
class LinkDrop:
    """From ``at_s`` on the drone neither receives nor sends anything (it keeps flying on its
    last setpoint until the firmware watchdogs act)."""

    at_s: float | None = None
    duration_s: float | None = None


@dataclass(frozen=True)
class LighthouseLoss:
    """From ``at_s`` no base station is received: the estimate drifts (random-walk error), the
    Kalman variances grow, ``lighthouse.status`` is 0 and ``bsReceive``/``bsActive`` are 0."""

    at_s: float | None = None
    duration_s: float | None = None


@dataclass(frozen=True)
class LowBattery:
    """Set the battery's open-circuit voltage to ``voltage_v`` now (it keeps draining)."""

    voltage_v: float


@dataclass(frozen=True)
class Push:
    """A gust or a bump, now: the drone's true horizontal velocity jumps by ``speed_mps``
    towards the nearest other drone (the worst direction for separation; +x if it flies alone).
    Its controller then brings it back to its setpoint, as a real one recovers from a shove."""

    speed_mps: float

    def __post_init__(self) -> None:
        if not self.speed_mps > 0.0:
            raise ValueError(f"speed_mps must be > 0, got {self.speed_mps}")


Fault = PacketLoss | Latency | LinkDrop | LighthouseLoss | LowBattery | Push
