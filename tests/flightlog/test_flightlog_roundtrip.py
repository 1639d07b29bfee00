"""Writing a flight log and reading it back gives what was written, channel by channel."""

from __future__ import annotations

import json
import math
import threading
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from flightlog_sample import RUN_INFO, small_mission, write_sample

from rrtapf_flight.apf.forces import ApfForces
from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import (
    CHANNELS,
    FORMAT_VERSION,
    ChannelSpec,
    FlightLogWriter,
    codec,
    default_log_path,
    read_flight_log,
)
from rrtapf_flight.flightlog.channels import BY_TOPIC
from rrtapf_flight.flightlog.codec import dataclass_to_dict, decode, encode
from rrtapf_flight.mission import load_mission
from rrtapf_flight.planning.plan import plan_mission
from rrtapf_flight.runner.monitors import MonitorEvent

REPO = Path(__file__).resolve().parents[2]


def test_that_every_channel_reads_back_what_was_written(sample_log):
    path, expected = sample_log
    log = read_flight_log(path)
    assert set(expected) == {c.topic for c in CHANNELS}, "the sample must cover every channel"
    for topic, want in expected.items():
        got = log.messages(topic)
        if topic == "/rrtapf/mission":
            got = [{**m, "mission": None} for m in got]
        assert got == want, topic


def test_that_the_header_facts_read_back(sample_log):
    path, _ = sample_log
    log = read_flight_log(path)
    assert log.truncated is False
    assert log.format_version == FORMAT_VERSION
    assert log.run_info == RUN_INFO
    assert set(log.channels()) == {c.topic for c in CHANNELS}  # each before its first message
    assert log.time_range_ns() == (10, 2_000_000_003)


def test_that_the_mission_rebuilds_equal_to_the_one_written_including_infinite_bounds(sample_log):
    path, _ = sample_log
    log = read_flight_log(path)
    assert math.isinf(small_mission().zone.z_max_m)
    assert log.mission() == small_mission()
    assert log.seed == 9
    assert log.uav_ids() == ["cf1", "cf2"]


def test_that_the_table3_mission_as_loaded_round_trips(tmp_path):
    mission = load_mission(str(REPO / "missions" / "table3.yaml"))
    path = tmp_path / "t3.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        log.mission(mission, seed=mission.seed)
    assert read_flight_log(path).mission() == mission


def test_that_a_mission_recorded_before_a_control_law_existed_reruns_without_it(tmp_path):
    """A log recorded before the braking caps (``control.moving_obstacle_brake``,
    ``fixed_obstacle_brake``) or the feed-forward's low-pass (``accel_feedforward_smoothing``)
    existed has no such field: the flight ran without them, so its rebuilt mission has them
    off, not at today's defaults (``replay --rerun`` would otherwise diverge from the flight it
    re-runs). A log that records them keeps what it records."""
    mission = load_mission(str(REPO / "missions" / "table3.yaml"))
    older = dataclass_to_dict(mission)
    for name in (
        "moving_obstacle_brake_mps2",
        "fixed_obstacle_brake_mps2",
        "accel_feedforward_smoothing_s",
    ):
        del older["control"][name]
    path = tmp_path / "older.mcap"
    with FlightLogWriter(path, run_info=RUN_INFO) as log:
        log.mission(older, seed=1)
    control = read_flight_log(path).mission().control
    assert control.moving_obstacle_brake_mps2 == 0.0
    assert control.fixed_obstacle_brake_mps2 == 0.0
    assert control.accel_feedforward_smoothing_s == 0.0
    assert control.max_speed_mps == mission.control.max_speed_mps  # the rest as recorded
    path = tmp_path / "today.mcap"
    with FlightLogWriter(path, run_info=RUN_INFO) as log:
        log.mission(mission, seed=1)
    assert read_flight_log(path).mission().control == mission.control


