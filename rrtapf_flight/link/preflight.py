"""Preflight checks of one UAV, each bounded by its own timeout, each with a one-line verdict.

Run after :meth:`CrazyflieLink.start_telemetry` and before anything takes off. The checks, in
order (every sample used is one received after the preflight started, never an old one):

``battery``
    ``pm.vbat`` >= ``min_battery_v`` (idle, on the ground), and ``pm.state`` not "low power" or
    "shutdown".
``supervisor``
    ``supervisor.info`` says neither locked (an emergency stop or watchdog shutdown needs a
    reboot), crashed nor tumbled. Passes with a note when the firmware has no such variable.
``lighthouse``
    ``lighthouse.status`` >= ``min_lighthouse_status`` (2: used by the estimator; 1: base stations
    received). ``require_lighthouse=False`` skips it, for other positioning systems.
``estimator``
    ``kalman.resetEstimation`` and the bounded variance wait
    (:meth:`CrazyflieLink.reset_estimator`).
    Not run when the Lighthouse check failed: without base stations it cannot converge.
``zone``
    The pose after the reset lies in the flight zone (x, y; z between the floor tolerance below
    ``z_min`` and ``z_max``).
``start``
    Horizontal distance of that pose to the mission's start point <= ``start_tolerance_m``. Only
    x, y are compared: the drone stands on the floor below its start point, whose z is the
    altitude it will fly at.
``controller``
    ``stabilizer.controller`` set to ``onboard_controller`` and echoed (skipped when None). The
    feed-forward of full-state setpoints is used by the Mellinger controller (2), not by the
    PID controller (1), which tracks the position alone.
``arming``
    Where ``supervisor.info`` says the drone is not armed (builds that require arming: Bolt,
    brushless), an arming request is sent and its answer logged; then a fresh status must show
    the drone armed. An auto-arming Crazyflie passes at once.

Any failure means: do not take off. :func:`require_ok` turns the first failure into
:class:`PreflightError` naming the UAV and the reason.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rrtapf_flight.errors import PreflightError, RrtapfError
from rrtapf_flight.link.protocol import Link
from rrtapf_flight.link.samples import LIGHTHOUSE_STATUS_NAMES, PM_STATE_NAMES
from rrtapf_flight.mission.model import Box

CHECKS = (
    "battery",
    "supervisor",
    "lighthouse",
    "estimator",
    "zone",
    "start",
    "controller",
    "arming",
)
SUPERVISOR_CAN_ARM = 0x0001
SUPERVISOR_ARMED = 0x0002


@dataclass(frozen=True)
class PreflightParams:
    min_battery_v: float = 3.7
    """Idle voltage below which a Crazyflie 2.x battery has too little left for a flight."""
    status_timeout_s: float = 2.0
    """How long to wait for a fresh status sample (battery, supervisor, Lighthouse)."""
    require_lighthouse: bool = True
    min_lighthouse_status: int = 2
    """2: Lighthouse data used by the estimator; 1: base stations at least received."""
    estimator_timeout_s: float = 10.0
    estimator_period_ms: int = 100
    """Variance sampling period (cflib's reset_estimator uses 500 ms)."""
    estimator_window: int = 10
    estimator_threshold: float = 0.001
    pose_timeout_s: float = 1.0
    start_tolerance_m: float = 0.15
    floor_tolerance_m: float = 0.10
    """A drone on the floor may read slightly below the zone's ``z_min``."""
    onboard_controller: int | None = None
    """``stabilizer.controller`` to set (1 PID, 2 Mellinger); None leaves it as it is."""
    arm: bool = True
    """Send an arming request where the drone reports it is not armed."""


@dataclass(frozen=True)
class PreflightResult:
    uav_id: str
    check: str
    """One of :data:`CHECKS`."""
    ok: bool
    value: float | int | tuple[float, ...] | None
    """What was measured (V, status code, seconds, position m, distance m), None if nothing."""
    message: str


def result_collector(name: str) -> tuple[list[PreflightResult], Any]:
    """A list of results for ``name`` and ``add(check, ok, value, message)`` appending one."""
    results: list[PreflightResult] = []

    def add(check: str, ok: bool, value: object, message: str) -> PreflightResult:
        result = PreflightResult(name, check, ok, value, message)  # type: ignore[arg-type]
        results.append(result)
        return result

    return results, add


def run_preflight(
    link: Link,
    *,
    expected_start_m: Sequence[float],
    zone: Box,
    params: PreflightParams | None = None,
) -> list[PreflightResult]:
    """All checks for one UAV; never raises for a failed check (see :func:`require_ok`)."""
    params = params or PreflightParams()
    results, add = result_collector(link.uav_id)
    began_s = link.now()
    try:
        status = link.wait_for_status(params.status_timeout_s, after_s=began_s)
    except RrtapfError as err:
        for check in ("battery", "supervisor", "lighthouse"):
            add(check, False, None, f"no status from the drone: {err}")
        status = None
    if status is not None:
        _check_battery(add, status.battery_v, status.pm_state, params)
        _check_supervisor(add, status.supervisor_info)
        lighthouse = check_lighthouse(add, status.lighthouse_status, params)
    else:
        lighthouse = None

    _check_position(link, add, lighthouse, expected_start_m, zone, params)
    if status is None:
        add("controller", False, None, "not run: the drone sends no status")
        add("arming", False, None, "not run: the drone sends no status")
    else:
        _check_controller(link, add, params)
        _check_arming(link, add, params)
    return results


def _check_position(
    link: Link,
    add,
    lighthouse: PreflightResult | None,
    expected_start_m: Sequence[float],
    zone: Box,
    params: PreflightParams,
) -> None:
    """``estimator``, then ``zone`` and ``start`` on a pose received after the reset."""
    if lighthouse is None or not lighthouse.ok:
        add("estimator", False, None, "not run: needs a working Lighthouse fix first")
        add("zone", False, None, "not run: needs a converged estimator")
        add("start", False, None, "not run: needs a converged estimator")
        return
    try:
        reset = link.reset_estimator(
            params.estimator_timeout_s,
            period_ms=params.estimator_period_ms,
            window=params.estimator_window,
            threshold=params.estimator_threshold,
        )
    except RrtapfError as err:
        add("estimator", False, None, str(err))
        add("zone", False, None, "not run: needs a converged estimator")
        add("start", False, None, "not run: needs a converged estimator")
        return
    add(
        "estimator",
        True,
        reset.duration_s,
        f"converged {reset.duration_s:.1f} s after the reset ({reset.samples} samples)",
    )
    try:
        pose = link.wait_for_pose(params.pose_timeout_s, after_s=link.now())
    except RrtapfError as err:
        add("zone", False, None, str(err))
        add("start", False, None, str(err))
        return
    _check_zone_and_start(add, pose.position_m, expected_start_m, zone, params)


def _check_controller(link: Link, add, params: PreflightParams) -> None:
    wanted = params.onboard_controller
    if wanted is None:
        add("controller", True, None, "stabilizer.controller left as it is")
        return
    try:
        link.set_param("stabilizer.controller", wanted)
    except RrtapfError as err:
        add("controller", False, wanted, f"cannot set stabilizer.controller = {wanted}: {err}")
        return
    add(
        "controller",
        True,
        wanted,
        f"stabilizer.controller = {wanted} ({CONTROLLER_NAMES.get(wanted, 'other')})",
    )


CONTROLLER_NAMES = {0: "auto", 1: "PID", 2: "Mellinger", 3: "INDI", 4: "Brescianini", 5: "Lee"}


def _check_arming(link: Link, add, params: PreflightParams) -> None:
    try:
        status = link.wait_for_status(params.status_timeout_s, after_s=link.now())
    except RrtapfError as err:
        add("arming", False, None, f"no status from the drone: {err}")
        return
    info = status.supervisor_info
    if info is None:
        add("arming", True, None, "no supervisor.info (old firmware); not checked")
        return
    if info & SUPERVISOR_ARMED:
        add("arming", True, info, f"armed (supervisor 0x{info:04X})")
        return
    if not params.arm or not info & SUPERVISOR_CAN_ARM:
        why = "arming not requested" if not params.arm else "the supervisor cannot arm it"
        add("arming", False, info, f"not armed (supervisor 0x{info:04X}): {why}")
        return
    try:
        success, armed = link.arm(params.status_timeout_s)
        after = link.wait_for_status(params.status_timeout_s, after_s=link.now())
    except RrtapfError as err:
        add("arming", False, info, f"arming request failed: {err}")
        return
    now_armed = bool((after.supervisor_info or 0) & SUPERVISOR_ARMED)
    answer = f"arming request answered success={success}, armed={armed}"
    if now_armed:
        add(
            "arming",
            True,
            after.supervisor_info,
            f"{answer}; supervisor 0x{after.supervisor_info:04X}",
        )
    else:
        add(
            "arming",
            False,
            after.supervisor_info,
            f"{answer}, but the supervisor reports 0x{after.supervisor_info or 0:04X}: not armed",
        )


def _check_battery(add, battery_v: float, pm_state: int, params: PreflightParams) -> None:
    state = PM_STATE_NAMES.get(pm_state, f"state {pm_state}")
    if pm_state in (3, 4):
        add("battery", False, battery_v, f"battery {battery_v:.2f} V reports {state}")
    elif battery_v < params.min_battery_v:
        add(
            "battery",
            False,
            battery_v,
            f"battery {battery_v:.2f} V is below {params.min_battery_v:.2f} V: charge or swap it",
        )
    else:
        add("battery", True, battery_v, f"battery {battery_v:.2f} V ({state})")


def _check_supervisor(add, info: int | None) -> None:
    if info is None:
        add(
            "supervisor",
            True,
            None,
            "no supervisor.info in the log TOC (old firmware); not checked",
        )
        return
    bad = [
        name
        for bit, name in ((0x0040, "locked (reboot it)"), (0x0080, "crashed"), (0x0020, "tumbled"))
        if info & bit
    ]
    if bad:
        add("supervisor", False, info, f"supervisor 0x{info:04X}: {', '.join(bad)}")
    else:
        add("supervisor", True, info, f"supervisor 0x{info:04X}: ready")


def check_lighthouse(add, status: int | None, params: PreflightParams):
    if not params.require_lighthouse:
        return add("lighthouse", True, status, "not required by the preflight parameters")
    if status is None:
        return add(
            "lighthouse",
            False,
            None,
            "no lighthouse.status in the log TOC (no Lighthouse deck?); set "
            "require_lighthouse false for another positioning system",
        )
    name = LIGHTHOUSE_STATUS_NAMES.get(status, "unknown")
    if status < params.min_lighthouse_status:
        return add(
            "lighthouse",
            False,
            status,
            f"Lighthouse status {status} ({name}); needs >= {params.min_lighthouse_status}",
        )
    return add("lighthouse", True, status, f"Lighthouse status {status} ({name})")


def _check_zone_and_start(
    add,
    position_m: tuple[float, float, float],
    expected_start_m: Sequence[float],
    zone: Box,
    params: PreflightParams,
) -> None:
    x, y, z = position_m
    where = f"({x:.3f}, {y:.3f}, {z:.3f}) m"
    z_ok = zone.z_min_m - params.floor_tolerance_m <= z <= zone.z_max_m
    if zone.contains_xy(x, y) and z_ok:
        add("zone", True, position_m, f"pose {where} is inside the flight zone")
    else:
        add(
            "zone",
            False,
            position_m,
            f"pose {where} is outside the flight zone x {zone.x_min_m:g}..{zone.x_max_m:g}, "
            f"y {zone.y_min_m:g}..{zone.y_max_m:g}, z {zone.z_min_m:g}..{zone.z_max_m:g} m",
        )
    sx, sy = float(expected_start_m[0]), float(expected_start_m[1])
    distance_m = math.hypot(x - sx, y - sy)
    if distance_m <= params.start_tolerance_m:
        add(
            "start",
            True,
            distance_m,
            f"{distance_m:.3f} m from the start point ({sx:.3f}, {sy:.3f})",
        )
    else:
        add(
            "start",
            False,
            distance_m,
            f"pose {where} is {distance_m:.2f} m from the start point ({sx:.3f}, {sy:.3f}) m; "
            f"tolerance {params.start_tolerance_m:.2f} m: is this the right drone, or "
            "did the Lighthouse frame move?",
        )


def require_ok(results: Sequence[PreflightResult]) -> None:
    """Raise :class:`PreflightError` for the first failed check (UAV and reason)."""
    for result in results:
        if not result.ok:
            raise PreflightError(result.uav_id, f"{result.check}: {result.message}")
