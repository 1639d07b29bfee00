"""Link figures against the simulator: connect time, telemetry rate, pose age, reset, close.

    python -m rrtapf_flight.bench.link [--counts 1 3 10] [--repeats 5] [--window-s 3]

Prints medians and p95 (never asserted anywhere). Connect time is the parallel open of all links
(both TOCs, every parameter value, and the start of the pose and status blocks), with and without
a warm TOC cache. Pose age is sampled at 50 Hz on an absolute schedule, as the runner's loop
would: ``now - latest_pose().t_receive_s``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence

import numpy as np

from rrtapf_flight.link.swarm import SwarmLinks
from rrtapf_flight.sim import SimDroneSpec, SimServer


def _fmt(values: Sequence[float], scale: float = 1.0, unit: str = "") -> str:
    arr = np.asarray(values, dtype=float) * scale
    return (
        f"median {np.median(arr):7.2f}{unit}  p95 {np.percentile(arr, 95):7.2f}{unit}  "
        f"max {arr.max():7.2f}{unit}  (n={arr.size})"
    )


def _drones(count: int) -> list[SimDroneSpec]:
    return [
        SimDroneSpec(start_m=(0.3 + 0.3 * (i % 6), 0.3 + 0.3 * (i // 6), 0.4)) for i in range(count)
    ]


def bench_connect(count: int, repeats: int, cache_dir: str | None) -> list[float]:
    durations = []
    with SimServer(drones=_drones(count)) as sim:
        uavs = [(f"cf{i}", uri) for i, uri in enumerate(sim.uris)]
        if cache_dir is not None:  # warm the cache once
            SwarmLinks.open(uavs, timeout_s=10.0, toc_cache_dir=cache_dir).close()
        for _ in range(repeats):
            swarm = SwarmLinks.open(uavs, timeout_s=10.0, toc_cache_dir=cache_dir)
            durations.append(swarm.connect_duration_s or 0.0)
            swarm.close()
    return durations


def bench_stream(count: int, window_s: float) -> dict[str, list[float]]:
    with SimServer(drones=_drones(count)) as sim:
        uavs = [(f"cf{i}", uri) for i, uri in enumerate(sim.uris)]
        with SwarmLinks.open(uavs, timeout_s=10.0) as swarm:
            for link in swarm:
                link.wait_for_pose(2.0)
            counts0 = [link.stats().pose_samples for link in swarm]
            ages: list[float] = []
            period_s = 0.02
            t0 = time.monotonic()
            k = 0
            while True:
                due = t0 + k * period_s
                if due > t0 + window_s:
                    break
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                now = time.monotonic()
                for link in swarm:
                    pose = link.latest_pose()
                    if pose is not None:
                        ages.append(now - pose.t_receive_s)
                k += 1
            elapsed = time.monotonic() - t0
            rates = [
                (link.stats().pose_samples - c0) / elapsed
                for link, c0 in zip(swarm, counts0, strict=True)
            ]
            resets = [link.reset_estimator(10.0).duration_s for link in list(swarm)[:3]]
            closes = []
            for link in swarm:  # the with-block's close is then a no-op
                t = time.monotonic()
                link.close()
                closes.append(time.monotonic() - t)
    return {"rate_hz": rates, "age_s": ages, "reset_s": resets, "close_s": closes}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[1, 3, 10])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--window-s", type=float, default=3.0)
    args = parser.parse_args(argv)
    for count in args.counts:
        print(f"== {count} simulated drone(s), loopback UDP, cflib 0.1.34")
        cold = bench_connect(count, args.repeats, None)
        print(f"  connect, no TOC cache     {_fmt(cold, 1e3, ' ms')}")
        with tempfile.TemporaryDirectory() as cache:
            print(
                f"  connect, warm TOC cache   "
                f"{_fmt(bench_connect(count, args.repeats, cache), 1e3, ' ms')}"
            )
        stream = bench_stream(count, args.window_s)
        print(f"  pose rate per link        {_fmt(stream['rate_hz'], 1.0, ' Hz')}")
        print(
            f"  pose age at a 50 Hz tick  {_fmt(stream['age_s'], 1e3, ' ms')}  "
            f"p99 {np.percentile(np.asarray(stream['age_s']) * 1e3, 99):.2f} ms"
        )
        print(f"  estimator reset           {_fmt(stream['reset_s'], 1.0, ' s')}")
        print(f"  close one link            {_fmt(stream['close_s'], 1e3, ' ms')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
