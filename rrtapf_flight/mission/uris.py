"""The URI forms a UAV may be reached by, checked without cflib: every command that loads a
mission refuses a malformed URI (``FILE:LINE: uavs[0].uri: ...``, exit 2) before anything runs.

:data:`FORMS` maps each scheme to the form shown in messages and to a check of the rest of the
URI; :mod:`rrtapf_flight.link.uri` adds the cflib driver of each scheme. Numbers are ASCII digits
(``str.isdigit`` would take ``０``), and :func:`uri_identity` says when two spellings reach the
same Crazyflie (``E7E7E7E701`` and ``e7e7e7e701``, channel ``080`` and ``80``, another dongle).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from types import MappingProxyType
from urllib.parse import parse_qs, urlsplit

RADIO_CHANNELS = range(0, 126)
"""nRF24 channels a Crazyradio can use (2400 + n MHz)."""
RADIO_DATA_RATES = ("250K", "1M", "2M")
SIMRADIO_ACK_TIMEOUT_MS = 10.0
SIMRADIO_RETRIES = 100
RADIO_DEFAULT_CHANNEL = 2
RADIO_DEFAULT_DATA_RATE = "2M"
RADIO_DEFAULT_ADDRESS = 0xE7E7E7E7E7
"""cflib's defaults for the parts a ``radio://`` URI leaves out."""
_DIGITS = re.compile(r"[0-9]+")
MAX_DONGLE = 255


def _query(uri: str) -> dict[str, list[str]]:
    """The URI's query options; ValueError for one given twice."""
    query = parse_qs(urlsplit(uri).query, keep_blank_values=True)
    twice = sorted(key for key, values in query.items() if len(values) > 1)
    if twice:
        raise ValueError(f"option(s) {', '.join(twice)} given more than once")
    return query


def simradio_options(uri: str) -> tuple[float, int]:
    """(ack timeout in s, retries) of a ``simradio://`` URI; ValueError when malformed."""
    query = _query(uri)
    unknown = set(query) - {"ack_timeout_ms", "retries"}
    if unknown:
        raise ValueError(
            f"unknown option(s) {', '.join(sorted(unknown))} (valid: ack_timeout_ms, retries)"
        )
    try:
        timeout_ms = float(query.get("ack_timeout_ms", [SIMRADIO_ACK_TIMEOUT_MS])[0])
        retries = int(query.get("retries", [SIMRADIO_RETRIES])[0])
    except ValueError:
        raise ValueError("ack_timeout_ms must be a number and retries an integer") from None
    if not 0 < timeout_ms < 10_000 or not 1 <= retries <= 100_000:
        raise ValueError("ack_timeout_ms must be in (0, 10000) and retries >= 1")
    return timeout_ms / 1000.0, retries


def _host_port_problem(uri: str) -> str | None:
    parts = urlsplit(uri)
    if parts.path not in ("", "/") or parts.query:
        return "expected only host:port after '//'"
    if parts.username is not None:
        return "no user or password goes before the host"
    if not parts.hostname:
        return "missing host"
    if not _DIGITS.fullmatch(parts.netloc.rpartition(":")[2]):
        return "port must be an integer 1..65535"
    try:
        port = parts.port
    except ValueError:
        return "port must be an integer 1..65535"
    if port is None or not 1 <= port <= 65535:
        return "port must be an integer 1..65535"
    return None


def _simradio_problem(uri: str) -> str | None:
    problem = _host_port_problem(uri.split("?", 1)[0])
    if problem is not None:
        return problem
    try:
        simradio_options(uri)
    except ValueError as err:
        return str(err)
    return None


