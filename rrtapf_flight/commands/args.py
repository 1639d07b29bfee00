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
import ipaddress
import math
import re
import socket
import stat
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from rrtapf_flight.mission.yamlnodes import DECIMAL_INTEGER, DECIMAL_NUMBER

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
_DECIMAL = re.compile(DECIMAL_NUMBER)
_INTEGER = re.compile(DECIMAL_INTEGER)
_HOST_LABEL = r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
_HOST_NAME = re.compile(rf"(?=.{{1,253}}$){_HOST_LABEL}(\.{_HOST_LABEL})*\.?")


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr, with exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def _number(text: str) -> float:
    if text.lower().lstrip("+-") in ("nan", "inf", "infinity"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    if not _DECIMAL.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


MAX_SECONDS = 1e6
"""The longest duration any option takes (11.6 days): ``1e300`` is a typo, not a plan."""


def positive_seconds(text: str) -> float:
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0 seconds")
    if value > MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"{text!r} must be <= {MAX_SECONDS:g} seconds")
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


def _integer(text: str, minimum: int) -> int:
    if not _INTEGER.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer")
    value = int(text)
    if value < minimum:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= {minimum}")
    if value >= 2**63:
        raise argparse.ArgumentTypeError(f"{text!r} is too large")
    return value


def non_negative_int(text: str) -> int:
    return _integer(text, 0)


def int_in(minimum: int, maximum: int) -> Any:
    """An argparse type of an integer in ``minimum..maximum``."""

    def parse(text: str) -> int:
        value = _integer(text, minimum)
        if value > maximum:
            raise argparse.ArgumentTypeError(f"{text!r} must be <= {maximum}")
        return value

    parse.__name__ = f"integer {minimum}..{maximum}"
    return parse


def port(text: str) -> int:
    value = _integer(text, 0)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} must be a port 1..65535")
    return value


def live_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` of the live view: HOST an IP address or a name that resolves."""
    from rrtapf_flight.runner.live import parse_address

    try:
        host, port_number = parse_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None
    bare = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    try:
        ipaddress.ip_address(bare)
    except ValueError:
        if not _HOST_NAME.fullmatch(bare) or bare.replace(".", "").isdigit():
            raise argparse.ArgumentTypeError(
                f"{text!r}: {host!r} is neither an IP address nor a host name"
            ) from None
        try:
            socket.getaddrinfo(bare, port_number)
        except (OSError, UnicodeError) as exc:
            raise argparse.ArgumentTypeError(f"{text!r}: host {host!r}: {exc}") from None
    return bare, port_number


def ipv4_host(text: str) -> str:
    """An address the simulator can bind: IPv4 (cflib's UDP driver speaks only IPv4)."""
    if text.lower() == "localhost":
        return "localhost"
    try:
        return str(ipaddress.IPv4Address(text))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an IPv4 address (cflib's UDP driver speaks only IPv4)"
        ) from None


def positive_int(text: str) -> int:
    return _integer(text, 1)


def _expanded(text: str) -> Path:
    try:
        return Path(text).expanduser()
    except RuntimeError as exc:  # ~user of no such user
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def _existing_kind(path: Path) -> int | None:
    """The ``st_mode`` of ``path`` (None: nothing there)."""
    try:
        return path.stat().st_mode
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        raise argparse.ArgumentTypeError(f"{str(path)!r}: {exc}") from None


def new_file(text: str, suffixes: tuple[str, ...] = ()) -> str:
    """A file to write: its directory must exist (nothing is created at the caller's whim),
    and what is there, if anything, a regular file (``/dev/full``, a directory: refused);
    with ``suffixes``, its name ends in one (so that a typo cannot overwrite a mission)."""
    if not text or text.endswith(("/", "\\")):
        raise argparse.ArgumentTypeError(f"{text!r} is not a file name")
    if suffixes and not text.lower().endswith(suffixes):
        raise argparse.ArgumentTypeError(
            f"{text!r}: the file name must end in {' or '.join(suffixes)}"
        )
    path = _expanded(text)
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: directory {str(path.parent)!r} does not exist")
    mode = _existing_kind(path)
    if mode is not None and not stat.S_ISREG(mode):
        kind = "a directory" if stat.S_ISDIR(mode) else "not a regular file"
        raise argparse.ArgumentTypeError(f"{text!r} is {kind}")
    return str(path)


def mcap_file(text: str) -> str:
    """A flight log to write: :func:`new_file` named ``*.mcap``."""
    return new_file(text, (".mcap",))


def image_file(text: str) -> str:
    """A figure to write: :func:`new_file` named ``*.png`` (or ``.svg``, ``.pdf``, ``.jpg``)."""
    return new_file(text, (".png", ".svg", ".pdf", ".jpg", ".jpeg"))


def output_dir(text: str) -> str:
    """A directory to write files into: made if missing, but only inside one that exists."""
    if not text:
        raise argparse.ArgumentTypeError("'' is not a directory name")
    path = _expanded(text)
    mode = _existing_kind(path)
    if mode is not None:
        if not stat.S_ISDIR(mode):
            raise argparse.ArgumentTypeError(f"{text!r} exists and is not a directory")
        try:  # before any work: a run must not end on a directory it cannot write
            tempfile.TemporaryFile(dir=path).close()
        except OSError as exc:
            raise argparse.ArgumentTypeError(
                f"{text!r}: cannot write in it: {exc.strerror or exc}"
            ) from None
        return str(path)
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: directory {str(path.parent)!r} does not exist")
    return str(path)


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
    if not colon or not re.fullmatch(r"[0-9]+", index_text):
        raise argparse.ArgumentTypeError(f"{text!r}: expected INDEX:KIND[=VALUE][@S]")
    if kind not in FAULT_KINDS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: unknown kind {kind!r}; valid: {', '.join(FAULT_KINDS)}"
        )
    if "=" in kind_value and not value_text:
        raise argparse.ArgumentTypeError(f"{text!r}: '=' without a value")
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
