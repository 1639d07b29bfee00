"""Benchmark of the simulator driven by real cflib clients: per drone a 100 Hz pose log block
and a 50 Hz position-setpoint stream, as a flight does.

Reports, per drone count: log rate sent by the simulator and received by cflib (median over
drones, and the worst drone), inter-arrival time of log packets at the client (median, p95),
setpoint rate received by the simulator, physics rate, and CPU use of the simulator thread
(``time.pthread_getcpuclockid``; 100 % = one core).

    python -m rrtapf_flight.bench.sim [--duration 10] [--counts 3 10]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import threading
import time
from typing import Any

LOG_PERIOD_MS = 10
SETPOINT_RATE_HZ = 50.0
WARMUP_S = 1.5
POSE_VARS = (
    "stateEstimate.x",
    "stateEstimate.y",
    "stateEstimate.z",
    "stateEstimate.vx",
    "stateEstimate.vy",
    "stateEstimate.vz",
)


def _p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))] if ordered else float("nan")


class _Arrivals:
    def __init__(self) -> None:
        self.times: list[float] = []
        self.lock = threading.Lock()

    def __call__(self, _ts: int, _data: dict[str, float], _conf: Any) -> None:
        now = time.perf_counter()
        with self.lock:
            self.times.append(now)

    def between(self, t0: float, t1: float) -> list[float]:
        with self.lock:
            return [t for t in self.times if t0 <= t < t1]


def _parallel(fns: list[Any]) -> None:
    threads = [threading.Thread(target=fn) for fn in fns]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)


def run_one(
    count: int, duration_s: float, physics_rate_hz: float | None = None
) -> dict[str, float]:
    """Fly ``count`` simulated drones at hover for ``duration_s`` (after a warm-up), the
    simulator stepping its physics at ``physics_rate_hz`` (None: its default)."""
    import cflib.crtp
    from cflib.crazyflie import Crazyflie
    from cflib.crazyflie.log import LogConfig
    from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

    from rrtapf_flight.sim import SimDroneSpec, SimServer

    cflib.crtp.init_drivers()
    starts = [(0.5 * (i % 5), 0.5 * (i // 5), 0.0) for i in range(count)]
    rate = {} if physics_rate_hz is None else {"physics_rate_hz": physics_rate_hz}
    server = SimServer([SimDroneSpec(start_m=s) for s in starts], **rate).start()
    cache = tempfile.mkdtemp(prefix="rrtapf-bench-toc-")  # without one cflib warns per link
    links = [SyncCrazyflie(uri, cf=Crazyflie(rw_cache=cache)) for uri in server.uris]
    arrivals = [_Arrivals() for _ in links]
    stop = threading.Event()
    try:
        _parallel([lambda s=scf: (s.open_link(), s.wait_for_params()) for scf in links])
        for scf, arr in zip(links, arrivals, strict=True):
            conf = LogConfig(name="pose", period_in_ms=LOG_PERIOD_MS)
            for name in POSE_VARS:
                conf.add_variable(name, "float")
            scf.cf.log.add_config(conf)
            conf.data_received_cb.add_callback(arr)
            conf.start()
            scf.cf.high_level_commander.takeoff(0.5, 1.0)

        def stream() -> None:
            t0, k = time.perf_counter(), 0
            while not stop.is_set():
                for (x, y, _z), scf in zip(starts, links, strict=True):
                    scf.cf.commander.send_position_setpoint(x, y, 0.5, 0.0)
                k += 1
                time.sleep(max(0.0, t0 + k / SETPOINT_RATE_HZ - time.perf_counter()))

        time.sleep(1.0)
        streamer = threading.Thread(target=stream, daemon=True)
        streamer.start()
        time.sleep(WARMUP_S)
        s0, cpu0, steps0, w0 = (
            server.stats(),
            server.cpu_time_s(),
            server.physics_steps,
            time.perf_counter(),
        )
        time.sleep(duration_s)
        s1, cpu1, steps1, w1 = (
            server.stats(),
            server.cpu_time_s(),
            server.physics_steps,
            time.perf_counter(),
        )
        stop.set()
        streamer.join(timeout=2)
        wall = w1 - w0
        sent = [
            (b["log_packets_sent"] - a["log_packets_sent"]) / wall
            for a, b in zip(s0, s1, strict=True)
        ]
        setpoints = [
            (b["setpoints_received"] - a["setpoints_received"]) / wall
            for a, b in zip(s0, s1, strict=True)
        ]
        received, gaps = [], []
        for arr in arrivals:
            times = arr.between(w0, w1)
            received.append(len(times) / wall)
            gaps.extend(1000.0 * (b - a) for a, b in zip(times, times[1:], strict=False))
        for scf in links:
            scf.cf.high_level_commander.land(0.0, 1.0)
        return {
            "drones": count,
            "duration_s": round(wall, 2),
            "log_rate_requested_hz": 1000.0 / LOG_PERIOD_MS,
            "log_rate_sent_hz_median": statistics.median(sent),
            "log_rate_sent_hz_min": min(sent),
            "log_rate_received_hz_median": statistics.median(received),
            "log_rate_received_hz_min": min(received),
            "log_gap_ms_median": statistics.median(gaps) if gaps else float("nan"),
            "log_gap_ms_p95": _p95(gaps),
            "setpoint_rate_received_hz_median": statistics.median(setpoints),
            "physics_rate_hz": (steps1 - steps0) / wall,
            "sim_cpu_percent": 100.0 * (cpu1 - cpu0) / wall,
        }
    finally:
        stop.set()
        _parallel([scf.close_link for scf in links])
        server.stop()
        shutil.rmtree(cache, ignore_errors=True)


def run(
    drone_counts: tuple[int, ...] = (3, 10),
    duration_s: float = 10.0,
    physics_rates_hz: tuple[float | None, ...] = (None,),
) -> list[dict[str, float]]:
    """One run per drone count and physics rate, the rates interleaved within each count."""
    return [run_one(n, duration_s, hz) for n in drone_counts for hz in physics_rates_hz]


COLUMNS = (
    ("drones", "drones", "{:d}"),
    ("log sent Hz (med/min)", ("log_rate_sent_hz_median", "log_rate_sent_hz_min"), "{:.1f}/{:.1f}"),
    (
        "log recv Hz (med/min)",
        ("log_rate_received_hz_median", "log_rate_received_hz_min"),
        "{:.1f}/{:.1f}",
    ),
    ("gap ms (med/p95)", ("log_gap_ms_median", "log_gap_ms_p95"), "{:.1f}/{:.1f}"),
    ("setpoints Hz", "setpoint_rate_received_hz_median", "{:.1f}"),
    ("physics Hz", "physics_rate_hz", "{:.1f}"),
    ("sim CPU %", "sim_cpu_percent", "{:.1f}"),
)


def format_table(rows: list[dict[str, float]]) -> str:
    header = " | ".join(title for title, _, _ in COLUMNS)
    lines = [header, "-" * len(header)]
    for row in rows:
        cells = []
        for title, keys, fmt in COLUMNS:
            values = [row[k] for k in keys] if isinstance(keys, tuple) else [row[keys]]
            cells.append(fmt.format(*values).rjust(len(title)))
        lines.append(" | ".join(cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--counts", type=int, nargs="+", default=[3, 10])
    parser.add_argument(
        "--physics-rate-hz",
        type=float,
        nargs="+",
        default=[None],
        help="simulator physics rate(s) to compare (default: the simulator's own)",
    )
    args = parser.parse_args(argv)
    rates = tuple(args.physics_rate_hz)
    print(format_table(run(tuple(args.counts), args.duration, rates)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
