"""Helpers shared by the simulator tests (log recording, polling, setpoint streaming)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from cflib.crazyflie.log import LogConfig
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie


class Recorder:
    """Collects (timestamp_ms, data) of one log block from cflib's callback."""

    def __init__(self) -> None:
        self.samples: list[tuple[int, dict[str, float]]] = []
        self._lock = threading.Lock()

    def __call__(self, timestamp: int, data: dict[str, float], _conf: Any) -> None:
        with self._lock:
            self.samples.append((timestamp, dict(data)))

    def snapshot(self) -> list[tuple[int, dict[str, float]]]:
        with self._lock:
            return list(self.samples)

    def latest(self) -> dict[str, float]:
        with self._lock:
            return dict(self.samples[-1][1]) if self.samples else {}


def start_log(
    scf: SyncCrazyflie, names: list[str], period_ms: int = 10, types: dict[str, str] | None = None
) -> Recorder:
    conf = LogConfig(name=f"block{period_ms}-{len(names)}", period_in_ms=period_ms)
    for name in names:
        conf.add_variable(name, (types or {}).get(name))
    rec = Recorder()
    scf.cf.log.add_config(conf)
    conf.data_received_cb.add_callback(rec)
    conf.start()
    return rec


def wait_until(predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.02) -> bool:
    """Poll ``predicate`` until it holds or ``timeout_s`` passes; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return predicate()


def stream_position(
    scf: SyncCrazyflie, xyz: tuple[float, float, float], duration_s: float, rate_hz: float = 50.0
) -> None:
    """Stream one position setpoint at ``rate_hz`` for ``duration_s`` (absolute schedule)."""
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < duration_s:
        scf.cf.commander.send_position_setpoint(xyz[0], xyz[1], xyz[2], 0.0)
        k += 1
        time.sleep(max(0.0, t0 + k / rate_hz - time.monotonic()))


def close_all(links: list[SyncCrazyflie]) -> None:
    """Close links in parallel (cflib's close_link waits up to 1 s for its packet thread)."""
    threads = [threading.Thread(target=scf.close_link) for scf in links]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=5)
