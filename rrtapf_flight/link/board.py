"""The latest telemetry of every UAV, in one array the 50 Hz loop copies with one lock.

Links' log callbacks write one row each as samples arrive; the loop takes a consistent snapshot
of all rows at the start of a tick instead of asking each link in turn. The rows may live in
this process (:class:`LockedRows`) or in memory shared with the link workers
(:mod:`rrtapf_flight.link.shared`: the workers write, the loop reads without waiting).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
RECEIVE_S = 6
TIMESTAMP_MS = 7
BATTERY_V = 8
POSITIONING_OK = 9
ROW = 10
"""Columns of one UAV's row (float64)."""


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


def empty_rows(count: int, out: np.ndarray | None = None) -> np.ndarray:
    """(count, ROW) rows of UAVs that reported nothing yet (into ``out`` when given)."""
    rows = np.empty((count, ROW)) if out is None else out
    rows[:] = np.nan
    rows[:, TIMESTAMP_MS] = -1.0
    rows[:, POSITIONING_OK] = 1.0
    return rows


class LockedRows:
    """Rows in this process, behind a thread lock (the store of an in-process board)."""

    def __init__(self, count: int) -> None:
        self.data = empty_rows(count)
        self._lock = threading.Lock()

    def write(self, index: int, items: Any) -> None:
        with self._lock:
            row = self.data[index]
            for key, value in items:
                row[key] = value

    def read(self) -> np.ndarray:
        with self._lock:
            return self.data.copy()


class TelemetryBoard:
    """Rows of the latest pose and status per UAV. ``rows``: a store shared with the link
    workers (:class:`~rrtapf_flight.link.shared.SeqRows`); default :class:`LockedRows`."""

    def __init__(self, count: int, rows: Any = None) -> None:
        self._rows = LockedRows(count) if rows is None else rows

    def pose_listener(self, index: int) -> Callable[[Any], None]:
        """A pose listener for UAV ``index`` (cheap: it runs on cflib's receive thread)."""
        write = self._rows.write

        def on_pose(sample: Any) -> None:
            write(
                index,
                (
                    (POSITION, sample.position_m),
                    (VELOCITY, sample.velocity_mps),
                    (RECEIVE_S, sample.t_receive_s),
                    (TIMESTAMP_MS, sample.timestamp_ms),
                ),
            )

        return on_pose

    def status_listener(self, index: int) -> Callable[[Any], None]:
        write = self._rows.write

        def on_status(sample: Any) -> None:
            write(
                index,
                (
                    (BATTERY_V, sample.battery_v),
                    (POSITIONING_OK, sample.lighthouse_status in (None, 2)),
                ),
            )

        return on_status

    def snapshot(self) -> Telemetry:
        rows = self._rows.read()
        return Telemetry(
            rows[:, POSITION],
            rows[:, VELOCITY],
            rows[:, RECEIVE_S],
            rows[:, TIMESTAMP_MS].astype(np.int64),
            rows[:, BATTERY_V],
            rows[:, POSITIONING_OK] != 0.0,
        )
