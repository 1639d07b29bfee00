"""``--rerun``: today's navigator on the recorded inputs reproduces the recorded outputs."""

from __future__ import annotations

import numpy as np
import pytest
from handmade import write_navigator_flight

from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.replay.analysis import goal_tests
from rrtapf_flight.replay.rerun import rerun, rerun_outputs
from rrtapf_flight.replay.series import flight_series

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("replay-sim-flight")]


def test_that_a_real_sim_flight_with_a_fault_re_runs_exactly(sim_flight):
    path, _ = sim_flight
    log = read_flight_log(path)
    inputs = log.tick_inputs()
    assert not inputs.active[:, 2].all()  # cf3 left the navigation: the masks changed
    assert np.isnan(inputs.position_m[:, 2, 0]).any()  # and was held without a pose
    result = rerun(log)
    assert result.ticks == len(inputs.tick) > 100
    assert result.matches and result.first_divergent_tick is None
    for uav in result.uavs:
        assert uav.max_difference == {
            "reference_m": 0.0,
            "reference_velocity_mps": 0.0,
            "setpoint_m": 0.0,
            "total_force": 0.0,
        }


def test_that_the_reports_goal_test_is_the_navigators_on_every_tick(sim_flight):
    log = read_flight_log(sim_flight[0])
    series = flight_series(log)
    _, at_goal = goal_tests(series)
    assert np.array_equal(at_goal, rerun_outputs(log, series)["at_goal"])


def test_that_a_hand_built_navigator_flight_re_runs_exactly(tmp_path):
    write_navigator_flight(tmp_path / "f.mcap")
    result = rerun(read_flight_log(tmp_path / "f.mcap"))
    assert result.ticks == 60 and result.matches


def test_that_one_moved_setpoint_is_found_with_its_tick_uav_and_size(tmp_path):
    write_navigator_flight(tmp_path / "f.mcap", moved_setpoint=(30, 1, 0.001))
    result = rerun(read_flight_log(tmp_path / "f.mcap"))
    assert not result.matches
    assert result.first_divergent_tick == 30
    cf1, cf2 = result.uavs
    assert cf1.first_divergent_tick is None and cf1.max_position_difference_m == 0.0
    assert cf2.first_divergent_tick == 30
    assert cf2.max_difference["setpoint_m"] == pytest.approx(0.001, rel=1e-9)
    assert cf2.max_difference["reference_m"] == 0.0


def test_that_a_tolerance_accepts_a_difference_below_it(tmp_path):
    write_navigator_flight(tmp_path / "f.mcap", moved_setpoint=(30, 1, 0.001))
    log = read_flight_log(tmp_path / "f.mcap")
    assert rerun(log, tolerance=0.01).matches
    assert not rerun(log, tolerance=0.0005).matches


def test_that_a_changed_controller_parameter_diverges_from_the_first_tick(tmp_path):
    """A log whose mission says another gain than the one that produced its outputs."""
    write_navigator_flight(tmp_path / "f.mcap")
    log = read_flight_log(tmp_path / "f.mcap")
    log.mission_dict["control"]["max_accel_mps2"] *= 2
    result = rerun(log)
    assert result.first_divergent_tick == 0
    assert all(u.max_difference["reference_velocity_mps"] > 0 for u in result.uavs)


def test_that_a_truncated_log_re_runs_the_ticks_it_kept(sim_flight, tmp_path):
    path, _ = sim_flight
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2 + 17])
    log = read_flight_log(cut)
    assert log.truncated
    series = flight_series(log)
    assert 0 < series.count < len(read_flight_log(path).tick_inputs().tick)
    assert rerun(log, series=series).matches
