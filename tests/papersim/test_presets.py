"""Presets and settings of the paper simulation: the paper-literal reading, applied jointly,
and settings that name no choice or no value refused with one clear line."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from rrtapf_flight.errors import UsageError
from rrtapf_flight.papersim.presets import PRESETS, apply, apply_preset, apply_settings
from rrtapf_flight.papersim.scenario import PaperSimParams, load_scenario

RRTAPF = str(Path(sys.executable).with_name("rrtapf"))


@pytest.fixture(scope="module")
def low():
    return load_scenario("low")


def test_that_rrtapf_is_the_scenario_file_as_committed(low):
    mission, sim = apply_preset(low, PaperSimParams(), "rrtapf")
    assert mission == low and sim == PaperSimParams()


def test_that_paper_literal_reads_every_open_choice_as_printed(low):
    mission, sim = apply_preset(low, PaperSimParams(), "paper-literal")
    apf = mission.apf
    assert (apf.goal_distance, apf.goal_gradient, apf.robot_repulsion, apf.perturbation) == (
        "final",
        "unit",
        "eq9",
        "every_step",
    )
    assert sim.equilibrium_force == "perturbed" and math.isinf(sim.max_step_m)
    assert mission.planner.goal_bias == 0.0 and low.planner.goal_bias == 0.1
    assert apf.k_att == low.apf.k_att and apf.influence_m == low.apf.influence_m, "Table I"


def test_that_settings_apply_in_order_and_reach_planner_sim_and_apf(low):
    mission, sim = apply_settings(
        low,
        PaperSimParams(),
        [
            "goal_gradient=exact",
            "planner.goal_bias=0.05",
            "sim.max_epochs=7",
            "lookahead_m+distance_factor_m=3",
            "goal_gradient=unit",
        ],
    )
    assert mission.apf.goal_gradient == "unit"
    assert mission.planner.goal_bias == 0.05
    assert sim.max_epochs == 7 and isinstance(sim.max_epochs, int)
    assert (mission.apf.lookahead_m, mission.apf.distance_factor_m) == (3.0, 3.0)
    mission, _ = apply(low, PaperSimParams(), "speed", "0.1:0.2")
    assert mission.random_layout.obstacle_speed_mps == (0.1, 0.2)


@pytest.mark.parametrize(
    ("setting", "says"),
    [
        ("goal_gradient=steep", "one of unit, exact"),
        ("no_such=1", "not a setting"),
        ("sim.max_epochs=many", "not a value"),
        ("planner.warp=1", "not a setting"),
        ("goal_gradient", "FIELD=VALUE"),
        ("goal_scale_m=0", "must be > 0"),
        ("length_unit_m=-1", "must be >= 0.001"),
        ("sim.max_epochs=2.9", "not a value"),
        ("sim.max_epochs=inf", "not a value"),
        ("k_att=nan", "not a value"),
    ],
)
def test_that_a_bad_setting_is_refused_with_what_is_wrong(low, setting, says):
    with pytest.raises(UsageError, match=says):
        apply_settings(low, PaperSimParams(), [setting])


def test_that_every_preset_setting_is_a_valid_setting(low):
    for name in PRESETS:
        apply_preset(low, PaperSimParams(), name)


def test_that_paper_sim_reports_the_preset_its_settings_and_the_distance_to_table_two():
    result = subprocess.run(
        [
            RRTAPF,
            "paper-sim",
            "--scenario",
            "low",
            "--seeds",
            "2",
            "--workers",
            "1",
            "--preset",
            "paper-literal",
            "--set",
            "planner.goal_bias=0.1",
            "--max-epochs",
            "300",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["preset"] == "paper-literal"
    assert doc["settings"] == [*PRESETS["paper-literal"], "planner.goal_bias=0.1"]
    medians = [d["median"] for d in doc["smoothness_per_robot_rad"]]
    paper = doc["paper"]["smoothness_per_robot_rad"]
    expected = math.sqrt(sum((m - p) ** 2 for m, p in zip(medians, paper, strict=True)) / 3)
    assert doc["smoothness_rmse_to_paper_rad"] == pytest.approx(expected)


def test_that_the_sweep_counts_the_runs_a_setting_changes():
    from rrtapf_flight.papersim.sweep import sweep

    rows = sweep(
        "low", 2, ["perturbation=every_step,every_step,never"], 1, settings=("sim.max_epochs=40",)
    )
    assert [r["runs_differing_from_first"] for r in rows] == [0, 0, 2]
    assert all(r["seeds"] == 2 and r["epochs"]["median"] == 40 for r in rows)