def test_that_a_mission_recorded_with_a_field_this_version_dropped_still_rebuilds(tmp_path):
    """Logs from before 2026-12-17 record ``control.spin_wait_s`` (a busy wait before each
    deadline, since removed): their mission must still rebuild, for replay and its re-run."""
    mission = load_mission(str(REPO / "missions" / "table3.yaml"))
    older = dataclass_to_dict(mission)
    older["control"]["spin_wait_s"] = 0.002
    path = tmp_path / "older.mcap"
    with FlightLogWriter(path, run_info=RUN_INFO) as log:
        log.mission(older, seed=1)
    assert read_flight_log(path).mission().control == mission.control


def test_that_planned_paths_of_the_table3_mission_round_trip_exactly(tmp_path):
    mission = load_mission(str(REPO / "missions" / "table3.yaml"))
    plans = plan_mission(mission, seed=1)
    path = tmp_path / "plans.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        for plan in plans:
            log.uav_plan(plan)
    flight = read_flight_log(path)
    for plan in plans:
        raw, smooth = flight.paths(plan.uav_id)
        np.testing.assert_array_equal(raw, plan.raw_path_m)
        np.testing.assert_array_equal(smooth, plan.smooth_path_m)
        recorded = flight.plans()[plan.uav_id]
        assert recorded["status"] == plan.status.value
        assert recorded["nodes"] == len(plan.nodes_m)
        assert recorded["smooth_length_m"] == plan.smooth_length_m


def test_that_a_path_that_is_not_k_by_2_is_refused(tmp_path):
    with FlightLogWriter(tmp_path / "p.mcap", run_info={}) as log, pytest.raises(ValueError):
        log.plan("cf1", np.zeros((3, 3)), np.zeros((3, 2)))


def test_that_pose_tracks_come_out_as_arrays_per_uav(sample_log):
    path, _ = sample_log
    track = read_flight_log(path).poses("cf2")
    assert track.position_m.shape == (3, 3)
    np.testing.assert_allclose(track.position_m[:, 0], [1.0, 1.1, 1.2])
    np.testing.assert_array_equal(track.t_ns, [999_999_995, 1_019_999_995, 1_039_999_995])
    np.testing.assert_array_equal(track.estimator_ts_ms, [100, 101, 102])
    assert track.velocity_mps.shape == (3, 3)
    assert track.yaw_rad.tolist() == [0.5, 0.5, 0.5]


def test_that_truth_and_columns_select_one_uav(sample_log):
    path, _ = sample_log
    log = read_flight_log(path)
    assert log.truth("cf1").crashed.tolist() == [False, False, False]
    assert log.truth("cf2").position_m.shape == (0, 3)
    cols = log.columns("/rrtapf/setpoint", ["tick", "x_m", "clamped"], uav_id="cf1")
    assert cols["tick"].tolist() == [0, 1, 2]
    assert cols["clamped"].tolist() == [True, True, True]
    loop = log.columns("/rrtapf/loop", ["max_pose_age_s", "overrun"])
    assert np.isnan(loop["max_pose_age_s"]).all()
    assert loop["overrun"].tolist() == [False, False, True]


def test_that_apf_forces_are_logged_per_component_and_read_back_as_arrays(tmp_path):
    rng = np.random.default_rng(3)
    parts = {
        name: rng.normal(size=(3, 2))
        for name in (
            "total",
            "attractive",
            "repulsive_obstacles",
            "repulsive_robots",
            "perturbation",
        )
    }
    forces = ApfForces(
        **parts, unperturbed_norm=rng.uniform(size=3), at_equilibrium=np.array([True, False, False])
    )
    path = tmp_path / "f.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        log.apf_forces(100, 0, ["a", "b", "c"], forces)
        log.apf_forces(200, 1, ["a", "b", "c"], forces)
    flight = read_flight_log(path)
    for name, value in parts.items():
        series = flight.force_series(name)
        assert series.shape == (2, 3, 2)
        np.testing.assert_array_equal(series[1], value)
    (msg, _) = flight.messages("/rrtapf/forces")
    assert msg["equilibrium"] == [True, False, False]
    assert msg["unperturbed_norm"] == forces.unperturbed_norm.tolist()
    with pytest.raises(KeyError):
        flight.force_series("magnetic")


