"""``rrtapf rehearse --quick``: the CI subset of the fault rehearsal, through the console script.

Each case is a real ``rrtapf fly --sim`` process (real cflib, simulated Crazyflies) with a fault
injected or a signal sent in a phase; the rehearsal checks the ground truth (every UAV down, no
crash), tracebacks, the log's outcome and the exit status. CI flies the subset in Table III's
room with a goal 0.7-1.0 m from the starts (``tests/missions/table3-short.yaml``, half the
flying time); the full matrix is ``rrtapf rehearse missions/table3.yaml missions/swarm10.yaml``
(docs/flight.md has its table).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rrtapf_flight.rehearsal import Case, cases, expected_exit

pytestmark = pytest.mark.realtime

REPO = Path(__file__).resolve().parents[1]
RRTAPF = str(Path(sys.executable).with_name("rrtapf"))
SHORT = str(REPO / "tests" / "missions" / "table3-short.yaml")


QUICK = [c.label for c in cases([SHORT], quick=True)]
"""One test per case, so that the flights spread over the test processes."""

EXPECTED = {
    "table3-short SIGTERM@preflight": ("interrupted", 143),
    "table3-short 2xSIGINT@navigate": ("interrupted", 130),
    "table3-short 0:low-battery=3.0@1": ("partial", 1),
}


def test_that_the_quick_rehearsal_is_the_six_cases_ci_flies():
    result = subprocess.run(
        [RRTAPF, "rehearse", SHORT, "--quick", "--list"], capture_output=True, text=True
    )
    assert result.returncode == 0 and result.stdout.splitlines() == QUICK
    assert len(QUICK) == 6 and set(EXPECTED) <= set(QUICK)


@pytest.mark.parametrize("label", QUICK)
def test_that_each_quick_rehearsal_case_passes_every_check(label):
    result = subprocess.run(
        [RRTAPF, "rehearse", SHORT, "--quick", "--case", label, "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    runs = json.loads(result.stdout)
    assert [r["case"] for r in runs] == [label]
    assert runs[0]["ok"], (runs[0]["problems"], runs[0]["log"])
    assert result.returncode == 0
    if label in EXPECTED:
        assert (runs[0]["outcome"], runs[0]["exit_status"]) == EXPECTED[label]


def test_that_an_unknown_case_is_one_line_before_anything_flies():
    result = subprocess.run(
        [RRTAPF, "rehearse", SHORT, "--case", "table3-short 9:drop@3"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and result.stdout == "" and len(lines) == 1
    assert "'table3-short 9:drop@3': no such case" in lines[0]


def test_that_the_full_matrix_covers_every_fault_time_uav_signal_and_phase():
    matrix = cases([SHORT])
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
    assert Case(SHORT, signal_name="SIGINT", signal_count=2, phase="land").label == (
        "table3-short 2xSIGINT@land"
    )


def test_that_a_bad_mission_is_one_line_before_anything_runs(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    result = subprocess.run(
        [RRTAPF, "rehearse", str(bad)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
