"""``rrtapf rehearse --quick``: the CI subset of the fault rehearsal, through the console script.

Each case is a real ``rrtapf fly --sim`` process (real cflib, simulated Crazyflies) with a fault
injected or a signal sent in a phase; the rehearsal checks the ground truth (every UAV down, no
crash), tracebacks, the log's outcome and the exit status. The full matrix is
``rrtapf rehearse missions/table3.yaml missions/swarm10.yaml`` (docs/flight.md has its table).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from rrtapf_flight.rehearsal import Case, cases, expected_exit

REPO = Path(__file__).resolve().parents[1]
RRTAPF = str(Path(sys.executable).with_name("rrtapf"))
TABLE3 = str(REPO / "missions" / "table3.yaml")


def test_that_the_quick_rehearsal_passes_every_check():
    result = subprocess.run(
        [RRTAPF, "rehearse", TABLE3, "--quick", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    runs = json.loads(result.stdout)
    assert len(runs) == 6
    failed = [(r["case"], r["problems"], r["log"]) for r in runs if not r["ok"]]
    assert failed == [], failed
    assert result.returncode == 0
    by_case = {r["case"]: r for r in runs}
    assert by_case["table3 SIGTERM@preflight"]["exit_status"] == 143
    assert by_case["table3 2xSIGINT@navigate"]["outcome"] == "interrupted"
    assert by_case["table3 0:low-battery=3.0@1"]["outcome"] == "partial"


def test_that_the_full_matrix_covers_every_fault_time_uav_signal_and_phase():
    matrix = cases([TABLE3])
    faults = [c.fault for c in matrix if c.fault]
    assert len(faults) == 6 * 3 * 3  # kinds x times x UAVs (first, middle, last)
    assert {f.split(":")[0] for f in faults} == {"0", "1", "2"}
    signals = [(c.signal_name, c.signal_count, c.phase) for c in matrix if c.signal_name]
    assert len(signals) == 4 * 5 and {p for *_, p in signals} == {
        "connect",
        "preflight",
        "takeoff",
        "navigate",
        "land",
    }


def test_that_only_completed_exits_zero_and_a_signal_exits_128_plus_its_number():
    assert expected_exit("completed", None) == {0}
    assert expected_exit("partial", None) == {1}
    assert expected_exit("interrupted", "SIGTERM") == {143}
    assert expected_exit("interrupted", "SIGHUP") == {129}
    assert Case(TABLE3, signal_name="SIGINT", signal_count=2, phase="land").label == (
        "table3 2xSIGINT@land"
    )


def test_that_a_bad_mission_is_one_line_before_anything_runs(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    result = subprocess.run(
        [RRTAPF, "rehearse", str(bad)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
