"""Readings of the paper the simulation can be asked for (docs/method.md, section 4): how eqs.
6-7's perturbation enters, the step as a gain or a speed, what the smoothness metric spans, and
the ways of setting our per-run values beside Table II's."""

import dataclasses

import numpy as np
import pytest

from rrtapf_flight import metrics
from rrtapf_flight.apf import ApfForces
from rrtapf_flight.errors import UsageError
from rrtapf_flight.papersim.presets import apply_settings
from rrtapf_flight.papersim.report import smoothness_comparisons, summarize
from rrtapf_flight.papersim.scenario import PaperSimParams, load_scenario
from rrtapf_flight.papersim.sim import SeedResult, _move, _perturbed, run_seed

SHORT = PaperSimParams(max_epochs=300)


@pytest.fixture(scope="module")
def low():
    return load_scenario("low")


def _forces(unperturbed, perturbation):
    unperturbed, perturbation = np.asarray(unperturbed, float), np.asarray(perturbation, float)
    total = unperturbed + perturbation
    norm = np.hypot(*unperturbed.T)
    zero = np.zeros_like(total)
    return ApfForces(total, unperturbed, zero, zero, perturbation, norm, norm < 0.03)


F = _forces([[1.0, 0.0], [0.02, 0.0]], [[0.01, -0.04], [0.03, 0.02]])
SAFE = np.array([False, True])


def test_that_the_default_reading_moves_by_the_apfs_total_force():
    total, nudge = _perturbed(F, PaperSimParams(), load_scenario("low").apf, SAFE, 3)
    assert nudge is None and np.array_equal(total, F.total)


def test_that_the_perturbation_of_the_attraction_is_reduced_with_it_in_the_safe_zone(low):
    sim = PaperSimParams(perturbation_into="attraction")
    total, nudge = _perturbed(F, sim, low.apf, SAFE, 0)
    factor = low.apf.safe_attraction_factor
    assert nudge is None and factor != 1.0
    assert total[0] == pytest.approx(F.total[0])
    assert total[1] == pytest.approx([0.02 + factor * 0.03, factor * 0.02])


def test_that_a_perturbation_of_the_step_goes_into_the_move_and_not_the_force(low):
    total, nudge = _perturbed(F, PaperSimParams(perturbation_into="step"), low.apf, SAFE, 0)
    assert np.allclose(total, [[1.0, 0.0], [0.02, 0.0]])
    assert np.allclose(nudge, F.perturbation)


def test_that_a_shared_draw_perturbs_along_the_diagonal_only(low):
    sim = PaperSimParams(perturbation_components="shared")
    total, _ = _perturbed(F, sim, low.apf, SAFE, 0)
    assert np.allclose(total - [[1.0, 0.0], [0.02, 0.0]], [[0.01, 0.01], [0.03, 0.03]])


def test_that_a_periodic_perturbation_is_off_between_its_epochs(low):
    sim = PaperSimParams(perturbation_period=10)
    on, _ = _perturbed(F, sim, low.apf, SAFE, 20)
    off, _ = _perturbed(F, sim, low.apf, SAFE, 21)
    assert np.allclose(on, F.total) and np.allclose(off, [[1.0, 0.0], [0.02, 0.0]])


def test_that_a_unit_step_moves_step_rate_whatever_the_force_and_the_gain_scales_it():
    force = np.array([[1.0, 0.0], [0.0, 0.02], [3.0, 4.0]])
    step, clipped = _move(force, PaperSimParams(step="unit"))
    assert np.allclose(np.hypot(*step.T), 0.05) and clipped == 0
    assert np.allclose(step[2], [0.03, 0.04])
    step, clipped = _move(force, PaperSimParams())
    assert np.allclose(step[:2], 0.05 * force[:2]) and clipped == 1
    assert np.hypot(*step[2]) == pytest.approx(0.1)


def test_that_a_run_with_unit_steps_moves_the_same_distance_every_epoch(low):
    result = run_seed(low, 0, PaperSimParams(max_epochs=200, step="unit"), record=True)
    moves = np.linalg.norm(np.diff(result.trace.positions_m, axis=0), axis=2)
    away = np.all(result.trace.positions_m[1:] > 1.0 + 1e-9, axis=2)  # off the zone's walls
    assert np.allclose(moves[away], 0.05)
    default = run_seed(low, 0, PaperSimParams(max_epochs=200), record=True)
    assert not np.allclose(np.linalg.norm(np.diff(default.trace.positions_m, axis=0), axis=2), 0.05)


def test_that_a_robot_at_equilibrium_near_the_goal_holds_still_when_asked(low):
    sim = PaperSimParams(hold_at_equilibrium=True)
    held = run_seed(low, 0, sim, record=True)
    moving = run_seed(low, 0, record=True)
    assert held.success and moving.success
    still = np.linalg.norm(np.diff(held.trace.positions_m, axis=0), axis=2) == 0.0
    assert still.any(), "some robot settled before the others and held still"
    assert not (np.linalg.norm(np.diff(moving.trace.positions_m, axis=0), axis=2) == 0.0).any()
    for i, arrival in enumerate(held.arrival_epoch):
        assert np.all(np.flatnonzero(still[:, i]) >= arrival), "only near the goal"