def _radio_problem(uri: str) -> str | None:
    parts = urlsplit(uri)
    dongle = parts.netloc
    if not dongle:
        return "missing dongle number (radio://0/...)"
    if not (_DIGITS.fullmatch(dongle) or re.fullmatch(r"[0-9A-Fa-f]{10}", dongle)):
        return f"dongle {dongle!r} is neither a number nor a 10-digit serial"
    if len(dongle) != 10 and int(dongle) > MAX_DONGLE:  # ten characters: a serial
        return f"dongle {dongle} is beyond any machine's Crazyradios (0..{MAX_DONGLE})"
    path = [p for p in parts.path.split("/") if p]
    if len(path) > 3:
        return "too many path parts (radio://DONGLE/CHANNEL/RATE/ADDRESS)"
    if path:
        if not _DIGITS.fullmatch(path[0]) or int(path[0]) not in RADIO_CHANNELS:
            return f"channel {path[0]!r} must be an integer 0..125"
    if len(path) > 1 and path[1] not in RADIO_DATA_RATES:
        return f"data rate {path[1]!r} must be one of {', '.join(RADIO_DATA_RATES)}"
    if len(path) > 2 and not re.fullmatch(r"[0-9A-Fa-f]{1,10}", path[2]):
        return f"address {path[2]!r} must be 1 to 10 hex digits"
    query = _query(uri)
    unknown = set(query) - {"rate_limit"}
    if unknown:
        return f"unknown query option(s) {', '.join(sorted(unknown))} (valid: rate_limit)"
    if "rate_limit" in query:
        limit = query["rate_limit"][0]
        if not _DIGITS.fullmatch(limit) or int(limit) == 0:
            return "rate_limit must be a positive integer (packets per second)"
    return None


def _usb_problem(uri: str) -> str | None:
    if not re.fullmatch(r"usb://[0-9]+", uri):
        return "expected usb://N (N = device number, 0 for the first)"
    return None


FORMS: Mapping[str, tuple[str, Callable[[str], str | None]]] = MappingProxyType(
    {
        "radio": ("radio://DONGLE/CHANNEL/RATE/ADDRESS", _radio_problem),
        "udp": ("udp://HOST:PORT", _host_port_problem),
        "usb": ("usb://N", _usb_problem),
        "tcp": ("tcp://HOST:PORT", _host_port_problem),
        "simradio": ("simradio://HOST:PORT[?ack_timeout_ms=MS&retries=N]", _simradio_problem),
    }
)
"""Every scheme we accept, in the order they are listed in messages: (form, check)."""


def valid_forms() -> str:
    return ", ".join(form for form, _ in FORMS.values())


def uri_problem(uri: str) -> str | None:
    """What is wrong with ``uri`` (None: nothing), as one phrase for an error message."""
    scheme_name, sep, _ = uri.partition("://")
    if not sep:
        return f"URI {uri!r} has no scheme; valid: {valid_forms()}"
    entry = FORMS.get(scheme_name)
    if entry is None:
        return f"URI {uri!r}: unknown scheme {scheme_name!r}; valid: {valid_forms()}"
    form, check = entry
    if "#" in uri:
        problem: str | None = "a fragment (#...) is not part of a Crazyflie URI"
    else:
        try:
            problem = check(uri)
        except ValueError as exc:  # urlsplit: an unclosed IPv6 bracket, a port out of range
            problem = str(exc)
    if problem:
        return f"URI {uri!r}: {problem} (form: {form})"
    return None


def uri_identity(uri: str) -> tuple:
    """What a valid URI reaches, for telling two spellings of one Crazyflie apart from two
    Crazyflies: a radio's channel, data rate and address (whichever dongle, cflib's defaults
    for the parts left out), a network host (lower case) and port, a USB device number."""
    scheme, _, _ = uri.partition("://")
    parts = urlsplit(uri)
    if scheme == "radio":
        path = [p for p in parts.path.split("/") if p]
        channel = int(path[0]) if path else RADIO_DEFAULT_CHANNEL
        rate = path[1] if len(path) > 1 else RADIO_DEFAULT_DATA_RATE
        address = int(path[2], 16) if len(path) > 2 else RADIO_DEFAULT_ADDRESS
        return ("radio", channel, rate, address)
    if scheme == "usb":
        return ("usb", int(uri[len("usb://") :]))
    # udp, tcp, simradio: the same host and port is the same drone, whatever the options
    host = (parts.hostname or "").lower()
    return (scheme, "127.0.0.1" if host == "localhost" else host, parts.port)
