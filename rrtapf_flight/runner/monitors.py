"""In-flight safety monitors: each condition, when it starts, is one event with a defined reaction.

Pure: a :class:`TickSnapshot` (what the runner knows at one tick) and the set of conditions that
were already active go in; the new events and the updated set come out. Conditions are
edge-triggered, so a UAV that stays too close to an obstacle is reported once, and again only
after it has cleared.

Reactions (what the runner does): ``hold`` (the UAV keeps its last setpoint), ``land_uav``,
``land_all``, ``none`` (logged only). The geofence itself is not a monitor but a clamp applied to
every setpoint (:func:`rrtapf_flight.controller.reference.clamp_to_zone`); a *measured* pose
outside the zone is a monitor event.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from rrtapf_flight.controller.params import SafetyParams
from rrtapf_flight.mission.model import Box

Reaction = Literal["none", "hold", "land_uav", "land_all"]


@dataclass(frozen=True)
class MonitorEvent:
    kind: str
    """geofence, stale_pose_hold, stale_pose_land, link_lost, positioning_lost, separation,
    clearance, low_battery, loop_overrun, loop_overrun_abort."""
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


def check(
    snap: TickSnapshot,
    params: SafetyParams,
    min_separation_m: float,
    zone: Box,
    obstacle_centers_m: np.ndarray,
    obstacle_radii_m: np.ndarray,
    obstacle_heights_m: np.ndarray,
    active: frozenset[tuple[str, str | None]],
) -> tuple[list[MonitorEvent], frozenset[tuple[str, str | None]]]:
    """Evaluate every monitor; returns the events that started now and the active set."""
    conditions: dict[tuple[str, str | None], MonitorEvent] = {}

    def raise_(kind: str, uav: str | None, message: str, reaction: Reaction) -> None:
        conditions[(kind, uav)] = MonitorEvent(kind, uav, message, reaction)

    flying = snap.flying
    pos = snap.position_m
    seen = flying & np.all(np.isfinite(pos), axis=1)
    lost = flying & ~snap.link_up
    watched = flying & snap.link_up
    stale_land = watched & (snap.pose_age_s > params.stale_pose_land_s)
    stale_hold = watched & ~stale_land & (snap.pose_age_s > params.stale_pose_hold_s)
    low_battery = watched & (snap.battery_v < params.low_battery_v)
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    inside = (
        (x >= zone.x_min_m)
        & (x <= zone.x_max_m)
        & (y >= zone.y_min_m)
        & (y <= zone.y_max_m)
        & (z >= zone.z_min_m)
        & (z <= zone.z_max_m)
    )
    outside = watched & seen & ~inside
    near = np.zeros((len(pos), 0), dtype=bool)
    if len(obstacle_radii_m):
        surface = (
            np.hypot(
                x[:, None] - obstacle_centers_m[None, :, 0],
                y[:, None] - obstacle_centers_m[None, :, 1],
            )
            - obstacle_radii_m
        )
        near = (surface < params.min_obstacle_clearance_m) & (z[:, None] <= obstacle_heights_m)
        near &= (watched & seen)[:, None]
    no_fix = watched & (~snap.positioning_ok if snap.positioning_ok is not None else False)
    flagged = lost | stale_land | stale_hold | low_battery | outside | no_fix | near.any(axis=1)
    for i in np.nonzero(flagged)[0]:
        uav = snap.uav_ids[i]
        if lost[i]:
            reaction: Reaction = "land_all" if params.on_link_loss == "land_all" else "none"
            raise_(
                "link_lost",
                uav,
                "link lost; the UAV is left to its firmware watchdog "
                "(level out after 0.5 s, motors off after 2 s)",
                reaction,
            )
            continue
        age = snap.pose_age_s[i]
        if stale_land[i]:
            raise_("stale_pose_land", uav, f"no pose for {age:.2f} s", "land_uav")
        elif stale_hold[i]:
            raise_("stale_pose_hold", uav, f"no pose for {age:.2f} s", "hold")
        if low_battery[i]:
            raise_(
                "low_battery",
                uav,
                f"battery {snap.battery_v[i]:.2f} V < {params.low_battery_v} V",
                "land_uav",
            )
        if no_fix[i]:
            raise_("positioning_lost", uav, "the Lighthouse no longer feeds the estimator",
                   "land_uav")
        if outside[i]:
            raise_(
                "geofence",
                uav,
                f"pose ({x[i]:.2f}, {y[i]:.2f}, {z[i]:.2f}) m is outside the zone",
                "land_uav",
            )
        if near.shape[1] and near[i].any():
            k = int(np.argmin(np.where(near[i], surface[i], np.inf)))
            raise_("clearance", uav, f"{surface[i, k]:.3f} m from obstacle {k}", "land_uav")

    in_air = flying if snap.in_air is None else (snap.in_air | flying)
    fresh = snap.pose_age_s <= params.stale_pose_land_s
    index = np.nonzero(in_air & np.all(np.isfinite(pos), axis=1) & (fresh | flying))[0]
    if len(index) > 1:
        delta = pos[index, None, :] - pos[None, index, :]
        distance = np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))
        some_flying = flying[index][:, None] | flying[index][None, :]
        upper = np.triu((distance < min_separation_m) & some_flying, k=1)
        for a, b in zip(*np.nonzero(upper), strict=True):
            pair = f"{snap.uav_ids[index[a]]}/{snap.uav_ids[index[b]]}"
            raise_(
                "separation",
                pair,
                f"{distance[a, b]:.3f} m apart (< {min_separation_m} m)",
                "land_all",
            )

    overruns = snap.consecutive_overruns
    if overruns >= params.max_consecutive_overruns:
        raise_("loop_overrun_abort", None, f"{overruns} loop overruns in a row", "land_all")
    elif overruns:
        raise_("loop_overrun", None, "the loop missed its deadline", "none")

    started = [event for key, event in conditions.items() if key not in active]
    return started, frozenset(conditions)
