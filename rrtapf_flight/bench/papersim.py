"""Benchmark of whole paper-sim runs (low and high density).

``python -m rrtapf_flight.bench.papersim [--seeds K] [--json]`` runs K seeds of each scenario
serially and prints, per scenario, the median and p95 of the wall time of one run and of the
compute time per step (follower + APF), with the epochs used.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from rrtapf_flight.papersim.scenario import load_scenario
from rrtapf_flight.papersim.sim import run_seed


def run(seeds: int = 3, scenarios: tuple[str, ...] = ("low", "high")) -> list[dict]:
    rows = []
    for scenario in scenarios:
        mission = load_scenario(scenario)
        walls, epochs, steps = [], [], []
        for seed in range(seeds):
            t0 = time.perf_counter()
            result = run_seed(mission, seed)
            walls.append(time.perf_counter() - t0)
            epochs.append(result.epochs)
            steps.append(result.step_time_s)
        step = np.concatenate(steps) * 1e6
        rows.append(
            {
                "scenario": scenario,
                "seeds": seeds,
                "run_median_s": float(np.median(walls)),
                "run_p95_s": float(np.percentile(walls, 95)),
                "epochs_median": float(np.median(epochs)),
                "step_median_us": float(np.median(step)),
                "step_p95_us": float(np.percentile(step, 95)),
            }
        )
    return rows


def format_rows(rows: list[dict]) -> str:
    lines = [
        f"{'scenario':<8} {'seeds':>5} {'run med s':>10} {'p95 s':>7} {'epochs':>7} "
        f"{'step med us':>12} {'p95 us':>8}"
    ]
    for r in rows:
        lines.append(
            f"{r['scenario']:<8} {r['seeds']:>5} {r['run_median_s']:>10.2f} "
            f"{r['run_p95_s']:>7.2f} {r['epochs_median']:>7.0f} "
            f"{r['step_median_us']:>12.1f} {r['step_p95_us']:>8.1f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rrtapf_flight.bench.papersim")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = run(args.seeds)
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(format_rows(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
