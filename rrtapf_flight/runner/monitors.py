"""In-flight safety monitors: each condition, when it starts, is one event with a defined reaction.

Pure: a :class:`TickSnapshot` (what the runner knows at one tick) and the set of conditions that
were already active go in; the new events and the updated set come out. Conditions are
edge-triggered, so a UAV that stays too close to an obstacle is reported once, and again only
after it has cleared. Each monitor is one function of :data:`MONITORS`.

Reactions (what the runner does): ``hold`` (the UAV keeps its last setpoint), ``land_uav``,
``land_all``, ``none`` (logged only). The geofence itself is not a monitor but a clamp applied to
every setpoint (:func:`rrtapf_flight.controller.reference.clamp_to_zone`); a *measured* pose
outside the zone is a monitor event.

Distances to obstacles count the UAV's own size: a UAV's centre within
``safety.uav_radius + safety.min_obstacle_clearance`` of an obstacle's surface is a clearance
event, so the monitor fires while the propellers are still ``min_obstacle_clearance`` away.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from rrtapf_flight.mission.model import Box
from rrtapf_flight.params.control import SafetyParams
from rrtapf_flight.planning.world import World2D

Reaction = Literal["none", "hold", "land_uav", "land_all"]


@dataclass(frozen=True)
class MonitorEvent:
    kind: str
    """geofence, stale_pose_hold, stale_pose_land, link_lost, positioning_lost, separation,
    clearance, clearance_deferred, moving_obstacle_close, low_battery, loop_overrun,
    loop_overrun_abort."""
    uav_id: str | None
    message: str
    reaction: Reaction


@dataclass(frozen=True)
class TickSnapshot:
    """What the runner knows at one tick; arrays are per UAV in mission order."""

    uav_ids: tuple[str, ...]
    flying: np.ndarray
    """(N,) bool: the UAV is airborne under our control (not landing, landed or lost)."""
    position_m: np.ndarray
    """(N, 3) latest measured pose; NaN rows where none was ever received."""
    pose_age_s: np.ndarray
    """(N,) age of the latest pose (inf where none)."""
    battery_v: np.ndarray
    """(N,) latest battery voltage (NaN where unknown)."""
    link_up: np.ndarray
    """(N,) bool."""
    consecutive_overruns: int
    positioning_ok: np.ndarray | None = None
    """(N,) bool: the positioning system feeds the estimator (``lighthouse.status`` 2); None:
    unknown (the firmware has no such variable)."""
    in_air: np.ndarray | None = None
    """(N,) bool: UAVs that may be in the air (flying, landing, just lost); the separation
    monitor checks every pair of them with at least one flying. None: the flying ones."""
    landing: np.ndarray | None = None
    """(N,) bool: UAVs landing under our command (their lost link is a ``link_lost`` too)."""

    @cached_property
    def watched(self) -> np.ndarray:
        """(N,) bool: flying UAVs whose link is up: the per-UAV monitors look at these."""
        return self.flying & self.link_up

    @cached_property
    def seen(self) -> np.ndarray:
        """(N,) bool: watched UAVs with a measured pose."""
        return self.watched & np.isfinite(self.position_m).all(axis=1)


@dataclass(frozen=True)
class Limits:
    """The thresholds and the world the monitors compare a snapshot with."""

    params: SafetyParams
    min_separation_m: float
    zone: Box
    obstacle_centers_m: np.ndarray
    obstacle_radii_m: np.ndarray
    obstacle_heights_m: np.ndarray
    obstacle_moving: np.ndarray | None = None
    """(M,) bool: tracked obstacles (None: none moves)."""
    obstacle_ids: Sequence[str] | None = None
    """The obstacles' names in messages (None: ``obstacle<index>``, the mission's default)."""
    obstacle_velocities_mps: np.ndarray | None = None
    """(M, 2) the obstacles' measured velocities (None: unknown, none moves)."""
    landing_duration_s: float = 2.5
    """How long a landing takes (``control.landing_duration``): how far ahead the clearance
    monitor looks for a moving obstacle that could strike a landing UAV."""


Monitor = Callable[[TickSnapshot, Limits], Iterator[MonitorEvent]]


