"""The moving-obstacle study's own parts: its variant files and its ground-truth clearance."""

from __future__ import annotations

from pathlib import Path

import pytest

from rrtapf_flight.bench.dynamic import summarize, truth_clearance_m, variant_file
from rrtapf_flight.flightlog import FlightLogWriter, read_flight_log
from rrtapf_flight.mission import load_mission

REPO = Path(__file__).resolve().parents[1]
CROSSING = str(REPO / "missions" / "dynamic-crossing.yaml")


def test_that_each_variant_changes_only_what_it_names(tmp_path):
    moving = load_mission(variant_file(CROSSING, "moving", tmp_path))
    still = load_mission(variant_file(CROSSING, "no-replan", tmp_path))
    frozen = load_mission(variant_file(CROSSING, "frozen", tmp_path))
    unbraked = load_mission(variant_file(CROSSING, "no-brake", tmp_path))
    assert moving.control.moving_obstacle_brake_mps2 > 0
    assert unbraked.control.moving_obstacle_brake_mps2 == 0
    assert moving.control.fixed_obstacle_brake_mps2 > 0
    assert unbraked.control.fixed_obstacle_brake_mps2 == 0
    assert unbraked.obstacles == moving.obstacles and unbraked.replan == moving.replan
    walker = moving.tracked_indices()[0]
    assert moving.replan.enabled and moving.obstacles[walker].motion is not None
    assert not still.replan.enabled and still.obstacles == moving.obstacles
    assert frozen.replan.enabled and frozen.obstacles[walker].motion is None
    assert frozen.obstacles[walker].tracked == moving.obstacles[walker].tracked
    assert frozen.uavs == moving.uavs and frozen.planner == moving.planner


def test_that_the_truth_clearance_pairs_each_uav_truth_with_the_obstacles_of_its_instant(tmp_path):
    mission = load_mission(CROSSING)
    walker = mission.tracked_indices()[0]
    radius = mission.obstacles[walker].radius_m
    ids = [o.id for o in mission.obstacles]
    path = tmp_path / "f.mcap"
    centers = mission.obstacle_centers_m()
    with FlightLogWriter(str(path), run_info={}) as log:
        log.mission(mission, seed=1)
        for k, (wx, uav_x, z) in enumerate([(1.0, 1.5, 0.5), (1.2, 1.5, 0.5), (1.45, 1.5, 0.01)]):
            centers[walker] = (wx, 0.6)
            log.obstacle_truth(1000 + k, ids, centers)
            log.truth(1000 + k, "cf1", (uav_x, 0.6, z), (0.0, 0.0, 0.0), False)
        log.truth(2000, "cf1", (centers[walker][0], 0.6, 0.5), (0, 0, 0), False)  # no pair
    flight = read_flight_log(str(path))
    # the closest airborne instant: the walker at 1.2, the UAV at 1.5 (the one at 1.45 stood)
    assert truth_clearance_m(flight) == pytest.approx(0.3 - radius)


def test_that_the_summary_counts_successes_collisions_and_latencies():
    runs = [
        {
            "outcome": "completed",
            "success": True,
            "crashed": [],
            "truth_clearance_m": 0.3,
            "replans": 2,
            "replan_latency_s": [0.02, 0.04],
            "loop_p99_ms": 1.0,
        },
        {
            "outcome": "crashed",
            "success": False,
            "crashed": ["cf2"],
            "truth_clearance_m": -0.01,
            "replans": 0,
            "replan_latency_s": [],
            "loop_p99_ms": 3.0,
        },
        {"outcome": "error", "seed": 3, "exit": 2, "error": ["boom"]},
    ]
    s = summarize(runs)
    assert (s["runs"], s["succeeded"], s["runs_with_collisions"], s["errors"]) == (3, 1, 1, 1)
    assert s["clearance_worst_m"] == -0.01 and s["clearance_median_m"] == pytest.approx(0.145)
    assert s["replan_latency_p50_ms"] == pytest.approx(30.0)
    assert s["loop_p99_ms_median"] == pytest.approx(2.0)


@pytest.mark.parametrize("kind", ["file", "missing parent"])
def test_that_a_keep_logs_path_that_cannot_be_a_directory_is_one_line_and_exit_2(
    tmp_path, capsys, kind
):
    from rrtapf_flight.bench.dynamic import main

    target = tmp_path / "x"
    if kind == "file":
        target.write_text("", encoding="utf-8")
    else:
        target = tmp_path / "no" / "such"
    with pytest.raises(SystemExit) as exit_info:
        main(["--keep-logs", str(target), "--seeds", "1"])
    assert exit_info.value.code == 2
    (line,) = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert str(target) in line