def test_that_a_missing_force_component_reads_as_nan(sample_log):
    path, _ = sample_log
    series = read_flight_log(path).force_series("perturbation")
    assert series.shape == (3, 2, 2)
    assert np.isnan(series).all()


def test_that_tick_inputs_come_out_as_arrays_over_ticks_and_uavs(sample_log):
    path, _ = sample_log
    ticks = read_flight_log(path).tick_inputs()
    assert ticks.uav_ids == ["cf1", "cf2"]
    assert ticks.tick.tolist() == [0, 1, 2]
    assert ticks.position_m.shape == (3, 2, 3)
    np.testing.assert_allclose(ticks.position_m[2, 1], [1.2, 0.2, 0.3])
    assert ticks.active.tolist() == [[True, True], [True, True], [True, False]]
    assert ticks.present.tolist() == [[True, True], [True, False], [True, False]]
    assert (ticks.t_ns[:, None] - ticks.pose_receive_ns == 5).all()


def test_that_a_tick_with_no_pose_yet_reads_as_minus_one(tmp_path):
    path = tmp_path / "t.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        log.tick_input(
            9,
            0,
            ["a", "b"],
            np.zeros((2, 3)),
            np.zeros((2, 3)),
            [0.0, 0.0],
            [5, None],
            [1, None],
            [True, False],
        )
    ticks = read_flight_log(path).tick_inputs()
    assert ticks.pose_receive_ns.tolist() == [[5, -1]]
    assert ticks.estimator_ts_ms.tolist() == [[1, -1]]


def test_that_monitor_events_are_logged_in_order(tmp_path):
    path = tmp_path / "e.mcap"
    events = [
        MonitorEvent("separation", None, "cf1-cf2 0.12 m < 0.15 m", "land_all"),
        MonitorEvent("low_battery", "cf2", "3.1 V < 3.2 V", "land_uav"),
    ]
    with FlightLogWriter(path, run_info={}) as log:
        for k, event in enumerate(events):
            log.monitor_event(100 + k, event)
    got = read_flight_log(path).events()
    assert [(e["kind"], e["uav_id"], e["reaction"]) for e in got] == [
        ("separation", None, "land_all"),
        ("low_battery", "cf2", "land_uav"),
    ]


def test_that_the_convenience_accessors_give_plans_events_and_outcome(sample_log):
    path, _ = sample_log
    log = read_flight_log(path)
    assert list(log.plans()) == ["cf1"]
    assert [e["kind"] for e in log.events()] == ["stale_pose_land"]
    assert log.outcome()["status"] == "success"


def test_that_an_unknown_channel_name_is_a_key_error(sample_log):
    path, _ = sample_log
    with pytest.raises(KeyError):
        read_flight_log(path).messages("/rrtapf/nope")


def test_that_writing_an_unknown_channel_or_after_close_raises_flight_log_error(tmp_path):
    log = FlightLogWriter(tmp_path / "a.mcap", run_info={})
    with pytest.raises(FlightLogError, match="no channel"):
        log.write("/rrtapf/nope", 0, {})
    log.close()
    log.close()  # idempotent
    with pytest.raises(FlightLogError, match="after close"):
        log.pose(0, "cf1", 0, 0, 0, 0, 0, 0, 0, 0)


def test_that_the_writer_creates_missing_parent_directories(tmp_path):
    path = tmp_path / "logs" / "2026" / "run.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        log.phase("connect", t_ns=1)
    assert read_flight_log(path).messages("/rrtapf/phase")[0]["phase"] == "connect"


def test_that_the_default_log_path_is_under_logs_with_a_safe_name_and_the_utc_start():
    started = datetime(2026, 12, 13, 5, 6, 7, tzinfo=timezone.utc)
    assert default_log_path("table3", started) == Path("logs/table3-20261213-050607.mcap")
    assert default_log_path("../a b/c", started, "out").name == "a_b_c-20261213-050607.mcap"


