"""The flight report's numbers on a hand-built log whose answers are known (see handmade.py)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from handmade import write_aborted_flight, write_known_flight

from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.replay.analysis import decimate_by_distance, final_run_start, goal_tests
from rrtapf_flight.replay.report import ReplayOptions, build_report, format_report
from rrtapf_flight.replay.series import flight_series


@pytest.fixture(scope="module")
def known(tmp_path_factory):
    path = tmp_path_factory.mktemp("known") / "known.mcap"
    write_known_flight(path)
    return read_flight_log(path)


@pytest.fixture(scope="module")
def report(known):
    return build_report(known, ReplayOptions(collision_distance_m=0.31, smoothness_spacing_m=0))


def test_that_a_straight_flight_has_smoothness_zero_and_a_right_angle_shows_in_its_mean(report):
    assert report["uavs"]["cf1"]["path_smoothness_rad"] == 0.0
    # cf2 navigates ticks 0-89: 90 points, 88 heading changes, one of them a right angle
    assert report["uavs"]["cf2"]["path_smoothness_rad"] == pytest.approx((math.pi / 2) / 88)
    assert report["uavs"]["cf2"]["reference_smoothness_rad"] == pytest.approx((math.pi / 2) / 88)


def test_that_distances_flown_are_the_lengths_of_the_known_paths(report):
    assert report["uavs"]["cf1"]["navigation_distance_m"] == pytest.approx(1.0)
    assert report["uavs"]["cf1"]["distance_flown_m"] == pytest.approx(1.0)
    assert report["uavs"]["cf2"]["navigation_distance_m"] == pytest.approx(0.5 + 0.39)
    assert report["uavs"]["cf2"]["distance_flown_m"] == pytest.approx(1.0)  # all poses


def test_that_tracking_error_is_the_constant_lead_of_the_reference(report):
    error = report["uavs"]["cf1"]["tracking_error"]
    assert error["samples"] == 100  # tick 10 had no horizontal pose
    for key, value in (("x_m", 0.03), ("y_m", 0.04), ("norm_m", 0.05)):
        assert error[key]["mean"] == pytest.approx(value)
        assert error[key]["p95"] == pytest.approx(value)
        assert error[key]["max"] == pytest.approx(value)


def test_that_clearances_and_pair_distances_are_the_geometric_minima(report):
    assert report["uavs"]["cf1"]["min_obstacle_clearance_m"] == [pytest.approx(0.4)]
    assert report["uavs"]["cf2"]["min_obstacle_clearance_m"] == [pytest.approx(0.2)]
    pair = report["pairs"][0]
    assert pair["uavs"] == ["cf1", "cf2"]
    assert pair["min_horizontal_m"] == pytest.approx(0.3)
    assert pair["min_distance_3d_m"] == pytest.approx(0.5)
    assert report["uavs"]["cf1"]["min_distance_to_uavs_m"]["cf2"]["horizontal_m"] == pytest.approx(
        0.3
    )


def test_that_collisions_follow_the_threshold_once_per_episode(known):
    at = {
        d: build_report(known, ReplayOptions(collision_distance_m=d))["collisions"]
        for d in (0.29, 0.31)
    }
    # cf1 and cf2 are 0.3 m apart for ticks 0-50; cf1's missing pose at tick 10 splits nothing
    assert at == {0.29: 0, 0.31: 1}


def test_that_the_default_collision_distance_is_the_missions_min_separation(known):
    report = build_report(known)
    assert report["collision_distance_m"] == known.mission().control.min_separation_m


def test_that_time_to_equilibrium_starts_the_final_run_at_the_goal(report):
    # cf1: equilibrium from tick 70, its reference enters the safe zone at tick 78
    assert report["uavs"]["cf1"]["time_to_equilibrium_s"] == pytest.approx(78 * 0.02)
    assert report["uavs"]["cf2"]["time_to_equilibrium_s"] is None
    # the swarm: cf1 alone is commanded from tick 90
    assert report["navigation"]["time_to_equilibrium_s"] == pytest.approx(90 * 0.02)


def test_that_the_goal_tests_are_the_ones_the_navigator_logged(known):
    """The paper's test is logged equilibrium within the logged safe zone; the navigator's goal
    test (which also accepts a settled reference) is read as logged, not recomputed."""
    equilibrium, at_goal = goal_tests(flight_series(known))
    assert np.nonzero(equilibrium[:, 0])[0].tolist() == list(range(78, 101))
    assert not equilibrium[:, 1].any()  # cf2's force never reached equilibrium
    assert np.nonzero(at_goal[:, 1])[0].tolist() == list(range(60, 81))


def test_that_loop_statistics_show_the_one_slow_tick(report):
    loop = report["loop"]
    assert loop["ticks"] == 101
    assert loop["overruns"] == 1
    assert loop["rate_hz"] == pytest.approx(100 / (99 * 0.02 + 0.03))
    assert loop["jitter_ms"]["max"] == pytest.approx(10.0)
    assert loop["compute_ms"]["max"] == pytest.approx(25.0)
    assert loop["compute_ms"]["mean"] == pytest.approx((100 * 1.0 + 25.0) / 101)


def test_that_pose_statistics_count_every_pose(report):
    poses = report["uavs"]["cf2"]["poses"]
    assert poses == {"poses": 101, "rate_hz": pytest.approx(50.0), "max_gap_s": pytest.approx(0.02)}


def test_that_packet_statistics_are_the_last_link_report_where_the_log_has_them(report):
    link = report["uavs"]["cf1"]["link"]
    assert link["rx_packets"] == 1000 and link["tx_packets"] == 500 and link["reports"] == 2
    assert link["link_quality"] == 99.0 and link["latency_ms"] == 1.1604428291320799
    assert report["uavs"]["cf2"]["link"] is None
    assert "rx_packets 1000" in format_report(report)


def test_that_battery_voltages_are_first_lowest_and_last(report):
    assert report["uavs"]["cf2"]["battery"] == {
        "first_v": 4.1,
        "min_v": 3.7,
        "last_v": 3.8,
        "samples": 3,
    }
    assert report["uavs"]["cf1"]["battery"] is None


def test_that_events_are_listed_in_order_with_times_from_the_navigation_start(report):
    assert [(e["kind"], e["uav_id"], e["reaction"]) for e in report["events"]] == [
        ("separation", None, "none"),
        ("stale_pose_hold", "cf2", "hold"),
    ]
    assert [e["t_s"] for e in report["events"]] == [pytest.approx(0.4), pytest.approx(0.6)]


def test_that_the_final_distance_to_goal_is_from_the_last_navigating_pose(report):
    assert report["uavs"]["cf1"]["final_distance_to_goal_m"] == pytest.approx(1.3)
    assert report["uavs"]["cf2"]["final_distance_to_goal_m"] == pytest.approx(math.hypot(1.0, 0.51))


def test_that_the_text_report_names_every_uav_and_event(report):
    text = format_report(report)
    assert "outcome: completed" in text
    assert "cf1:" in text and "cf2:" in text
    assert "stale_pose_hold  cf2: second event -> hold" in text
    assert "TRUNCATED" not in text
    # obstacles by their mission names, as the events name them
    names = report["mission"]["obstacle_ids"]
    assert names and f"surfaces (m): {names[0]} " in text


def test_that_the_text_report_rounds_for_people_and_the_json_keeps_full_precision(report):
    text = format_report(report)
    assert "latency_ms 1.16" in text and "1.1604428291320799" not in text
    assert not re.search(r"\d\.\d{5,}", text)  # no long float anywhere in the text
    assert report["uavs"]["cf1"]["link"]["latency_ms"] == 1.1604428291320799


def test_that_decimation_keeps_points_a_spacing_apart_and_drops_noise():
    rng = np.random.default_rng(0)
    line = np.column_stack([np.linspace(0.0, 1.0, 501), np.zeros(501)])
    noisy = line + rng.normal(0.0, 0.002, line.shape)
    kept = decimate_by_distance(noisy, 0.05)
    steps = np.hypot(*np.diff(kept, axis=0).T)
    assert np.all(steps >= 0.05)
    assert 18 <= len(kept) <= 21
    assert len(decimate_by_distance(noisy, 0.0)) == 501


def test_that_the_final_run_start_is_found_or_none():
    assert final_run_start(np.array([True, False, True, True])) == 2
    assert final_run_start(np.array([True, True])) == 0
    assert final_run_start(np.array([True, False])) is None
    assert final_run_start(np.zeros(0, dtype=bool)) is None


def test_that_a_flight_aborted_before_navigation_reports_its_event_and_no_metrics(tmp_path):
    write_aborted_flight(tmp_path / "aborted.mcap")
    report = build_report(read_flight_log(tmp_path / "aborted.mcap"))
    assert report["outcome"]["status"] == "aborted" and report["navigation"]["ticks"] == 0
    assert report["uavs"]["cf1"]["path_smoothness_rad"] is None
    assert report["uavs"]["cf1"]["tracking_error"]["norm_m"]["mean"] is None
    assert [(e["kind"], e["t_s"]) for e in report["events"]] == [
        ("preflight_failed", pytest.approx(0.5))
    ]
    text = format_report(report)
    assert "did not navigate" in text and "preflight_failed  cf1: battery 3.4 V -> abort" in text
