"""End-to-end ``rrtapf plan`` through the installed console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TABLE3 = REPO / "missions" / "table3.yaml"


def rrtapf() -> str:
    script = Path(sys.executable).with_name("rrtapf")
    if script.exists():
        return str(script)
    found = shutil.which("rrtapf")
    if found is None:
        pytest.fail("the rrtapf console script is not installed (pip install -e '.[test]')")
    return found


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [rrtapf(), "plan", *args], cwd=REPO, capture_output=True, text=True, timeout=120
    )


def test_that_plan_prints_one_row_of_figures_per_table3_uav():
    result = run(str(TABLE3))
    assert result.returncode == 0, result.stderr
    rows = {line.split()[0]: line.split() for line in result.stdout.splitlines()[2:5]}
    assert sorted(rows) == ["cf1", "cf2", "cf3"]
    for row in rows.values():
        nodes, iterations = int(row[1]), int(row[2])
        assert 2 <= nodes <= iterations + 2 and iterations <= 1000
        assert row[-1] == "ms"
    assert "seed 1" in result.stdout.splitlines()[0]


def test_that_plan_json_gives_each_uav_its_paths_in_metres():
    result = run(str(TABLE3), "--json", "--seed", "4")
    assert result.returncode == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["seed"] == 4
    assert [u["id"] for u in doc["uavs"]] == ["cf1", "cf2", "cf3"]
    starts = {"cf1": [0.18, 0.42], "cf2": [0.14, 0.10], "cf3": [0.44, 0.10]}
    for uav in doc["uavs"]:
        for key in ("raw_path_m", "smooth_path_m"):
            assert uav[key][0] == pytest.approx(starts[uav["id"]])
            assert uav[key][-1] == pytest.approx([1.7, 1.7])
        assert uav["min_clearance_m"] >= doc["planner"]["clearance_m"] - 1e-9
        assert uav["smooth_length_m"] <= uav["raw_length_m"]
        assert uav["nodes"] >= len(uav["raw_path_m"])


def test_that_the_same_seed_prints_the_same_paths():
    first = json.loads(run(str(TABLE3), "--json", "--seed", "9").stdout)
    second = json.loads(run(str(TABLE3), "--json", "--seed", "9").stdout)
    assert [u["smooth_path_m"] for u in first["uavs"]] == [
        u["smooth_path_m"] for u in second["uavs"]
    ]


def test_that_plan_draws_the_figure(tmp_path):
    pytest.importorskip("matplotlib")
    figure = tmp_path / "plan.png"
    result = run(str(TABLE3), "--plot", str(figure))
    assert result.returncode == 0, result.stderr
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_that_a_mission_without_a_path_fails_with_one_line_naming_the_uav(tmp_path):
    mission = tmp_path / "tight.yaml"
    text = TABLE3.read_text().replace("max_iterations: 1000", "max_iterations: 3")
    assert text != TABLE3.read_text()
    mission.write_text(text)
    result = run(str(mission))
    assert result.returncode == 1
    assert result.stderr.startswith("rrtapf: cf1: no path to the goal within 3 iterations")
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr


def test_that_a_plot_file_that_is_not_png_is_a_usage_error(tmp_path):
    result = run(str(TABLE3), "--plot", str(tmp_path / "plan.pdf"))
    assert result.returncode == 2
    assert "PNG" in result.stderr and "Traceback" not in result.stderr


def test_that_a_random_layout_scenario_is_drawn_from_the_seed_and_planned():
    result = run(str(REPO / "missions" / "paper-low.yaml"), "--json", "--seed", "2")
    assert result.returncode == 0, result.stderr
    doc = json.loads(result.stdout)
    assert [u["id"] for u in doc["uavs"]] == ["r1", "r2", "r3"]
    for uav in doc["uavs"]:
        start = uav["smooth_path_m"][0]
        assert 0.0 <= start[0] <= 20.0 and 0.0 <= start[1] <= 20.0
        assert uav["smooth_path_m"][-1] == pytest.approx([90.0, 90.0])
        assert uav["min_clearance_m"] >= 1.0 - 1e-9


def test_that_plot_without_matplotlib_is_one_line_usage_error(tmp_path):
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from rrtapf_flight.cli import main\n"
        f"sys.exit(main(['plan', {str(TABLE3)!r}, '--plot', {str(tmp_path / 'p.png')!r}]))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0
    assert "matplotlib" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "p.png").exists()
