"""Write cost of the flight log: median and p95 per record and per 50 Hz tick.

Run: ``python -m rrtapf_flight.flightlog.bench [--reps N] [--uavs N] [--json]``.
One tick of the runner with N UAVs writes, per UAV, two poses (100 Hz log blocks), a reference,
a setpoint and a ground-truth record, and once per tick the tick input, the forces and the loop
timing: ``5 N + 3`` records.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from rrtapf_flight.flightlog.writer import FlightLogWriter

TICK_NS = 20_000_000


def _stats_us(samples: list[float]) -> dict[str, float]:
    arr = np.asarray(samples) * 1e6
    return {"median_us": float(np.median(arr)), "p95_us": float(np.percentile(arr, 95))}


def _time_calls(call: Callable[[int], None], reps: int) -> list[float]:
    samples = []
    clock = time.perf_counter
    for i in range(reps):
        t0 = clock()
        call(i)
        samples.append(clock() - t0)
    return samples


def run(reps: int, uavs: int) -> dict[str, dict[str, float]]:
    """Time each record kind and a whole tick; returns {name: {median_us, p95_us}}."""
    rng = np.random.default_rng(0)
    ids = [f"cf{i}" for i in range(uavs)]
    pos = rng.uniform(0, 2, (uavs, 3))
    vel = rng.uniform(-0.3, 0.3, (uavs, 3))
    f2 = rng.normal(size=(uavs, 2))
    results: dict[str, dict[str, float]] = {}
    with (
        tempfile.TemporaryDirectory() as tmp,
        FlightLogWriter(Path(tmp) / "bench.mcap", run_info={"command": "bench"}) as log,
    ):
        x, y, z = (float(v) for v in pos[0])

        def pose(i: int) -> None:
            log.pose(i * TICK_NS, "cf0", x, y, z, 0.01, -0.02, 0.0, math.nan, i * 10)

        def reference(i: int) -> None:
            log.reference(i * TICK_NS, i, "cf0", (x, y, z), (0.1, 0.2, 0.0))

        def setpoint(i: int) -> None:
            log.setpoint(i * TICK_NS, "cf0", (x, y, z), 0.0, tick=i)

        def loop(i: int) -> None:
            log.loop(i * TICK_NS, i, 0.02, 0.0004, False, lateness_s=0.0001)

        def tick_input(i: int) -> None:
            log.tick_input(
                i * TICK_NS,
                i,
                ids,
                pos,
                vel,
                np.zeros(uavs),
                [i * TICK_NS] * uavs,
                [i * 10] * uavs,
                [True] * uavs,
            )

        def forces(i: int) -> None:
            log.forces(
                i * TICK_NS,
                i,
                ids,
                f2,
                f2,
                f2,
                f2,
                perturbation=f2,
                unperturbed_norm=f2[:, 0],
                equilibrium=[False] * uavs,
            )

        def whole_tick(i: int) -> None:
            t = (i + 1) * TICK_NS
            for k, uav in enumerate(ids):
                px, py, pz = pos[k].tolist()
                log.pose(t - 10_000_000, uav, px, py, pz, 0.01, -0.02, 0.0, math.nan, i * 20)
                log.pose(t, uav, px, py, pz, 0.01, -0.02, 0.0, math.nan, i * 20 + 10)
                log.reference(t, i, uav, (px, py, pz), (0.1, 0.2, 0.0))
                log.setpoint(t, uav, (px, py, pz), 0.0, tick=i)
                log.truth(t, uav, (px, py, pz), (0.1, 0.2, 0.0), False)
            tick_input(i)
            forces(i)
            loop(i)

        kinds: dict[str, Callable[[int], None]] = {
            "pose": pose,
            "reference": reference,
            "setpoint": setpoint,
            "loop": loop,
            f"tick_input ({uavs} UAVs)": tick_input,
            f"forces ({uavs} UAVs)": forces,
        }
        for name, call in kinds.items():
            _time_calls(call, min(reps, 1000))  # warm up
            results[name] = _stats_us(_time_calls(call, reps))
        tick_reps = max(reps // (5 * uavs + 3), 200)
        results[f"whole tick ({uavs} UAVs, {5 * uavs + 3} records)"] = _stats_us(
            _time_calls(whole_tick, tick_reps)
        )
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=20000, help="calls per record kind")
    parser.add_argument("--uavs", type=int, default=10)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    args = parser.parse_args(argv)
    results = run(args.reps, args.uavs)
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print(f"{'record':<40} {'median us':>10} {'p95 us':>10}")
    for name, s in results.items():
        print(f"{name:<40} {s['median_us']:>10.2f} {s['p95_us']:>10.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
