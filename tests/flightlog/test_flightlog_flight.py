"""A real ``--sim`` flight's log, as other tools read it: JSON-Schema, one clock, Foxglove's 3-D
scene (decoded with protobuf from the schemas in the file), and the live view over WebSocket."""

from __future__ import annotations

import io
import json
import socket
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from jsonschema import Draft202012Validator
from mcap.reader import make_reader

from rrtapf_flight.bench.live import FoxgloveViewer, free_port
from rrtapf_flight.flightlog import CHANNELS, read_flight_log
from rrtapf_flight.flightlog import scene as sc
from rrtapf_flight.flightlog.layout import foxglove_layout, layout_topics
from rrtapf_flight.flightlog.writer import path_length_m
from rrtapf_flight.mission import load_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.sim import SimServer

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("flightlog-flight")]

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    # Table III's room with a goal 0.7-1.0 m away: every kind of message, in half the time
    mission = load_mission(str(REPO / "tests" / "missions" / "table3-short.yaml"))
    path = tmp_path_factory.mktemp("flight") / "table3-short.mcap"
    port = free_port()
    viewer = FoxgloveViewer(port)
    started_ns = time.time_ns()
    status = io.StringIO()
    with SimServer.from_mission(mission) as sim:
        report = fly_mission(
            mission,
            FlightOptions(sim=True, status=True, log_path=str(path), live=("127.0.0.1", port)),
            sim_server=sim,
            stream=status,
        )
    ended_ns = time.time_ns()
    viewer.close()
    return {
        "path": path,
        "report": report,
        "viewer": viewer,
        "mission": mission,
        "status": status.getvalue(),
        "started_ns": started_ns,
        "ended_ns": ended_ns,
    }


def _messages(path: Path):
    with open(path, "rb") as f:
        yield from make_reader(f).iter_messages(log_time_order=False)


def test_that_every_message_of_a_real_flight_validates_against_its_channels_schema(flight):
    validators: dict[str, Draft202012Validator] = {}
    counted: dict[str, int] = {}
    for schema, channel, message in _messages(flight["path"]):
        if schema.encoding != "jsonschema":
            continue
        validator = validators.get(channel.topic)
        if validator is None:
            validator = validators[channel.topic] = Draft202012Validator(json.loads(schema.data))
            Draft202012Validator.check_schema(validator.schema)
        errors = [e.message for e in validator.iter_errors(json.loads(message.data))]
        assert not errors, (channel.topic, errors[:3], message.data[:300])
        counted[channel.topic] = counted.get(channel.topic, 0) + 1
    for topic in (
        "/rrtapf/mission",
        "/rrtapf/plan",
        "/rrtapf/pose",
        "/rrtapf/reference",
        "/rrtapf/link_stats",
        "/rrtapf/phase",
        "/rrtapf/outcome",
        "/rrtapf/event",
    ):
        assert counted.get(topic, 0) > 0, topic
    assert set(counted) <= {c.topic for c in CHANNELS}


def test_that_log_times_are_one_unix_epoch_clock_written_in_order(flight):
    times = [message.log_time for _, _, message in _messages(flight["path"])]
    assert times == sorted(times)
    # every record, the mission and the plans included, lies within the flight's wall time
    assert flight["started_ns"] <= times[0] and times[-1] <= flight["ended_ns"]
    log = read_flight_log(flight["path"])
    info = log.run_info
    assert info["host"] == socket.gethostname()
    started = datetime.fromisoformat(info["start_time_utc"])
    assert abs(started.timestamp() * 1e9 - info["start_unix_ns"]) < 1e6
    assert flight["started_ns"] <= info["start_unix_ns"] <= times[0]
    mission_t = log.messages("/rrtapf/mission")[0]["log_time_ns"]
    assert mission_t >= info["start_unix_ns"]
    # a pose's log time is its receive time: the tick input's receive times are on the same clock
    ticks = log.tick_inputs()
    used = ticks.pose_receive_ns[ticks.pose_receive_ns >= 0]
    assert used.min() >= times[0] and used.max() <= times[-1]


def test_that_the_plan_records_carry_their_path_lengths(flight):
    log = read_flight_log(flight["path"])
    for uav in flight["mission"].uavs:
        plan = log.plans()[uav.id]
        raw, smooth = log.paths(uav.id)
        assert plan["raw_length_m"] == pytest.approx(path_length_m(raw), rel=1e-9)
        assert plan["smooth_length_m"] == pytest.approx(path_length_m(smooth), rel=1e-9)
        assert plan["smooth_length_m"] > 0.5


