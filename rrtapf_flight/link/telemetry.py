"""Telemetry of one link: the log blocks it runs, and the latest pose and status they deliver.

cflib calls :meth:`Telemetry.on_pose_data` / :meth:`Telemetry.on_status_data` on its receive
thread for every log packet. They build one frozen sample, store it under a lock (waking anyone
in :meth:`Telemetry.wait_for_pose`), then call the registered listeners, which must be cheap
(append to a bounded queue, say) and must never block or call back into the link.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable

from cflib.crazyflie import Crazyflie
from cflib.crazyflie.log import LogConfig

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link.listeners import Listeners
from rrtapf_flight.link.protocol import PoseListener, StatusListener
from rrtapf_flight.link.samples import (
    POSE_VARIABLES,
    STATUS_OPTIONAL,
    STATUS_REQUIRED,
    PoseSample,
    StatusSample,
)

logger = logging.getLogger(__name__)


def check_period_ms(period_ms: int, what: str) -> None:
    """Log periods are whole multiples of 10 ms, 10..2540 ms (one byte of 10 ms units)."""
    if not (10 <= period_ms <= 2540 and period_ms % 10 == 0):
        raise LinkError(f"{what} period {period_ms} ms: must be a multiple of 10 in 10..2540")


def start_log_block(
    cf: Crazyflie,
    config: LogConfig,
    on_data: Callable,
    timeout_s: float,
    who: str,
) -> None:
    """Add and start one log block; wait (bounded) until the drone confirms the start."""
    started = threading.Event()
    errors: list[str] = []

    def on_started(_conf: object, is_started: bool) -> None:
        if is_started:
            started.set()

    def on_error(_conf: object, message: str) -> None:
        errors.append(message)
        started.set()

    try:
        cf.log.add_config(config)
    except (KeyError, AttributeError) as err:
        raise LinkError(f"{who}: log block {config.name}: {err}") from err
    config.data_received_cb.add_callback(on_data)
    config.started_cb.add_callback(on_started)
    config.error_cb.add_callback(on_error)
    config.start()
    if not started.wait(timeout_s) or errors:
        why = errors[0] if errors else f"not started within {timeout_s:g} s"
        raise LinkError(f"{who}: log block {config.name}: {why}")


class Telemetry:
    """The latest pose and status of one UAV, fed by cflib's log callbacks."""

    def __init__(self, clock: Callable[[], float], who: str) -> None:
        self._clock = clock
        self._who = who
        self._lock = threading.Condition()
        self._pose: PoseSample | None = None
        self._status: StatusSample | None = None
        self.pose_count = 0
        self.status_count = 0
        self.started = False
        self._pose_listeners = Listeners(f"{who}: pose")
        self._status_listeners = Listeners(f"{who}: status")

    def reset(self) -> None:
        """Forget samples and counters (a new connection); listeners stay registered."""
        with self._lock:
            self._pose = None
            self._status = None
            self.pose_count = 0
            self.status_count = 0
            self.started = False

    # ---- the blocks

    def start(
        self,
        cf: Crazyflie,
        pose_period_ms: int,
        status_period_ms: int,
        timeout_s: float,
    ) -> None:
        """Start the pose block (:data:`POSE_VARIABLES`) and the status block (the required
        variables and whichever optional ones the drone's TOC lists)."""
        if self.started:
            raise LinkError(f"{self._who}: telemetry is already running")
        check_period_ms(pose_period_ms, "pose")
        check_period_ms(status_period_ms, "status")
        pose = LogConfig(name="rrtapf_pose", period_in_ms=pose_period_ms)
        for name in POSE_VARIABLES:
            pose.add_variable(name, "float")
        status = LogConfig(name="rrtapf_status", period_in_ms=status_period_ms)
        for name in STATUS_REQUIRED:
            status.add_variable(name)
        toc = cf.log.toc
        for name in STATUS_OPTIONAL:
            if toc is not None and toc.get_element_by_complete_name(name) is not None:
                status.add_variable(name)
        start_log_block(cf, pose, self.on_pose_data, timeout_s, self._who)
        start_log_block(cf, status, self.on_status_data, timeout_s, self._who)
        self.started = True

    # ---- callbacks (cflib's receive thread)

    def on_pose_data(self, timestamp_ms: int, data: dict, _conf: object) -> None:
        sample = PoseSample(
            t_receive_s=self._clock(),
            timestamp_ms=timestamp_ms,
            position_m=(data["stateEstimate.x"], data["stateEstimate.y"], data["stateEstimate.z"]),
            velocity_mps=(
                data["stateEstimate.vx"],
                data["stateEstimate.vy"],
                data["stateEstimate.vz"],
            ),
        )
        with self._lock:
            self._pose = sample
            self.pose_count += 1
            self._lock.notify_all()
        self._pose_listeners(sample)

    def on_status_data(self, timestamp_ms: int, data: dict, _conf: object) -> None:
        sample = StatusSample(
            t_receive_s=self._clock(),
            timestamp_ms=timestamp_ms,
            battery_v=data["pm.vbat"],
            pm_state=data["pm.state"],
            yaw_rad=math.radians(data["stateEstimate.yaw"]),
            supervisor_info=data.get("supervisor.info"),
            lighthouse_status=data.get("lighthouse.status"),
            lighthouse_bs_receive=data.get("lighthouse.bsReceive"),
            lighthouse_bs_active=data.get("lighthouse.bsActive"),
        )
        with self._lock:
            self._status = sample
            self.status_count += 1
            self._lock.notify_all()
        self._status_listeners(sample)

    @property
    def listener_errors(self) -> int:
        return self._pose_listeners.errors + self._status_listeners.errors

    # ---- listeners (:class:`Listeners`: safe to add while cflib's thread calls them)

    def add_pose_listener(self, listener: PoseListener) -> None:
        self._pose_listeners.add(listener)

    def remove_pose_listener(self, listener: PoseListener) -> None:
        self._pose_listeners.remove(listener)

    def add_status_listener(self, listener: StatusListener) -> None:
        self._status_listeners.add(listener)

    def remove_status_listener(self, listener: StatusListener) -> None:
        self._status_listeners.remove(listener)

    # ---- readers (any thread)

    def latest_pose(self) -> PoseSample | None:
        with self._lock:
            return self._pose

    def latest_status(self) -> StatusSample | None:
        with self._lock:
            return self._status

    def wait_for_pose(self, timeout_s: float, after_s: float | None = None) -> PoseSample:
        return self._wait("_pose", "pose", timeout_s, after_s)

    def wait_for_status(self, timeout_s: float, after_s: float | None = None) -> StatusSample:
        return self._wait("_status", "status", timeout_s, after_s)

    def _wait(self, attr: str, what: str, timeout_s: float, after_s: float | None):
        def ready() -> bool:
            sample = getattr(self, attr)
            return sample is not None and (after_s is None or sample.t_receive_s > after_s)

        with self._lock:
            if not self._lock.wait_for(ready, timeout=timeout_s):
                raise LinkError(
                    f"{self._who}: no {what} sample within {timeout_s:g} s "
                    "(telemetry not started, or the link is silent)"
                )
            return getattr(self, attr)
