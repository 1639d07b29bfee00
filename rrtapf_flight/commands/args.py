"""Command-line values, checked where argparse reads them: one line and exit status 2.

Every option of every command goes through a type here, so a bad value (``--seed -5``,
``--connect-timeout -1``, ``--sim-fault 0:drop@nan``) is one line naming the option, never a
traceback, and nothing runs. :class:`OneLineParser` makes argparse's own errors one line too
(it prints the usage before the error; the usage is one ``--help`` away).

The fault syntax is the same for ``rrtapf sim --fault`` and ``rrtapf fly --sim-fault``:
``INDEX:KIND[=VALUE][@S]``, with ``@S`` seconds after the start (of the simulator, or of the
navigation) and KIND one of :data:`FAULT_KINDS`.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

FAULT_KINDS = {
    "loss": "P: drop each stream packet with probability P (0..1)",
    "latency": "S: delay every packet by S seconds",
    "drop": "[S]: the drone neither hears nor answers (for S seconds; default: for good)",
    "stall": "S: the drone neither hears nor answers for S seconds (a radio without ACKs)",
    "lighthouse-loss": "[S]: no base station is received (for S seconds; default: for good)",
    "low-battery": "V: the battery's open-circuit voltage drops to V volts (2.5..4.3)",
    "push": "V: a gust or bump pushes the drone at V m/s (0..5) towards its nearest neighbour",
}
"""Fault kinds and what their value means."""
_NEEDS_VALUE = {"loss", "latency", "stall", "low-battery", "push"}


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr, with exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_seconds(text: str) -> float:
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0 seconds")
    return value


def non_negative_number(text: str) -> float:
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def positive_number(text: str) -> float:
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    if value >= 2**63:
        raise argparse.ArgumentTypeError(f"{text!r} is too large")
    return value


def port(text: str) -> int:
    value = non_negative_int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} must be a port 1..65535")
    return value


def live_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` of the live view."""
    from rrtapf_flight.runner.live import parse_address

    try:
        return parse_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def positive_int(text: str) -> int:
    value = non_negative_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def new_file(text: str) -> str:
    """A file to write: its directory must exist (nothing is created at the caller's whim)."""
    if not text or text.endswith(("/", "\\")):
        raise argparse.ArgumentTypeError(f"{text!r} is not a file name")
    parent = Path(text).expanduser().parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: directory {str(parent)!r} does not exist")
    return text


@dataclass(frozen=True)
class FaultSpec:
    """A parsed ``INDEX:KIND[=VALUE][@S]``; the index is checked against the mission later."""

    text: str
    index: int
    kind: str
    value: float | None
    at_s: float

    def build(self, count: int, option: str) -> Any:
        """The simulator fault for a swarm of ``count`` drones (UsageError if out of range)."""
        from rrtapf_flight.errors import UsageError
        from rrtapf_flight.sim import (
            Latency,
            LighthouseLoss,
            LinkDrop,
            LowBattery,
            PacketLoss,
            Push,
        )

        if not 0 <= self.index < count:
            raise UsageError(f"{option} {self.text}: drone index must be in 0..{count - 1}")
        value = self.value
        return {
            "loss": lambda: PacketLoss(value),
            "latency": lambda: Latency(value),
            "drop": lambda: LinkDrop(duration_s=value),
            "stall": lambda: LinkDrop(duration_s=value),
            "lighthouse-loss": lambda: LighthouseLoss(duration_s=value),
            "low-battery": lambda: LowBattery(value),
            "push": lambda: Push(value),
        }[self.kind]()


def fault_spec(text: str) -> FaultSpec:
    """argparse type of ``INDEX:KIND[=VALUE][@S]``."""
    spec, at_sign, at = text.partition("@")
    index_text, colon, kind_value = spec.partition(":")
    kind, _, value_text = kind_value.partition("=")
    if not colon or not index_text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"{text!r}: expected INDEX:KIND[=VALUE][@S]")
    if kind not in FAULT_KINDS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: unknown kind {kind!r}; valid: {', '.join(FAULT_KINDS)}"
        )
    if kind in _NEEDS_VALUE and not value_text:
        raise argparse.ArgumentTypeError(
            f"{text!r}: {kind} needs a value ({kind}={FAULT_KINDS[kind].split(':')[0]})"
        )
    value = None
    if value_text:
        try:
            value = _number(value_text)
        except argparse.ArgumentTypeError as err:
            raise argparse.ArgumentTypeError(f"{text!r}: {err}") from None
        limits = {
            "loss": (0.0, 1.0),
            "latency": (0.0, 10.0),
            "low-battery": (2.5, 4.3),
            "push": (0.0, 5.0),
        }
        low, high = limits.get(kind, (0.0, math.inf))
        positive = kind in ("drop", "stall", "lighthouse-loss", "push")
        if not low <= value <= high or (positive and not value > 0):
            bound = "> 0" if positive else f"in {low:g}..{high:g}"
            raise argparse.ArgumentTypeError(f"{text!r}: the {kind} value must be {bound}")
    at_s = 0.0
    if at_sign:
        try:
            at_s = _number(at)
        except argparse.ArgumentTypeError as err:
            raise argparse.ArgumentTypeError(f"{text!r}: @S: {err}") from None
        if at_s < 0:
            raise argparse.ArgumentTypeError(f"{text!r}: @S must be >= 0 seconds")
    return FaultSpec(text, int(index_text), kind, value, at_s)


def fault_help() -> str:
    return "; ".join(f"{kind}={meaning}" for kind, meaning in FAULT_KINDS.items())