def link_lost(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    """A UAV under our command (flying or landing) whose link is down."""
    commanded = snap.flying | (snap.landing if snap.landing is not None else False)
    for i in np.nonzero(commanded & ~snap.link_up)[0]:
        yield MonitorEvent(
            "link_lost",
            snap.uav_ids[i],
            "link lost",
            "land_all" if limits.params.on_link_loss == "land_all" else "none",
        )


def stale_pose(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    """No pose for ``stale_pose_hold`` (hold the reference) or ``stale_pose_land`` (land)."""
    p = limits.params
    watched = snap.watched
    ages = snap.pose_age_s
    for i in np.nonzero(watched & (ages > p.stale_pose_hold_s))[0]:
        land = ages[i] > p.stale_pose_land_s
        yield MonitorEvent(
            "stale_pose_land" if land else "stale_pose_hold",
            snap.uav_ids[i],
            f"no pose for {ages[i]:.2f} s",
            "land_uav" if land else "hold",
        )


def low_battery(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    threshold = limits.params.low_battery_v
    for i in np.nonzero(snap.watched & (snap.battery_v < threshold))[0]:
        yield MonitorEvent(
            "low_battery",
            snap.uav_ids[i],
            f"battery {snap.battery_v[i]:.2f} V < {threshold} V",
            "land_uav",
        )


def positioning_lost(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    if snap.positioning_ok is None:
        return
    for i in np.nonzero(snap.watched & ~snap.positioning_ok)[0]:
        yield MonitorEvent(
            "positioning_lost",
            snap.uav_ids[i],
            "the Lighthouse no longer feeds the estimator",
            "land_uav",
        )


def geofence(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    """A measured pose outside the flight zone (every edge inclusive)."""
    zone = limits.zone
    pos = snap.position_m
    outside = (pos < (zone.x_min_m, zone.y_min_m, zone.z_min_m)) | (
        pos > (zone.x_max_m, zone.y_max_m, zone.z_max_m)
    )
    for i in np.nonzero(snap.seen & outside.any(axis=1))[0]:
        x, y, z = pos[i]
        yield MonitorEvent(
            "geofence",
            snap.uav_ids[i],
            f"pose ({x:.2f}, {y:.2f}, {z:.2f}) m is outside the zone",
            "land_uav",
        )


def clearance(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    """A UAV's edge (centre minus ``uav_radius``) closer than ``min_obstacle_clearance`` to an
    obstacle's surface, below the obstacle's top. Near a fixed obstacle the UAV lands before
    contact; near a moving (tracked) one it is reported only (``moving_obstacle_close``): the
    APF pushes it away, and a UAV landing in the obstacle's way could not get out of it. Near a
    fixed one with a moving one coming over the spot within the landing time, the landing
    waits (``clearance_deferred``, its own condition: once nothing comes, ``clearance`` starts
    and lands it if it is still too close)."""
    radii = limits.obstacle_radii_m
    if not len(radii):
        return
    p = limits.params
    pos = snap.position_m
    centers = limits.obstacle_centers_m
    surface = (
        np.hypot(pos[:, None, 0] - centers[None, :, 0], pos[:, None, 1] - centers[None, :, 1])
        - radii
    )
    near = surface < p.obstacle_limit_m
    near &= (pos[:, None, 2] <= limits.obstacle_heights_m) & snap.seen[:, None]
    for i in np.nonzero(near.any(axis=1))[0]:
        k = int(np.argmin(np.where(near[i], surface[i], np.inf)))
        gap = surface[i, k] - p.uav_radius_m
        name = limits.obstacle_ids[k] if limits.obstacle_ids is not None else f"obstacle{k}"
        text = (
            f"centre {surface[i, k]:.3f} m from {name}'s surface (edge {gap:.3f} m "
            f"with a {p.uav_radius_m:g} m radius)"
        )
        if limits.obstacle_moving is not None and limits.obstacle_moving[k]:
            yield MonitorEvent(
                "moving_obstacle_close",
                snap.uav_ids[i],
                text + ": the APF pushes it away (landing would leave it in the way)",
                "none",
            )
            continue
        coming = _moving_obstacle_in_the_way(pos[i, :2], limits)
        if coming is None:
            yield MonitorEvent("clearance", snap.uav_ids[i], text, "land_uav")
        else:
            yield MonitorEvent(
                "clearance_deferred",
                snap.uav_ids[i],
                f"{text}: not landing while {coming} would pass over the spot within the "
                f"{limits.landing_duration_s:g} s descent",
                "none",
            )


def _moving_obstacle_in_the_way(xy_m: np.ndarray, limits: Limits) -> str | None:
    """The name of a moving obstacle whose sweep over the next landing duration (its disc
    carried along its measured velocity) comes within ``uav_radius + min_obstacle_clearance``
    of ``xy_m``; None if there is none."""
    velocities, moving = limits.obstacle_velocities_mps, limits.obstacle_moving
    if velocities is None or moving is None:
        return None
    coming = np.flatnonzero(moving & np.any(velocities != 0.0, axis=1))
    if not len(coming):
        return None
    zone, starts = limits.zone, limits.obstacle_centers_m[coming]
    spot = World2D(zone.x_min_m, zone.x_max_m, zone.y_min_m, zone.y_max_m, xy_m[None], [0.0])
    sweeps = spot.segment_clearances(
        starts, starts + velocities[coming] * limits.landing_duration_s
    )
    reached = np.flatnonzero(
        sweeps - limits.obstacle_radii_m[coming] < limits.params.obstacle_limit_m
    )
    if not len(reached):
        return None
    k = int(coming[reached[0]])
    return limits.obstacle_ids[k] if limits.obstacle_ids is not None else f"obstacle{k}"


def separation(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    """Two UAVs in the air closer than ``min_separation`` (3-D, centre to centre), at least
    one of them flying; a landing or just-lost UAV counts while its pose is fresh."""
    flying = snap.flying
    pos = snap.position_m
    in_air = flying if snap.in_air is None else (snap.in_air | flying)
    fresh = snap.pose_age_s <= limits.params.stale_pose_land_s
    index = np.nonzero(in_air & np.isfinite(pos).all(axis=1) & (fresh | flying))[0]
    if len(index) < 2:
        return
    delta = pos[index, None, :] - pos[index]
    squared = np.einsum("ijk,ijk->ij", delta, delta)
    near = squared < (limits.min_separation_m * (1.0 + 1e-9)) ** 2  # a superset of the close
    if np.count_nonzero(near) == len(index):  # only the diagonal: nobody is close
        return
    distance = np.sqrt(squared)  # the test itself on distances, as at the limit it always was
    some_flying = flying[index][:, None] | flying[index][None, :]
    close = np.triu((distance < limits.min_separation_m) & some_flying, k=1)
    for a, b in zip(*np.nonzero(close), strict=True):
        yield MonitorEvent(
            "separation",
            f"{snap.uav_ids[index[a]]}/{snap.uav_ids[index[b]]}",
            f"{distance[a, b]:.3f} m apart (< {limits.min_separation_m} m)",
            "land_all",
        )


def overruns(snap: TickSnapshot, limits: Limits) -> Iterator[MonitorEvent]:
    count = snap.consecutive_overruns
    if count >= limits.params.max_consecutive_overruns:
        yield MonitorEvent(
            "loop_overrun_abort", None, f"{count} loop overruns in a row", "land_all"
        )
    elif count:
        yield MonitorEvent("loop_overrun", None, "the loop missed its deadline", "none")


MONITORS: tuple[Monitor, ...] = (
    link_lost,
    stale_pose,
    low_battery,
    positioning_lost,
    geofence,
    clearance,
    separation,
    overruns,
)
"""Every monitor, in the order their events are reported within a tick."""


def check(
    snap: TickSnapshot,
    params: SafetyParams,
    min_separation_m: float,
    zone: Box,
    obstacle_centers_m: np.ndarray,
    obstacle_radii_m: np.ndarray,
    obstacle_heights_m: np.ndarray,
    active: frozenset[tuple[str, str | None]],
    obstacle_moving: np.ndarray | None = None,
    obstacle_ids: Sequence[str] | None = None,
    obstacle_velocities_mps: np.ndarray | None = None,
    landing_duration_s: float = 2.5,
) -> tuple[list[MonitorEvent], frozenset[tuple[str, str | None]]]:
    """Evaluate every monitor; returns the events that started now and the active set."""
    limits = Limits(
        params,
        min_separation_m,
        zone,
        obstacle_centers_m,
        obstacle_radii_m,
        obstacle_heights_m,
        obstacle_moving,
        obstacle_ids,
        obstacle_velocities_mps,
        landing_duration_s,
    )
    conditions: dict[tuple[str, str | None], MonitorEvent] = {}
    for monitor in MONITORS:
        for event in monitor(snap, limits):
            conditions.setdefault((event.kind, event.uav_id), event)
    started = [event for key, event in conditions.items() if key not in active]
    return started, frozenset(conditions)
