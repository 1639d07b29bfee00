"""Write the Foxglove layout for a mission's UAVs (default: missions/table3.yaml).

``python tools/foxglove_layout.py [MISSION] [-o docs/foxglove-layout.json]``; the test
tests/flightlog/test_flightlog_flight.py checks that docs/foxglove-layout.json is this output for
Table III and that every topic it names is in a real flight's log.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rrtapf_flight.flightlog.layout import foxglove_layout
from rrtapf_flight.mission import load_mission

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mission", nargs="?", default=str(REPO / "missions" / "table3.yaml"))
    parser.add_argument("-o", "--output", default=None, help="file (default: standard output)")
    ns = parser.parse_args(argv)
    mission = load_mission(ns.mission)
    text = json.dumps(json.loads(foxglove_layout([u.id for u in mission.uavs])), indent=1) + "\n"
    if ns.output:
        Path(ns.output).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
