"""``--export csv``: the shape of each file and that the numbers are the log's own."""

from __future__ import annotations

import csv

import pytest
from handmade import IDS, TICKS, known_positions, write_known_flight

from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.replay import export_csv


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    write_known_flight(root / "known.mcap")
    log = read_flight_log(root / "known.mcap")
    files = export_csv(log, root / "csv", origin_ns=1_000_000_000)
    return log, root / "csv", files


def rows(directory, name):
    with (directory / f"{name}.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_that_every_channel_with_messages_gets_one_file(exported):
    log, directory, files = exported
    expected = {t.rsplit("/", 1)[-1] for t in log.channels() if log.message_count(t)}
    assert {p.rsplit("/", 1)[-1].removesuffix(".csv") for p in files} == expected
    assert "truth" not in expected and not (directory / "truth.csv").exists()


def test_that_per_tick_arrays_get_a_column_per_uav_with_the_logs_floats(exported):
    _, directory, _ = exported
    tick = rows(directory, "tick")
    assert len(tick) == TICKS
    positions = known_positions()
    assert float(tick[33]["x_m.cf2"]) == positions[33, 1, 0]
    assert tick[10]["x_m.cf1"] == "nan"  # the held tick
    assert (tick[89]["active.cf2"], tick[90]["active.cf2"]) == ("1", "0")
    assert float(tick[50]["t_s"]) == pytest.approx(1.0)
    assert "uav_ids" not in tick[0]


def test_that_null_is_an_empty_cell_and_outcome_uavs_are_columns(exported):
    _, directory, _ = exported
    event = rows(directory, "event")
    assert [e["uav_id"] for e in event] == ["", "cf2"]
    outcome = rows(directory, "outcome")[0]
    assert outcome["status"] == "completed"
    assert [outcome[f"uavs.{u}.landed"] for u in IDS] == ["1", "1"]


def test_that_plans_are_one_row_per_point_and_the_mission_field_value_pairs(exported):
    log, directory, _ = exported
    plan = rows(directory, "plan")
    cf2 = [r for r in plan if r["uav_id"] == "cf2" and r["path"] == "smooth"]
    assert [(float(r["x_m"]), float(r["y_m"])) for r in cf2] == [
        tuple(p) for p in log.paths("cf2")[1]
    ]
    mission = {r["field"]: r["value"] for r in rows(directory, "mission")}
    assert mission["name"] == "known" and mission["uavs.1.id"] == "cf2"
    assert float(mission["uavs.1.start_m.2"]) == 0.6
    assert float(mission["control.min_separation_m"]) == log.mission().control.min_separation_m
    assert mission["seed"] == "3"
