"""``rrtapf paper-sim`` end to end through the installed console script."""

import json
import subprocess
import sys
from pathlib import Path

RRTAPF = str(Path(sys.executable).with_name("rrtapf"))


def test_that_paper_sim_runs_three_low_density_seeds_and_prints_table_two():
    result = subprocess.run(
        [RRTAPF, "paper-sim", "--scenario", "low", "--seeds", "3"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "0.2648" in result.stdout and "runs at equilibrium near goal" in result.stdout
    assert result.stderr == ""  # no progress bar when stderr is not a terminal


def test_that_paper_sim_json_and_plots_are_written(tmp_path):
    result = subprocess.run(
        [
            RRTAPF,
            "paper-sim",
            "--scenario",
            "low",
            "--seeds",
            "2",
            "--first-seed",
            "4",
            "--workers",
            "1",
            "--json",
            "--plot",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    doc = json.loads(result.stdout)
    assert [r["seed"] for r in doc["runs"]] == [4, 5]
    assert doc["success_share"] == 1.0 and doc["robot_collisions_total"] == 0
    for name in ("fig2_seed4.png", "fig4_seed4.png", "fig5_seed4.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_that_a_bad_argument_is_one_line_and_status_two():
    result = subprocess.run(
        [RRTAPF, "paper-sim", "--seeds", "0"], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "--seeds" in result.stderr
