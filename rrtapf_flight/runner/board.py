"""The latest telemetry of every UAV, in arrays the 50 Hz loop copies with one lock.

The links' log callbacks (cflib's receive threads) write one row each as samples arrive and
also log every pose; the loop takes a consistent snapshot of all rows at the start of a tick,
instead of asking each link in turn.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from rrtapf_flight.runner.guarded_log import GuardedLog


@dataclass(frozen=True)
class Telemetry:
    """A snapshot: arrays per UAV in mission order (NaN / -1 where nothing arrived yet)."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    receive_s: np.ndarray
    """(N,) receive time of each latest pose on the link clock; NaN if none yet."""
    timestamp_ms: np.ndarray
    """(N,) firmware timestamp of each latest pose; -1 if none yet."""
    battery_v: np.ndarray
    positioning_ok: np.ndarray
    """(N,) bool: ``lighthouse.status`` is 2 (or the firmware does not report it)."""


class TelemetryBoard:
    def __init__(self, count: int) -> None:
        self._lock = threading.Lock()
        self._position = np.full((count, 3), np.nan)
        self._velocity = np.full((count, 3), np.nan)
        self._receive = np.full(count, np.nan)
        self._timestamp = np.full(count, -1, dtype=np.int64)
        self._battery = np.full(count, np.nan)
        self._positioning = np.ones(count, dtype=bool)

    def pose_listener(self, index: int, log: GuardedLog | None = None,
                      uav_id: str = "") -> Callable[[Any], None]:
        """A pose listener for link ``index`` (cheap: runs on cflib's receive thread)."""
        def on_pose(sample: Any) -> None:
            with self._lock:
                self._position[index] = sample.position_m
                self._velocity[index] = sample.velocity_mps
                self._receive[index] = sample.t_receive_s
                self._timestamp[index] = sample.timestamp_ms
            if log is not None:
                x, y, z = sample.position_m
                vx, vy, vz = sample.velocity_mps
                log.pose(int(sample.t_receive_s * 1e9), uav_id, x, y, z, vx, vy, vz, math.nan,
                         sample.timestamp_ms)
        return on_pose

    def status_listener(self, index: int, log: GuardedLog | None = None,
                        uav_id: str = "") -> Callable[[Any], None]:
        def on_status(sample: Any) -> None:
            with self._lock:
                self._battery[index] = sample.battery_v
                self._positioning[index] = sample.lighthouse_status in (None, 2)
            if log is not None:
                log.battery(int(sample.t_receive_s * 1e9), uav_id, sample.battery_v,
                            pm_state=sample.pm_state, low=sample.pm_state == 3)
        return on_status

    def snapshot(self) -> Telemetry:
        with self._lock:
            return Telemetry(self._position.copy(), self._velocity.copy(),
                             self._receive.copy(), self._timestamp.copy(), self._battery.copy(),
                             self._positioning.copy())
