"""The URI schemes a UAV may be reached by: one explicit table, checked before cflib sees a URI.

cflib picks a driver by trying every registered driver class until one accepts the URI (its
``get_link_driver`` loop), and a malformed URI surfaces late, as a ``connection_failed`` string.
Here the scheme alone selects the transport: :data:`SCHEMES` maps each scheme to its cflib driver
class and to the check of :mod:`rrtapf_flight.mission.uris` (the same one the mission loader
runs), so a mistake is a :class:`LinkError` that names the UAV, before anything is opened.
Nothing above ``link`` knows simulator from hardware: a simulated drone is just a ``udp://`` URI,
or a ``simradio://`` one for the radio's acknowledged uplink (:mod:`rrtapf_flight.link.simradio`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from cflib.crtp.crtpdriver import CRTPDriver
from cflib.crtp.radiodriver import RadioDriver
from cflib.crtp.tcpdriver import TcpDriver
from cflib.crtp.udpdriver import UdpDriver
from cflib.crtp.usbdriver import UsbDriver

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link.simradio import SimRadioDriver
from rrtapf_flight.mission.uris import FORMS, uri_problem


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


_DRIVERS: dict[str, type[CRTPDriver]] = {
    "radio": RadioDriver,
    "udp": UdpDriver,
    "usb": UsbDriver,
    "tcp": TcpDriver,
    "simradio": SimRadioDriver,
}

SCHEMES: Mapping[str, UriScheme] = MappingProxyType(
    {name: UriScheme(name, form, _DRIVERS[name], check) for name, (form, check) in FORMS.items()}
)
"""Every scheme we accept, in the order they are listed in error messages."""


def parse_uri(uri: str, uav_id: str | None = None) -> LinkUri:
    """Validate ``uri`` against :data:`SCHEMES`; raise :class:`LinkError` naming the UAV."""
    problem = uri_problem(uri)
    if problem is not None:
        who = f"UAV {uav_id}: " if uav_id is not None else ""
        raise LinkError(f"{who}{problem}")
    return LinkUri(uri=uri, scheme=SCHEMES[uri.partition("://")[0]])