def test_that_an_uncreatable_log_is_a_flight_log_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(FlightLogError, match="cannot create"):
        FlightLogWriter(blocker / "run.mcap", run_info={})


def test_that_the_context_manager_finalises_the_log_when_the_body_raises(tmp_path):
    path = tmp_path / "boom.mcap"
    with pytest.raises(RuntimeError), FlightLogWriter(path, run_info={}) as log:
        log.phase("navigate", t_ns=5)
        raise RuntimeError("exception in the runner")
    log = read_flight_log(path)
    assert log.truncated is False
    assert log.message_count("/rrtapf/phase") == 1


def test_that_untimed_records_take_the_injected_clock_or_the_latest_log_time(tmp_path):
    path = tmp_path / "clock.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        log.pose(500, "cf1", 0, 0, 0, 0, 0, 0, 0, 0)
        log.phase("land")
    assert read_flight_log(path).messages("/rrtapf/phase")[0]["log_time_ns"] == 500
    with FlightLogWriter(path, run_info={}, clock_ns=lambda: 777) as log:
        log.phase("land")
    assert read_flight_log(path).messages("/rrtapf/phase")[0]["log_time_ns"] == 777


def test_that_negative_log_times_are_refused(tmp_path):
    with (
        FlightLogWriter(tmp_path / "n.mcap", run_info={}) as log,
        pytest.raises(FlightLogError, match="negative"),
    ):
        log.loop(-1, 0, 0.02, 0.0, False)


def test_that_non_finite_floats_are_valid_json_and_round_trip():
    payload = {"a": [1.0, float("inf"), -math.inf], "b": {"c": float("nan")}, "d": np.float32(2)}
    data = encode(payload)
    json.loads(data, parse_constant=lambda name: pytest.fail(f"invalid JSON token {name}"))
    back = decode(data)
    assert back["a"] == [1.0, math.inf, -math.inf]
    assert math.isnan(back["b"]["c"])
    assert back["d"] == 2.0


def test_that_the_fast_encoder_writes_the_same_bytes_as_the_public_json_encoder(
    sample_log, monkeypatch
):
    path, _ = sample_log
    log = read_flight_log(path)
    payloads = [
        {k: v for k, v in m.items() if k != "log_time_ns"}
        for spec in CHANNELS
        for m in log.messages(spec.topic)
    ]
    payloads.append({"n": np.arange(3), "f": np.float32(0.5), "s": "caf\u00e9", "i": -math.inf})
    fast = [encode(p) for p in payloads]
    monkeypatch.setattr(codec, "_fast_encode", None)
    assert [encode(p) for p in payloads] == fast


def test_that_a_nan_pose_is_logged_and_reads_back_as_nan(tmp_path):
    path = tmp_path / "nan.mcap"
    with FlightLogWriter(path, run_info={}) as log:
        log.pose(1, "cf1", math.nan, 0.5, math.inf, 0, 0, 0, 0, 7)
    track = read_flight_log(path).poses("cf1")
    assert np.isnan(track.position_m[0, 0])
    assert track.position_m[0, 1] == 0.5
    assert track.position_m[0, 2] == math.inf


def test_that_floats_round_trip_bit_for_bit():
    values = np.random.default_rng(1).normal(size=200).astype(np.float32).astype(float)
    assert decode(encode({"v": values}))["v"] == values.tolist()


