"""The radio budget of a mission: how many packets each Crazyradio must carry, said before flight.

A Crazyradio talks to one Crazyflie at a time: it sends a packet and the drone's acknowledgement
brings one packet back, so a dongle shared by several drones shares one stream of *exchanges*
among them. Per UAV, a flight asks for

- uplink: one setpoint per control tick (``control.rate_hz``) and cflib's link-statistics ping
  (one every 100 ms, ``link_statistics.py``);
- downlink: the pose log block (``control.pose_rate_hz``), the status block (10 Hz) and the
  pings' echoes;

and needs ``max(uplink, downlink)`` exchanges per second (each exchange carries one packet each
way); a tracked obstacle's Crazyflie asks for the same downlink and only the pings up
(:func:`observer_demand`). What one radio carries: about :data:`RADIO_CAPACITY_PPS` exchanges per
second, the figure Bitcraze gives for the Crazyradio's USB protocol ("This protocol permits to
transfer about 500 packets per seconds", wiki.bitcraze.io, *Usb and Radio protocol of the
Crazyradio dongle*); cflib 0.1.34 uses that protocol and sets each link's channel and address
before its packets, so with several drones per dongle the real figure is lower, not higher. URIs
``radio://N/...`` with the same N share dongle N; other transports (``udp``, ``simradio``, ``usb``,
``tcp``) have no radio.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from urllib.parse import urlsplit

RADIO_CAPACITY_PPS = 500.0
"""Exchanges per second one Crazyradio carries (Bitcraze's figure; see the module docstring)."""
PING_HZ = 10.0
"""cflib's link-statistics ping (up) and its echo (down), per link."""
STATUS_HZ = 10.0
"""The runner's status log block (battery, yaw, supervisor, Lighthouse)."""
WARN_FRACTION = 0.8
"""Above this share of the capacity a radio is reported as close to full."""


@dataclass(frozen=True)
class LinkDemand:
    """Packets per second one UAV's link asks for."""

    uplink_pps: float
    downlink_pps: float

    @property
    def exchanges_pps(self) -> float:
        return max(self.uplink_pps, self.downlink_pps)


def link_demand(setpoint_hz: float, pose_hz: float, status_hz: float = STATUS_HZ) -> LinkDemand:
    return LinkDemand(setpoint_hz + PING_HZ, pose_hz + status_hz + PING_HZ)


def observer_demand(pose_hz: float, status_hz: float = STATUS_HZ) -> LinkDemand:
    """A tracked obstacle's link: its poses and status down, nothing but pings up."""
    return link_demand(0.0, pose_hz, status_hz)


@dataclass(frozen=True)
class RadioLoad:
    """The load of one Crazyradio dongle."""

    radio: str
    """``radio://N``."""
    uav_ids: tuple[str, ...]
    exchanges_pps: float
    capacity_pps: float = RADIO_CAPACITY_PPS
    observers: int = 0
    """How many of ``uav_ids`` (the last ones) are tracked obstacles' Crazyflies."""

    @property
    def fraction(self) -> float:
        return self.exchanges_pps / self.capacity_pps

    @property
    def over_budget(self) -> bool:
        return self.fraction > 1.0

    def line(self) -> str:
        """One line for the operator: the load and, if it is too much, what to change."""
        uavs = len(self.uav_ids) - self.observers
        who = " and ".join(
            part
            for part in (
                f"{uavs} UAVs" if uavs else "",
                f"{self.observers} tracked obstacles" if self.observers else "",
            )
            if part
        )
        share = (
            f"{self.radio}: {who} ({', '.join(self.uav_ids)}) ask "
            f"for about {self.exchanges_pps:.0f} packets/s of the ~{self.capacity_pps:.0f} "
            f"one Crazyradio carries ({self.fraction:.0%})"
        )
        if self.over_budget:
            return (
                f"WARNING: {share}: over budget. Put some UAVs on another Crazyradio "
                "(radio://1/...), lower control.pose_rate, or fly fewer UAVs per radio"
            )
        if self.fraction > WARN_FRACTION:
            return f"note: {share}: close to full"
        return share

    def as_dict(self) -> dict[str, object]:
        return {
            "radio": self.radio,
            "uav_ids": list(self.uav_ids),
            "exchanges_pps": self.exchanges_pps,
            "capacity_pps": self.capacity_pps,
            "fraction": self.fraction,
            "over_budget": self.over_budget,
        }


def dongle(uri: str) -> str | None:
    """``radio://N`` for a radio URI (N the dongle number or serial), None for other schemes."""
    if not uri.startswith("radio://"):
        return None
    return f"radio://{urlsplit(uri).netloc}"


def radio_loads(
    uavs: Iterable[tuple[str, str]],
    demand: LinkDemand,
    observers: Iterable[tuple[str, str]] = (),
    observer_load: LinkDemand | None = None,
) -> list[RadioLoad]:
    """One :class:`RadioLoad` per dongle the ``(uav_id, uri)`` pairs (then the tracked
    obstacles' ``(obstacle_id, uri)``) use, in first-use order."""
    groups: dict[str, list[tuple[str, float, bool]]] = {}
    links = [(i, u, demand, False) for i, u in uavs]
    links += [(i, u, observer_load or demand, True) for i, u in observers]
    for name, uri, need, observer in links:
        radio = dongle(uri)
        if radio is not None:
            groups.setdefault(radio, []).append((name, need.exchanges_pps, observer))
    return [
        RadioLoad(
            radio,
            tuple(n for n, _, o in sorted(items, key=lambda t: t[2])),
            sum(pps for _, pps, _ in items),
            observers=sum(o for _, _, o in items),
        )
        for radio, items in groups.items()
    ]
