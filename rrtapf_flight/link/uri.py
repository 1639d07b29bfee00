"""The URI schemes a UAV may be reached by: one explicit table, checked before cflib sees a URI.

cflib picks a driver by trying every registered driver class until one accepts the URI (its
``get_link_driver`` loop), and a malformed URI surfaces late, as a ``connection_failed`` string.
Here the scheme alone selects the transport: :data:`SCHEMES` maps each scheme to its cflib driver
class and to a validator of the rest of the URI, so a mistake is a :class:`LinkError` that names
the UAV, before anything is opened. Nothing above ``link`` knows simulator from hardware: a
simulated drone is just a ``udp://`` URI, or a ``simradio://`` one for the radio's acknowledged
uplink (:mod:`rrtapf_flight.link.simradio`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from urllib.parse import parse_qs, urlsplit

from cflib.crtp.crtpdriver import CRTPDriver
from cflib.crtp.radiodriver import RadioDriver
from cflib.crtp.tcpdriver import TcpDriver
from cflib.crtp.udpdriver import UdpDriver
from cflib.crtp.usbdriver import UsbDriver

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link.simradio import SimRadioDriver, uri_options

RADIO_CHANNELS = range(0, 126)
"""nRF24 channels a Crazyradio can use (2400 + n MHz)."""
RADIO_DATA_RATES = ("250K", "1M", "2M")


@dataclass(frozen=True)
class UriScheme:
    """One transport: the URI form a user writes, the cflib driver that speaks it."""

    scheme: str
    form: str
    """The accepted form, as shown in error messages."""
    driver: type[CRTPDriver]
    check: Callable[[str], str | None]
    """Returns what is wrong with a URI of this scheme, or None."""


@dataclass(frozen=True)
class LinkUri:
    """A validated URI."""

    uri: str
    scheme: UriScheme


def _host_port_problem(uri: str) -> str | None:
    parts = urlsplit(uri)
    if parts.path not in ("", "/") or parts.query:
        return "expected only host:port after '//'"
    if not parts.hostname:
        return "missing host"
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
        uri_options(uri)
    except ValueError as err:
        return str(err)
    return None


def _radio_problem(uri: str) -> str | None:
    parts = urlsplit(uri)
    dongle = parts.netloc
    if not dongle:
        return "missing dongle number (radio://0/...)"
    if not (dongle.isdigit() or re.fullmatch(r"[0-9A-Fa-f]{10}", dongle)):
        return f"dongle {dongle!r} is neither a number nor a 10-digit serial"
    path = [p for p in parts.path.split("/") if p]
    if len(path) > 3:
        return "too many path parts (radio://DONGLE/CHANNEL/RATE/ADDRESS)"
    if path:
        if not path[0].isdigit() or int(path[0]) not in RADIO_CHANNELS:
            return f"channel {path[0]!r} must be an integer 0..125"
    if len(path) > 1 and path[1] not in RADIO_DATA_RATES:
        return f"data rate {path[1]!r} must be one of {', '.join(RADIO_DATA_RATES)}"
    if len(path) > 2 and not re.fullmatch(r"[0-9A-Fa-f]{1,10}", path[2]):
        return f"address {path[2]!r} must be 1 to 10 hex digits"
    query = parse_qs(parts.query, keep_blank_values=True)
    unknown = set(query) - {"rate_limit"}
    if unknown:
        return f"unknown query option(s) {', '.join(sorted(unknown))} (valid: rate_limit)"
    if "rate_limit" in query and not query["rate_limit"][0].isdigit():
        return "rate_limit must be a positive integer (packets per second)"
    return None


def _usb_problem(uri: str) -> str | None:
    if not re.fullmatch(r"usb://[0-9]+", uri):
        return "expected usb://N (N = device number, 0 for the first)"
    return None


SCHEMES: Mapping[str, UriScheme] = MappingProxyType({
    s.scheme: s
    for s in (
        UriScheme("radio", "radio://DONGLE/CHANNEL/RATE/ADDRESS", RadioDriver, _radio_problem),
        UriScheme("udp", "udp://HOST:PORT", UdpDriver, _host_port_problem),
        UriScheme("usb", "usb://N", UsbDriver, _usb_problem),
        UriScheme("tcp", "tcp://HOST:PORT", TcpDriver, _host_port_problem),
        UriScheme("simradio", "simradio://HOST:PORT[?ack_timeout_ms=MS&retries=N]",
                  SimRadioDriver, _simradio_problem),
    )
})
"""Every scheme we accept, in the order they are listed in error messages."""


def _valid_forms() -> str:
    return ", ".join(s.form for s in SCHEMES.values())


def parse_uri(uri: str, uav_id: str | None = None) -> LinkUri:
    """Validate ``uri`` against :data:`SCHEMES`; raise :class:`LinkError` naming the UAV."""
    who = f"UAV {uav_id}: " if uav_id is not None else ""
    scheme_name, sep, _ = uri.partition("://")
    if not sep:
        raise LinkError(f"{who}URI {uri!r} has no scheme; valid: {_valid_forms()}")
    scheme = SCHEMES.get(scheme_name)
    if scheme is None:
        raise LinkError(
            f"{who}URI {uri!r}: unknown scheme {scheme_name!r}; valid: {_valid_forms()}")
    problem = scheme.check(uri)
    if problem is not None:
        raise LinkError(f"{who}URI {uri!r}: {problem} (form: {scheme.form})")
    return LinkUri(uri=uri, scheme=scheme)