def test_that_the_smoothness_span_splits_the_run_at_each_robots_arrival(low):
    whole = run_seed(low, 0, record=True)
    traj, arrival = whole.trace.positions_m, whole.arrival_epoch
    assert whole.success and all(0 < a < whole.epochs for a in arrival)
    goal = np.array(low.goal_m)
    for i, a in enumerate(arrival):
        assert np.hypot(*(traj[a, i] - goal)) <= 5.0 < np.hypot(*(traj[a - 1, i] - goal))
    assert whole.start_goal_distance_m == pytest.approx(np.hypot(*(traj[0] - goal).T))
    before = run_seed(low, 0, PaperSimParams(smoothness_span="to_arrival"))
    after = run_seed(low, 0, PaperSimParams(smoothness_span="after_arrival"))
    for i, a in enumerate(arrival):
        assert before.smoothness_rad[i] == metrics.path_smoothness(traj[: a + 1, i])
        assert after.smoothness_rad[i] == metrics.path_smoothness(traj[a:, i])
        assert before.smoothness_rad[i] < whole.smoothness_rad[i] < after.smoothness_rad[i]
    assert before.epochs == whole.epochs, "the metric does not change the run"


def test_that_smoothness_per_path_sample_resamples_the_executed_path(low):
    per_epoch = run_seed(low, 1, SHORT, record=True)
    per_unit = run_seed(low, 1, dataclasses.replace(SHORT, smoothness_spacing_m=1.0))
    path = per_epoch.trace.positions_m[:, 0]
    length = metrics.path_length_m(path)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
    t = np.arange(0.0, length, 1.0)
    samples = np.stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])], axis=1)
    assert per_unit.smoothness_rad[0] == pytest.approx(metrics.path_smoothness(samples))
    assert per_unit.smoothness_rad[0] < per_epoch.smoothness_rad[0]


def test_that_the_readings_are_settings_with_their_choices_checked(low):
    _, sim = apply_settings(
        low,
        PaperSimParams(),
        [
            "sim.step=unit",
            "sim.perturbation_into=step",
            "sim.perturbation_components=shared",
            "sim.perturbation_period=5",
            "sim.smoothness_span=to_arrival",
            "sim.smoothness_spacing_m=0.5",
        ],
    )
    assert (sim.step, sim.perturbation_into, sim.perturbation_components) == (
        "unit",
        "step",
        "shared",
    )
    assert (sim.perturbation_period, sim.smoothness_span, sim.smoothness_spacing_m) == (
        5,
        "to_arrival",
        0.5,
    )
    with pytest.raises(UsageError, match="one of force, unit"):
        apply_settings(low, PaperSimParams(), ["sim.step=speed"])
    with pytest.raises(UsageError, match="must be >= 1"):
        apply_settings(low, PaperSimParams(), ["sim.perturbation_period=0"])


def _result(seed, smooth, start):
    n = len(smooth)
    return SeedResult(
        seed, True, True, 10, tuple(smooth), 0, 0, 2.0, 2.0, (1.0,) * n, 0,
        start_goal_distance_m=tuple(start),
    )  # fmt: skip


def test_that_sorted_runs_match_a_paper_whose_robot_numbers_mean_nothing():
    paper = (0.3, 0.1, 0.2)
    runs = [
        _result(0, (0.1, 0.2, 0.3), (30.0, 20.0, 10.0)),
        _result(1, (0.2, 0.3, 0.1), (20.0, 10.0, 30.0)),
        _result(2, (0.3, 0.1, 0.2), (10.0, 30.0, 20.0)),
    ]
    c = smoothness_comparisons(runs, paper)
    assert c["sorted_per_run"] == pytest.approx(0.0)
    assert c["by_start_distance"] == pytest.approx(np.sqrt((0.0 + 0.01 + 0.01) / 3))
    assert c["per_robot_medians"] == pytest.approx(np.sqrt((0.01 + 0.01 + 0.0) / 3))
    assert c["per_seed"]["min"] == pytest.approx(0.0) and c["per_seed"]["min_seed"] == 2
    assert c["per_seed_sorted"]["median"] == pytest.approx(0.0)
    assert c["sorted_own_runs_to_profile"]["median"] == pytest.approx(0.0)
    spread = smoothness_comparisons([runs[0], _result(3, (0.1, 0.2, 0.5), (1, 2, 3))], paper)
    assert spread["sorted_per_run_medians_rad"] == pytest.approx([0.4, 0.2, 0.1])
    assert spread["sorted_own_runs_to_profile"]["median"] == pytest.approx(np.sqrt(0.01 / 3))
    summary = summarize("low", runs)
    assert summary["smoothness_comparisons_rad"]["per_robot_medians"] == pytest.approx(
        summary["smoothness_rmse_to_paper_rad"]
    )
