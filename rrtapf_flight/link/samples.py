"""What a link reports: pose and status samples, link statistics, estimator-reset outcome.

All value objects are frozen; times ``t_*_s`` are on the link's clock (``time.monotonic`` unless
another clock was injected), ``timestamp_ms`` is the firmware's log timestamp (milliseconds since
boot, 24 bits on the wire, so it wraps after about 4.66 hours).
"""

from __future__ import annotations

from dataclasses import dataclass

POSE_VARIABLES = (
    "stateEstimate.x",
    "stateEstimate.y",
    "stateEstimate.z",
    "stateEstimate.vx",
    "stateEstimate.vy",
    "stateEstimate.vz",
)
"""The pose log block: six floats, 24 of the 26 bytes a log packet carries (world frame, m, m/s).
The full-precision floats are used rather than ``stateEstimateZ`` (int16 mm) because they fit in
one block anyway and need no scaling."""

STATUS_REQUIRED = ("pm.vbat", "pm.state", "stateEstimate.yaw")
"""Status variables every Crazyflie firmware has (float V, int8, float deg)."""

STATUS_OPTIONAL = (
    "supervisor.info",
    "lighthouse.status",
    "lighthouse.bsReceive",
    "lighthouse.bsActive",
)
"""Status variables only some builds have (no Lighthouse deck, old firmware): logged when the
drone's log TOC lists them, reported as None otherwise. 2+1+2+2 bytes."""

# supervisor.info bits (firmware supervisor.c; crtp-firmware-side.md section 6.2)
SUPERVISOR_CAN_FLY = 0x0008
SUPERVISOR_IS_FLYING = 0x0010
SUPERVISOR_IS_TUMBLED = 0x0020
SUPERVISOR_IS_LOCKED = 0x0040
SUPERVISOR_IS_CRASHED = 0x0080

LIGHTHOUSE_STATUS_NAMES = {
    0: "no base station received",
    1: "base stations received, geometry or calibration missing",
    2: "Lighthouse data sent to the estimator",
}

PM_STATE_NAMES = {0: "battery", 1: "charging", 2: "charged", 3: "low power", 4: "shutdown"}


@dataclass(frozen=True, slots=True)
class PoseSample:
    """One state estimate as it arrived from the drone."""

    t_receive_s: float
    """When cflib's receive thread delivered it (link clock)."""
    timestamp_ms: int
    """Firmware time of the sample (ms since boot, wraps at 2**24)."""
    position_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class StatusSample:
    """The slower status block: battery, estimator health, supervisor state."""

    t_receive_s: float
    timestamp_ms: int
    battery_v: float
    pm_state: int
    """0 battery, 1 charging, 2 charged, 3 low power, 4 shutdown (:data:`PM_STATE_NAMES`)."""
    yaw_rad: float
    """``stateEstimate.yaw`` converted from the firmware's degrees."""
    supervisor_info: int | None
    lighthouse_status: int | None
    """0 nothing received, 1 received but not usable, 2 used by the estimator."""
    lighthouse_bs_receive: int | None
    """Bit n: base station n is received."""
    lighthouse_bs_active: int | None
    """Bit n: base station n is used by the estimator."""

    def _bit(self, mask: int) -> bool | None:
        return None if self.supervisor_info is None else bool(self.supervisor_info & mask)

    @property
    def can_fly(self) -> bool | None:
        return self._bit(SUPERVISOR_CAN_FLY)

    @property
    def is_flying(self) -> bool | None:
        return self._bit(SUPERVISOR_IS_FLYING)

    @property
    def is_crashed(self) -> bool | None:
        return self._bit(SUPERVISOR_IS_CRASHED)

    @property
    def is_locked(self) -> bool | None:
        return self._bit(SUPERVISOR_IS_LOCKED)

    @property
    def is_tumbled(self) -> bool | None:
        return self._bit(SUPERVISOR_IS_TUMBLED)


@dataclass(frozen=True, slots=True)
class LinkStats:
    """Cheap counters of one link; None where the transport does not report a figure."""

    packets_received: int
    pose_samples: int
    status_samples: int
    last_packet_age_s: float | None
    """Time since the last packet of any kind (None before the first)."""
    latency_p95_ms: float | None
    """cflib's ping round trip, p95 over the last 100 pings (every 100 ms)."""
    link_quality_pct: float | None
    """Crazyradio ACK rate (radio links only)."""
    listener_errors: int
    """Exceptions raised by listeners (the first telemetry one is logged with its traceback)."""
    losses: int
    """How often the link was declared lost since it was opened."""


@dataclass(frozen=True, slots=True)
class EstimatorReset:
    """Outcome of :meth:`CrazyflieLink.reset_estimator`."""

    duration_s: float
    """From the reset write to convergence."""
    samples: int
    """Variance samples received before convergence."""
    variance: tuple[float, float, float]
    """Last ``kalman.varPX/PY/PZ``."""