def test_that_poses_written_from_many_threads_are_all_there_in_order_per_uav(tmp_path):
    path = tmp_path / "threads.mcap"

    def callback_thread(log: FlightLogWriter, uav: str) -> None:
        for k in range(500):
            log.pose(k, uav, float(k), 0, 0, 0, 0, 0, 0, k)

    with FlightLogWriter(path, run_info={}) as log:
        threads = [threading.Thread(target=callback_thread, args=(log, f"cf{i}")) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    log = read_flight_log(path)
    assert log.message_count("/rrtapf/pose") == 2000
    for i in range(4):
        assert log.poses(f"cf{i}").estimator_ts_ms.tolist() == list(range(500))


def _check(value: Any, schema: dict[str, Any], where: str, none_ok: bool) -> None:
    """Check a decoded value against a channel's JSON-schema; ``none_ok``: null allowed here."""
    if value is None:
        assert none_ok, f"{where}: null where the table does not allow it"
        return
    kind = schema["type"]
    types = {
        "number": (int, float),
        "integer": int,
        "string": str,
        "boolean": bool,
        "object": dict,
        "array": list,
    }
    assert isinstance(value, types[kind]), f"{where}: {value!r} is not {kind}"
    if kind in ("number", "integer"):
        assert not isinstance(value, bool), f"{where}: {value!r} is not {kind}"
    if kind == "string" and "enum" in schema:
        assert value in schema["enum"], where
    if kind == "array":
        for i, item in enumerate(value):
            _check(item, schema["items"], f"{where}[{i}]", none_ok)
    if kind == "object":
        assert set(schema.get("required", [])) <= set(value), f"{where}: missing fields"
        if not schema.get("additionalProperties", False):
            assert set(value) <= set(schema["properties"]), f"{where}: unknown fields"
        for name, sub in schema["properties"].items():
            if name in value:
                _check(value[name], sub, f"{where}.{name}", none_ok)


def _check_message(spec: ChannelSpec, msg: dict[str, Any]) -> None:
    payload = {k: v for k, v in msg.items() if k != "log_time_ns"}
    assert set(payload) == set(spec.field_names()), spec.topic
    schema = json.loads(spec.json_schema())
    for field in spec.fields:
        where = f"{spec.topic}.{field.name}"
        value = payload[field.name]
        if value is None:
            assert field.type.endswith("|null"), f"{where}: null"
            continue
        # Inside arrays, items may be null where the item type says so; inside the mission,
        # an X | None field may be null.
        none_inside = "|null[]" in field.type or field.type == "mission"
        _check(value, schema["properties"][field.name], where, none_inside)


def test_that_every_message_written_matches_its_channel_schema(sample_log):
    path, _ = sample_log
    log = read_flight_log(path)
    for spec in CHANNELS:
        for msg in log.messages(spec.topic):
            _check_message(spec, msg)


def test_that_the_schema_check_rejects_wrong_payloads():
    pose = BY_TOPIC["/rrtapf/pose"]
    good = {
        "uav_id": "cf1",
        "x_m": 1.0,
        "y_m": 0.0,
        "z_m": 0.0,
        "vx_mps": 0.0,
        "vy_mps": 0.0,
        "vz_mps": 0.0,
        "yaw_rad": 0.0,
        "estimator_ts_ms": 5,
    }
    _check_message(pose, good)
    for bad in (
        {**good, "x_m": "one"},
        {**good, "x_m": None},
        {**good, "estimator_ts_ms": 1.5},
        {**good, "extra": 1},
    ):
        with pytest.raises(AssertionError):
            _check_message(pose, bad)


def _foxglove_readable(schema: dict[str, Any], where: str) -> None:
    """The rules of Foxglove's JSON-schema reader (mcap-support parseJsonSchema): every
    property has one ``type``; objects have ``properties``; array items are scalars or objects."""
    assert schema.get("type") == "object", where
    assert isinstance(schema.get("properties"), dict), f"{where}: object without properties"
    scalars = {"boolean", "string", "number", "integer"}
    for name, prop in schema["properties"].items():
        at = f"{where}.{name}"
        assert "anyOf" not in prop and "oneOf" not in prop, at
        kind = prop.get("type")
        assert kind in scalars | {"object", "array"}, f"{at}: type {kind!r}"
        if kind == "object":
            _foxglove_readable(prop, at)
        if kind == "array":
            item = prop["items"]
            assert item.get("type") in scalars | {"object"}, f"{at}: items {item.get('type')!r}"
            if item["type"] == "object":
                _foxglove_readable(item, f"{at}[]")


def test_that_every_channel_schema_is_readable_by_foxglove():
    for spec in CHANNELS:
        _foxglove_readable(json.loads(spec.json_schema()), spec.topic)


def test_that_the_foxglove_rules_reject_what_foxglove_cannot_read():
    nested = {"type": "object", "properties": {"p": {"type": "array", "items": {"type": "array"}}}}
    nullable = {"type": "object", "properties": {"v": {"anyOf": [{"type": "number"}]}}}
    bare = {"type": "object", "properties": {"o": {"type": "object"}}}
    for schema in (nested, nullable, bare):
        with pytest.raises(AssertionError):
            _foxglove_readable(schema, "x")


def test_that_the_mission_payload_is_the_dataclass_dict(tmp_path):
    path = tmp_path / "m.mcap"
    write_sample(path)
    recorded = read_flight_log(path).mission_dict
    expected = dataclass_to_dict(small_mission())
    assert recorded["zone"]["z_max_m"] == math.inf
    assert recorded == expected


def test_that_a_lost_uavs_nan_position_reads_back_and_its_message_still_validates(tmp_path):
    from jsonschema import Draft202012Validator
    from mcap.reader import make_reader

    path = tmp_path / "lost.mcap"
    pos = np.array([[0.5, 0.6, 0.7], [np.nan, np.nan, 0.4]])
    with FlightLogWriter(path, run_info={}) as log:
        log.tick_input(
            5,
            0,
            ["cf1", "cf2"],
            pos,
            np.zeros((2, 3)),
            np.array([0.0, np.inf]),
            [1, None],
            [7, None],
            [True, False],
        )
        log.pose(6, "cf1", math.nan, 0.5, 0.3, 0, 0, 0, 0, 7)
    ticks = read_flight_log(path).tick_inputs()
    np.testing.assert_array_equal(ticks.position_m[0], pos)
    assert ticks.yaw_rad[0, 1] == math.inf
    assert math.isnan(read_flight_log(path).poses("cf1").position_m[0, 0])
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            body = json.loads(message.data)
            assert "$float" not in message.data.decode()
            if channel.topic == "/rrtapf/tick":
                Draft202012Validator(json.loads(schema.data)).validate(body)
                assert {"field": "x_m", "index": 1, "value": "nan"} in body["nonfinite"]
                assert body["x_m"] == [0.5, 0.0]


ENCODER_CASES = [
    {"x_m": 0.1, "n": 3, "ok": True, "s": "plain"},
    {"f": [1e-05, 1e16, -0.0, 1e300, 123456789.123, 5e-324]},  # exponents written either way
    {"a": np.arange(6.0).reshape(3, 2)[:, 1], "i": np.int64(7), "b": np.bool_(True)},  # a view
    {"s": "caf\u00e9 \u2713", "k": "null"},  # non-ASCII; a string holding "null"
    {"big": 2**70, "xs": [None, 1.0]},  # beyond 64 bits; a None inside a list
    {"nan": math.nan, "arr": np.array([1.0, math.inf, 2.0]), "z": None},
    {"nested": {"inf": math.inf, "list": [1, {"neg": -math.inf}]}},
]


@pytest.mark.parametrize("payload", ENCODER_CASES)
def test_that_orjson_and_the_standard_encoder_give_the_same_values(payload, monkeypatch):
    """encode tries orjson first and falls back to the standard encoder (non-finite floats,
    integers beyond 64 bits): both read back to the same message."""
    fast = decode(encode(payload))
    import rrtapf_flight.flightlog.codec as codec

    def refuse(*_args, **_kwargs):
        raise TypeError("orjson switched off for the comparison")

    monkeypatch.setattr(codec.orjson, "dumps", refuse)
    standard = decode(encode(payload))
    written = {k: v for k, v in payload.items() if v is not None}  # a None field is left out
    expected = json.dumps(written, sort_keys=True, default=codec._plain)  # NaN, Infinity kept
    assert json.dumps(fast, sort_keys=True) == json.dumps(standard, sort_keys=True) == expected
