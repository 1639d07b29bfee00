"""Where UAVs repel each other from in flight (issue 10, item 5): references, measured poses or
their midpoint (``apf.robot_repulsion_from``), under a push that shoves one UAV towards its
nearest neighbour.

Each run is ``rrtapf fly MISSION --sim --seed S --sim-fault I:push=V@T`` with the mission's
``apf.robot_repulsion_from`` set per variant. Per variant: the runs that completed, those with
a collision (ground truth), and the smallest ground-truth 3-D distance between two airborne
UAVs (median and worst over the runs).

    python -m rrtapf_flight.bench.repulsion [--mission missions/table3.yaml] [--seeds 6]
        [--jobs 2] [--push 0:push=1.5@3]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from rrtapf_flight.bench.dynamic import fly_seed
from rrtapf_flight.mission import load_mission

SOURCES = ("reference", "measured", "blend")


def study(mission_path: str, seeds: int, jobs: int, push: str) -> dict[str, Any]:
    load_mission(mission_path)
    out: dict[str, Any] = {"mission": mission_path, "seeds": seeds, "push": push, "runs": {}}
    with tempfile.TemporaryDirectory(prefix="rrtapf-repulsion-") as tmp:
        for source in SOURCES:
            folder = Path(tmp) / source
            folder.mkdir()
            document = yaml.safe_load(Path(mission_path).read_text(encoding="utf-8"))
            document["apf"] = {**(document.get("apf") or {}), "robot_repulsion_from": source}
            file = folder / Path(mission_path).name
            file.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
            with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
                out["runs"][source] = list(
                    pool.map(
                        lambda s, f=str(file), d=folder: fly_seed(f, s, d, ("--sim-fault", push)),
                        range(seeds),
                    )
                )
    return out


def table(result: dict[str, Any]) -> str:
    lines = [
        f"{result['mission']}, {result['seeds']} seeds per variant, fault {result['push']}",
        "| repulsion from | completed | runs with a collision (ground truth) | min UAV "
        "separation, median / worst (m, 3-D, ground truth) |",
        "| --- | --- | --- | --- |",
    ]
    for source, runs in result["runs"].items():
        sep = np.array([r.get("min_separation_truth_m", np.nan) for r in runs], dtype=float)
        sep = sep[np.isfinite(sep)]
        shown = f"{np.median(sep):.3f} / {sep.min():.3f}" if len(sep) else "-"
        lines.append(
            f"| {source} | {sum(bool(r.get('success')) for r in runs)} / {len(runs)} "
            f"| {sum(bool(r.get('crashed')) for r in runs)} | {shown} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rrtapf_flight.bench.repulsion", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--mission", default="missions/table3.yaml")
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--push", default="0:push=1.5@3", help="the --sim-fault of every run")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    result = study(args.mission, args.seeds, args.jobs, args.push)
    print(json.dumps(result, indent=2, default=float) if args.json else table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