def _decoder(schema):
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for proto in files.file:
        pool.Add(proto)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_that_the_3d_scene_is_in_foxglove_well_known_schemas_with_frames_for_every_uav(flight):
    decoders = {}
    scene: dict[str, list] = {}
    for schema, channel, message in _messages(flight["path"]):
        if schema.encoding != "protobuf":
            continue
        assert schema.name in ("foxglove.SceneUpdate", "foxglove.FrameTransforms")
        if channel.topic not in decoders:
            decoders[channel.topic] = _decoder(schema)
        scene.setdefault(channel.topic, []).append(decoders[channel.topic].FromString(message.data))
    mission = flight["mission"]
    ids = [u.id for u in mission.uavs]
    static = scene[sc.STATIC][0]  # sent again, unchanged, when the live viewer subscribed
    assert all(update == static for update in scene[sc.STATIC])
    entities = {e.id: e for e in static.entities}
    assert {"flight_zone", "safe_zone", "goal"} <= set(entities)
    cylinders = [e.cylinders[0] for k, e in entities.items() if k.startswith("obstacle/")]
    assert sorted(round(c.size.x / 2, 6) for c in cylinders) == sorted(
        round(o.radius_m, 6) for o in mission.obstacles
    )
    assert {c.pose.position.x for c in cylinders} == {o.center_m[0] for o in mission.obstacles}
    paths = {e.id: e for update in scene[sc.PATHS] for e in update.entities}
    log = read_flight_log(flight["path"])
    for uav in mission.uavs:
        smooth_line = paths[f"path/{uav.id}"].lines[-1]
        _, smooth = log.paths(uav.id)
        assert len(smooth_line.points) == len(smooth)
        assert smooth_line.points[0].z == pytest.approx(uav.start_m[2])
    frames = {t.child_frame_id for update in scene[sc.TF] for t in update.transforms}
    assert frames >= {*ids, *(f"{i}/reference" for i in ids), *(f"{i}/truth" for i in ids)}
    assert all(t.parent_frame_id == "world" for u in scene[sc.TF] for t in u.transforms)
    # the last estimated frame of each UAV is its last logged pose
    last = {t.child_frame_id: t for update in scene[sc.TF] for t in update.transforms}
    for uav_id in ids:
        pose = log.poses(uav_id)
        seen = np.array([last[uav_id].translation.x, last[uav_id].translation.y])
        assert np.min(np.linalg.norm(pose.position_m[-10:, :2] - seen, axis=1)) < 1e-9
    arrows = [e for update in scene[sc.FORCES] for e in update.entities]
    assert {e.frame_id for e in arrows} == set(ids) and any(e.arrows for e in arrows)
    bodies = {e.frame_id for update in scene[sc.UAVS] for e in update.entities}
    assert bodies == set(ids)


def test_that_a_live_viewer_receives_poses_and_the_scene_while_the_mission_flies(flight):
    viewer = flight["viewer"]
    assert viewer.server_name == "rrtapf-flight"
    report = flight["report"]
    assert report.outcome == "completed", report.message
    counts = viewer.counts
    assert counts.get("/rrtapf/pose", 0) > 300  # 3 UAVs at 100 Hz over a 4-5 s navigation
    assert counts.get("/tf", 0) > 100
    assert counts.get(sc.STATIC, 0) >= 1  # sent again when the late viewer subscribed
    assert counts.get(sc.PATHS, 0) >= 3
    log = read_flight_log(flight["path"])
    (event,) = [e for e in log.events() if e["kind"] == "live_view"]
    assert f":{viewer.port}" in event["message"]


def test_that_a_live_viewer_receives_the_last_records_of_the_flight_too(flight):
    """The outcome and the last phases (landed) are written after the landing, when the flight
    ends: the server must not stop before they reach a viewer that is still connected."""
    counts = flight["viewer"].counts
    log = read_flight_log(flight["path"])
    assert counts.get("/rrtapf/outcome", 0) == 1
    landed = [p for p in log.messages("/rrtapf/phase") if p["phase"] == "landed"]
    assert len(landed) == len(flight["mission"].uavs)
    # every phase from the first the viewer could have heard (navigation) to the last
    phases = log.messages("/rrtapf/phase")
    first = next(i for i, p in enumerate(phases) if p["phase"] == "navigate")
    assert counts.get("/rrtapf/phase", 0) >= len(phases) - first


def test_that_the_shipped_foxglove_layout_is_generated_and_names_topics_the_log_has(flight):
    shipped = (REPO / "docs" / "foxglove-layout.json").read_text(encoding="utf-8")
    ids = [u.id for u in flight["mission"].uavs]
    assert json.loads(shipped) == json.loads(foxglove_layout(ids)), (
        "regenerate with: python tools/foxglove_layout.py -o docs/foxglove-layout.json"
    )
    with open(flight["path"], "rb") as f:
        in_log = {c.topic for c in make_reader(f).get_summary().channels.values()}
    named = layout_topics(shipped)
    assert {"/rrtapf/pose", "/rrtapf/reference", sc.STATIC, sc.PATHS} <= named
    # tracked obstacles only exist in missions that have them (Table III has none)
    assert named - {sc.OBSTACLES} <= in_log
    plotted = str(json.loads(shipped))
    assert all(f'/rrtapf/pose{{uav_id=="{uav_id}"}}.x_m' in plotted for uav_id in ids)


def test_that_the_live_status_says_every_phase_of_the_flight_in_order(flight):
    lines = flight["status"].splitlines()
    said = [line for line in lines if line.startswith("rrtapf: ")]
    swarm = [
        line
        for line in said
        if line.split(": ", 1)[1]
        in ("planning", "connecting", "preflight checks", "taking off", "navigating", "landing")
    ]
    assert swarm == [
        "rrtapf: planning",
        "rrtapf: connecting",
        "rrtapf: preflight checks",
        "rrtapf: taking off",
        "rrtapf: navigating",
        "rrtapf: landing",
    ]
    for uav in flight["mission"].uavs:
        assert any(line.startswith(f"rrtapf: {uav.id} landed") for line in said), said
    navigating = [line for line in lines if line.startswith("t ")]
    assert navigating and all("no pose" not in line for line in navigating)
