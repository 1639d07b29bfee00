"""Links to the Crazyflies that mark tracked obstacles: their poses and status, never a command.

A tracked obstacle's Crazyflie (Lighthouse deck, motors off, carried by a person or a cart) is
read through cflib's log blocks exactly like a UAV, on the same kind of link (in the same link
worker as the UAVs of its Crazyradio). :class:`ObserverLink` wraps that link and offers only
what reads: it has no takeoff, setpoint, arming or parameter method, and no sender is ever made
for it, so the flight stack cannot command the obstacle by mistake.

:class:`TrackSource` is what the 50 Hz loop reads the obstacles from: the latest pose of each,
as a :class:`~rrtapf_flight.link.board.Telemetry` snapshot. The Crazyflies' telemetry board is
one; a motion-capture feed would be another, without a change to the navigator or the loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from rrtapf_flight.errors import RrtapfError
from rrtapf_flight.link.board import Telemetry
from rrtapf_flight.link.preflight import (
    PreflightParams,
    PreflightResult,
    check_lighthouse,
    result_collector,
)
from rrtapf_flight.link.protocol import Link
from rrtapf_flight.link.samples import LinkStats, PoseSample, StatusSample


class TrackSource(Protocol):
    def snapshot(self) -> Telemetry:
        """The latest pose of every tracked obstacle, in mission order (NaN: none yet)."""
        ...


class ObserverLink:
    """The read-only side of the link to a tracked obstacle's Crazyflie."""

    __slots__ = ("_link",)

    def __init__(self, link: Link) -> None:
        self._link = link

    @property
    def obstacle_id(self) -> str:
        return self._link.uav_id

    @property
    def uri(self) -> str:
        return self._link.uri

    @property
    def is_connected(self) -> bool:
        return self._link.is_connected

    @property
    def link_lost_reason(self) -> str | None:
        return self._link.link_lost_reason

    def now(self) -> float:
        return self._link.now()

    def latest_pose(self) -> PoseSample | None:
        return self._link.latest_pose()

    def latest_status(self) -> StatusSample | None:
        return self._link.latest_status()

    def wait_for_pose(self, timeout_s: float, after_s: float | None = None) -> PoseSample:
        return self._link.wait_for_pose(timeout_s, after_s)

    def wait_for_status(self, timeout_s: float, after_s: float | None = None) -> StatusSample:
        return self._link.wait_for_status(timeout_s, after_s)

    def add_pose_listener(self, listener) -> None:
        self._link.add_pose_listener(listener)

    def stats(self) -> LinkStats:
        return self._link.stats()

    def __repr__(self) -> str:
        return f"ObserverLink({self.obstacle_id!r}, {self.uri!r})"


def run_observer_preflight(
    observer: ObserverLink, params: PreflightParams | None = None
) -> list[PreflightResult]:
    """The checks of a tracked obstacle: ``lighthouse`` (its positioning feeds the estimator)
    and ``pose`` (fresh poses arrive). Nothing is sent to it: no estimator reset, no arming."""
    params = params or PreflightParams()
    results, add = result_collector(observer.obstacle_id)
    began_s = observer.now()
    try:
        status = observer.wait_for_status(params.status_timeout_s, after_s=began_s)
        check_lighthouse(add, status.lighthouse_status, params)
    except RrtapfError as err:
        add("lighthouse", False, None, f"no status from the tracked obstacle: {err}")
    try:
        pose = observer.wait_for_pose(params.pose_timeout_s, after_s=began_s)
        add(
            "pose",
            True,
            tuple(round(v, 3) for v in pose.position_m),
            "poses arrive: at ({:.2f}, {:.2f}, {:.2f}) m".format(*pose.position_m),
        )
    except RrtapfError as err:
        add("pose", False, None, f"no fresh pose: {err}")
    return results


def observer_pairs(
    obstacles: Sequence, uri_overrides: dict[str, str] | None = None
) -> list[tuple[str, str]]:
    """(obstacle id, URI) of every tracked obstacle of a mission, in mission order."""
    overrides = uri_overrides or {}
    return [(o.id, overrides.get(o.id, o.tracked.uri)) for o in obstacles if o.tracked is not None]
