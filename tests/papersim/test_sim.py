"""The paper simulation: scenario files, determinism per seed, outcome of a run, report."""

import dataclasses

import numpy as np
import pytest

from rrtapf_flight.papersim.report import format_summary, summarize
from rrtapf_flight.papersim.runner import ProgressBar, run_seeds
from rrtapf_flight.papersim.scenario import PaperSimParams, load_scenario
from rrtapf_flight.papersim.sim import run_seed

SHORT = PaperSimParams(max_epochs=400)


@pytest.fixture(scope="module")
def low():
    return load_scenario("low")


def test_that_the_scenario_files_hold_table_one():
    low, high = load_scenario("low"), load_scenario("high")
    for m in (low, high):
        assert (m.apf.k_att, m.apf.eta, m.apf.influence_m) == (0.5, 0.5, 25.0)
        assert (m.planner.max_iterations, m.planner.step_m) == (1000, 1.0)
        assert (m.zone.x_max_m, m.zone.y_max_m) == (100.0, 100.0)
        assert m.apf.perturbation == "every_step"
    assert (low.goal_m, high.goal_m) == ((90.0, 90.0), (85.0, 85.0))
    assert (low.random_layout.robots, low.random_layout.obstacles) == (3, 10)
    assert (high.random_layout.robots, high.random_layout.obstacles) == (6, 20)
    assert low.random_layout.start_zone_m == (0.0, 20.0)
    assert high.random_layout.start_zone_m == (0.0, 30.0)
    assert (low.safe_zone.x_min_m, high.safe_zone.x_min_m) == (80.0, 70.0)
    assert (low.apf.equilibrium_threshold, high.apf.equilibrium_threshold) == (0.03, 0.035)


def test_that_a_seed_gives_the_same_run_twice_and_another_seed_a_different_one(low):
    a = run_seed(low, 5, SHORT)
    b = run_seed(low, 5, SHORT)
    c = run_seed(low, 6, SHORT)
    assert a.deterministic() == b.deterministic()
    assert a.deterministic() != c.deterministic()
    assert len(a.step_time_s) == a.epochs


def test_that_a_low_density_run_reaches_equilibrium_near_the_goal_without_collisions(low):
    result = run_seed(low, 0, record=True)
    assert result.planned and result.success
    assert result.robot_collisions == 0 and result.obstacle_contacts == 0
    assert result.min_robot_distance_m > 1.0
    final = result.trace.positions_m[-1]
    assert np.all(np.hypot(*(final - np.array([90.0, 90.0])).T) <= 5.0)
    assert 0.0 < min(result.smoothness_rad) and max(result.smoothness_rad) < 1.0


def test_that_the_run_ends_at_the_epoch_budget_when_equilibrium_is_not_reached(low):
    result = run_seed(low, 0, PaperSimParams(max_epochs=50))
    assert result.epochs == 50 and not result.success


def test_that_parallel_workers_give_the_serial_results_in_seed_order(low):
    serial = run_seeds(low, [3, 1, 2], SHORT, workers=1)
    parallel = run_seeds(low, [3, 1, 2], SHORT, workers=2)
    assert [r.seed for r in parallel] == [3, 1, 2]
    assert [r.deterministic() for r in serial] == [r.deterministic() for r in parallel]


def test_that_perturbation_never_gives_smoother_paths_than_every_step(low):
    calm = dataclasses.replace(low, apf=dataclasses.replace(low.apf, perturbation="never"))
    noisy = run_seed(low, 1, SHORT)
    quiet = run_seed(calm, 1, SHORT)
    assert max(quiet.smoothness_rad) < min(noisy.smoothness_rad)


def test_that_the_report_puts_table_two_beside_the_distributions(low):
    results = run_seeds(low, [0, 1], SHORT, workers=1)
    summary = summarize("low", results)
    text = format_summary(summary)
    assert "0.2648" in text and "0.1428" in text
    assert summary["seeds"] == 2 and len(summary["smoothness_per_robot_rad"]) == 3


class FakeTty:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_that_the_progress_bar_draws_only_on_a_terminal():
    tty, pipe = FakeTty(True), FakeTty(False)
    for stream in (tty, pipe):
        bar = ProgressBar(4, "x", stream)
        bar.update()
        bar.update()
        bar.close()
    assert "2/4" in tty.text and "#" in tty.text
    assert pipe.text == ""


def test_that_the_sweep_sets_apf_sim_and_speed_fields(low):
    from rrtapf_flight.papersim.presets import apply

    mission, sim = apply(low, PaperSimParams(), "lookahead_m+distance_factor_m", "3")
    assert (mission.apf.lookahead_m, mission.apf.distance_factor_m) == (3.0, 3.0)
    mission, sim = apply(low, PaperSimParams(), "sim.max_epochs", "7")
    assert sim.max_epochs == 7 and isinstance(sim.max_epochs, int)
    mission, _ = apply(low, PaperSimParams(), "speed", "0.1:0.2")
    assert mission.random_layout.obstacle_speed_mps == (0.1, 0.2)
    mission, _ = apply(low, PaperSimParams(), "goal_distance", "local")
    assert mission.apf.goal_distance == "local" and low.apf.goal_distance == "final_scaled"
