"""``rrtapf fly --sim`` where real firmware, real faults and real operators differ from the
happy path (issue 8): each test reproduces a failure through the real cflib first.

Every flight runs the real mission state machine against the simulated Crazyflies over loopback
UDP; the simulator's ground truth says where each drone ended.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cflib.crazyflie import Crazyflie
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
from realtime_rights import without_cap_sys_nice
from tick_actions import once_from

from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.link.connection import register_driver
from rrtapf_flight.link.uri import parse_uri
from rrtapf_flight.mission import load_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.sim import SimServer

pytestmark = pytest.mark.realtime

REPO = Path(__file__).resolve().parents[1]
SHORT = str(REPO / "tests" / "missions" / "table3-short.yaml")
"""Table III's room with a goal 0.7-1.0 m from the starts: these flights check a reaction, not
the route."""
RRTAPF = str(Path(sys.executable).with_name("rrtapf"))
LOGGED_DOWN_M = 0.1
"""The last ground truth in a log is written as the runner sees the UAV down (its estimate
below 5 cm), a few millimetres before the simulated drone rests on the floor."""


@pytest.fixture(scope="module")
def mission():
    return load_mission(SHORT)


def kinds(log, kind):
    return [e for e in log.events() if e["kind"] == kind]


@pytest.fixture(scope="module")
def ordinary_flight(tmp_path_factory, mission):
    """One flight that five tests read: the drones stand at yaw 0.5 rad, require arming (a Bolt
    or brushless build), and cf1's link was opened and closed by a plain cflib session before
    it. Each of the three conditions used to fail the flight on its own (issue 8); they do not
    interact, so one flight checks them all, and the feed-forward's tracking besides."""
    from rrtapf_flight.sim import CylinderSpec, SimDroneSpec

    root = tmp_path_factory.mktemp("ordinary")
    drones = [SimDroneSpec(start_m=tuple(u.start_m), start_yaw_rad=0.5) for u in mission.uavs]
    obstacles = [
        CylinderSpec(center_m=tuple(o.center_m), radius_m=o.radius_m) for o in mission.obstacles
    ]
    yaws = []
    log_path = root / "ordinary.mcap"
    with SimServer(drones, obstacles, require_arming=True) as sim:
        uri = sim.uris[0]
        register_driver(parse_uri(uri))
        with SyncCrazyflie(uri, cf=Crazyflie(rw_cache=str(root / "cache"))) as scf:
            scf.wait_for_params()

        def watch(tick):
            yaws.extend(t.yaw_rad for t in sim.ground_truth())

        report = fly_mission(
            mission,
            FlightOptions(sim=True, status=False, on_tick=watch, log_path=str(log_path)),
            sim_server=sim,
        )
        crashed = [t.crashed for t in sim.ground_truth()]
    return {"report": report, "log": read_flight_log(log_path), "yaws": yaws, "crashed": crashed}


ordinary = pytest.mark.xdist_group("truth-ordinary-flight")
"""The tests that read :func:`ordinary_flight` run in one test process: one flight for all."""


@ordinary
def test_that_takeoff_works_after_a_plain_cflib_session_closed_the_link(ordinary_flight):
    """cflib's ``close_link`` sends a zero setpoint that keeps the low-level commander's
    priority (firmware ``commander.c``): the high-level takeoff that follows is ignored unless
    the runner hands the commander over first."""
    report = ordinary_flight["report"]
    assert report.outcome == "completed", report.message
    assert set(report.phases.values()) == {"landed"}
    assert not any(ordinary_flight["crashed"])
    handovers = kinds(ordinary_flight["log"], "commander_handover")
    assert {e["uav_id"] for e in handovers} >= {"cf1", "cf2", "cf3"}


@ordinary
def test_that_the_log_says_how_each_link_workers_setpoints_were_released(ordinary_flight):
    """Each link worker's pump asks for ``SCHED_FIFO`` (issue 8, item 5); the log says, per
    worker, what it got (or why not), naming every UAV of it once."""
    events = kinds(ordinary_flight["log"], "setpoint_scheduling")
    named = [uav for e in events for uav in e["message"].split(": ")[0].split(", ")]
    assert sorted(named) == ["cf1", "cf2", "cf3"]
    for event in events:
        after = event["message"].split(": setpoints released under ", 1)[1]
        assert after.startswith(("SCHED_FIFO priority 20", "normal scheduling (SCHED_FIFO 20"))


@ordinary
def test_that_a_drone_that_requires_arming_is_armed_in_preflight(ordinary_flight):
    """Bolt and brushless builds (``CONFIG_MOTORS_REQUIRE_ARMING``) refuse to fly unarmed: the
    high-level commander answers EBUSY and the takeoff never starts."""
    assert ordinary_flight["report"].outcome == "completed", ordinary_flight["report"].message
    arming = [
        r for r in ordinary_flight["log"].messages("/rrtapf/preflight") if r["check"] == "arming"
    ]
    assert len(arming) == 3 and all(r["ok"] for r in arming)
    assert all("arming request answered success=True, armed=True" in r["message"] for r in arming)


@ordinary
def test_that_full_state_feedforward_tracks_the_reference_closely(ordinary_flight):
    """The Mellinger controller uses the velocity and acceleration of a full-state setpoint;
    the PID controller does not (firmware ``position_controller_pid.c``) and lags ~15 cm at
    0.3 m/s. Tracking error here is reference minus ground truth, horizontally."""
    import numpy as np

    assert ordinary_flight["report"].outcome == "completed", ordinary_flight["report"].message
    log = ordinary_flight["log"]
    errors = []
    for uav in ("cf1", "cf2", "cf3"):
        truth = log.truth(uav)
        refs = [r for r in log.messages("/rrtapf/reference") if r["uav_id"] == uav]
        t_ref = np.array([r["log_time_ns"] for r in refs])
        xy_ref = np.array([[r["x_m"], r["y_m"]] for r in refs])
        t_truth = np.asarray(truth.t_ns)
        xy_truth = np.asarray(truth.position_m)[:, :2]
        k = np.clip(np.searchsorted(t_truth, t_ref), 0, len(t_truth) - 1)
        errors.extend(np.hypot(*(xy_ref - xy_truth[k]).T).tolist())
    errors = np.array(errors)
    assert errors.mean() <= 0.04, errors.mean()
    assert np.percentile(errors, 95) <= 0.07, np.percentile(errors, 95)
    controllers = [r for r in log.messages("/rrtapf/preflight") if r["check"] == "controller"]
    assert [r["value"] for r in controllers] == [2, 2, 2]


@ordinary
def test_that_the_runner_holds_each_uavs_yaw_through_its_full_state_quaternion(ordinary_flight):
    """The drones stand at yaw 0.5 rad; the full-state setpoints carry that yaw as their
    orientation, so it holds (a quaternion of the wrong yaw would turn them)."""
    assert ordinary_flight["report"].outcome == "completed", ordinary_flight["report"].message
    yaws = ordinary_flight["yaws"]
    assert yaws and max(abs(y - 0.5) for y in yaws) < 0.05


def _wait_for_phase(log_path: Path, phase: str, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        if log_path.exists():
            try:
                phases = [m["phase"] for m in read_flight_log(log_path).messages("/rrtapf/phase")]
            except Exception:  # noqa: BLE001 - the file is being written
                phases = []
            if phase in phases:
                return
        time.sleep(0.05)
    process.kill()
    pytest.fail(f"the flight never reached the {phase} phase")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_that_a_signal_during_preflight_writes_the_outcome(tmp_path, signum):
    log_path = tmp_path / "preflight-signal.mcap"
    process = subprocess.Popen(
        [RRTAPF, "fly", SHORT, "--sim", "--quiet", "--json", "--log", str(log_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_for_phase(log_path, "preflight", process)
    process.send_signal(signum)
    out, err = process.communicate(timeout=60)
    assert "Traceback" not in err, err
    assert process.returncode == 128 + signum, (process.returncode, out, err)
    outcome = read_flight_log(log_path).outcome()
    assert outcome is not None and outcome["status"] == "interrupted", outcome
    assert "before takeoff" in outcome["message"]


def test_that_a_signal_during_takeoff_is_an_interruption_not_a_failed_takeoff(tmp_path):
    log_path = tmp_path / "takeoff-signal.mcap"
    process = subprocess.Popen(
        [RRTAPF, "fly", SHORT, "--sim", "--quiet", "--json", "--log", str(log_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_for_phase(log_path, "takeoff", process)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=90)
    assert "Traceback" not in err, err
    assert process.returncode == 128 + signal.SIGTERM, (process.returncode, out, err)
    outcome = read_flight_log(log_path).outcome()
    assert outcome["status"] == "interrupted", outcome
    assert outcome["message"].startswith("SIGTERM during takeoff"), outcome
    assert all(u["landed"] for u in outcome["uavs"]), outcome


def test_that_a_uav_landed_en_route_is_not_reported_as_success(tmp_path):
    log_path = tmp_path / "battery.mcap"
    result = subprocess.run(
        [
            RRTAPF,
            "fly",
            SHORT,
            "--sim",
            "--quiet",
            "--json",
            "--log",
            str(log_path),
            "--sim-fault",
            "0:low-battery=3.0@0.5",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 1, result.stdout + result.stderr
    summary = json.loads(result.stdout)
    assert summary["outcome"] == "partial" and not summary["success"], summary
    assert {f["phase"] for f in summary["uavs"].values()} == {"landed"}
    assert summary["crashed"] == []
    log = read_flight_log(log_path)
    assert [e["uav_id"] for e in kinds(log, "sim_fault")] == ["cf1"]  # --sim-fault's index 0
    assert [(e["uav_id"], e["reaction"]) for e in kinds(log, "low_battery")] == [
        ("cf1", "land_uav")
    ]
    for uav in ("cf1", "cf2", "cf3"):
        assert log.truth(uav).position_m[-1][2] < LOGGED_DOWN_M
    cf1 = summary["uavs"]["cf1"]
    assert cf1["phase"] == "landed" and cf1["reached_goal"] is False
    assert cf1["distance_source"] == "estimate"
    assert cf1["truth_distance_to_goal_m"] > 0.3  # --sim: the ground truth beside it
    assert all(summary["uavs"][u]["reached_goal"] for u in ("cf2", "cf3"))
    outcome = log.outcome()
    assert outcome["status"] == "partial"
    assert {u["uav_id"]: u["reached_goal"] for u in outcome["uavs"]} == {
        "cf1": False,
        "cf2": True,
        "cf3": True,
    }


def test_that_the_summary_labels_estimates_and_prints_the_ground_truth(tmp_path):
    """The text summary; the fault on the second UAV (index 1), so that the command line's
    index reaches the UAV it names (the JSON test above faults index 0). Flown without the
    right to real-time scheduling where it can be dropped: the refusal is one line on the
    terminal and one event per link worker, and the flight goes on."""
    log_path = tmp_path / "f.mcap"
    command = [
        RRTAPF,
        "fly",
        SHORT,
        "--sim",
        "--quiet",
        "--log",
        str(log_path),
        "--sim-fault",
        "1:low-battery=3.0@2",
    ]
    refused = without_cap_sys_nice(command)
    result = subprocess.run(refused or command, capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr
    cf2 = next(line for line in result.stdout.splitlines() if line.strip().startswith("cf2"))
    assert "en route" in cf2 and "(estimate" in cf2 and "ground truth" in cf2, cf2
    assert result.stdout.startswith("outcome: partial")
    log = read_flight_log(log_path)
    assert [e["uav_id"] for e in kinds(log, "sim_fault")] == ["cf2"]
    assert [(e["uav_id"], e["reaction"]) for e in kinds(log, "low_battery")] == [
        ("cf2", "land_uav")
    ]
    for uav in ("cf1", "cf2", "cf3"):
        assert log.truth(uav).position_m[-1][2] < LOGGED_DOWN_M
    pumps = [e["message"] for e in kinds(log, "setpoint_scheduling")]
    if refused is None or any("SCHED_FIFO priority 20" in m for m in pumps):
        return  # the right could not be dropped here
    assert pumps and all("normal scheduling (SCHED_FIFO 20 not permitted" in m for m in pumps)
    said = [line for line in result.stderr.splitlines() if "setpoints released under" in line]
    assert len(said) == 1 and said[0].startswith("rrtapf: setpoints released under normal")


def test_that_a_uav_that_lost_its_positioning_comes_down_where_it_is(tmp_path, mission):
    """Its estimate drifts: a landing that tracks it wanders (into a pole, in swarm10). The
    blind UAV descends level with no horizontal position control; the others hold, then go
    on without it."""
    import numpy as np

    from rrtapf_flight.sim import LighthouseLoss

    log_path = tmp_path / "blind.mcap"
    with SimServer.from_mission(mission) as sim:
        inject = once_from(100, lambda: sim.inject(0, LighthouseLoss()))

        report = fly_mission(
            mission,
            FlightOptions(sim=True, status=False, on_tick=inject, log_path=str(log_path)),
            sim_server=sim,
        )
        assert not any(t.crashed for t in sim.ground_truth())
        assert all(t.position_m[2] < 0.05 for t in sim.ground_truth())
    log = read_flight_log(log_path)
    lost = kinds(log, "positioning_lost")
    assert [(e["uav_id"], e["reaction"]) for e in lost] == [("cf1", "land_uav")]
    truth = log.truth("cf1")
    t_ns, position = np.asarray(truth.t_ns), np.asarray(truth.position_m)
    at_loss = position[np.searchsorted(t_ns, lost[0]["log_time_ns"])]
    down = np.nonzero((t_ns > lost[0]["log_time_ns"]) & (position[:, 2] < 0.05))[0][0]
    assert np.hypot(*(position[down, :2] - at_loss[:2])) < 0.15  # straight down, by truth
    descent = [
        r
        for r in log.messages("/rrtapf/setpoint")
        if r["uav_id"] == "cf1" and r["kind"] == "blind_descent"
    ]
    assert descent and descent[-1]["z_m"] < 0.0
    # the motors stop 0.2 s after the commanded floor (table3 2:lighthouse-loss@3: 0.9 s on
    # the floor with the motors on, following the drifting estimate, slid cf3 into a pole)
    assert descent[-1]["z_m"] > -0.5 * 0.2 - 0.5 * 0.02 - 1e-9
    cf1 = report.uavs["cf1"]
    assert cf1.phase == "landed" and not cf1.reached_goal and not cf1.estimate_reliable
    assert report.outcome == "partial"
    assert report.uavs["cf2"].reached_goal and report.uavs["cf3"].reached_goal
    held = [
        r["waiting"]
        for r in log.messages("/rrtapf/reference")
        if r["uav_id"] == "cf2" and r["log_time_ns"] > lost[0]["log_time_ns"]
    ]
    assert held[0] and not all(held)  # held while cf1 came down, then on
    # ... held until it is down (its descent and 0.2 s more), then on: the first tick not held
    # is the tick that saw cf1 on the floor
    (down_at,) = [
        p["log_time_ns"]
        for p in log.messages("/rrtapf/phase")
        if p["uav_id"] == "cf1" and p["phase"] == "landed"
    ]
    until_down = [
        r["waiting"]
        for r in log.messages("/rrtapf/reference")
        if r["uav_id"] == "cf2" and lost[0]["log_time_ns"] < r["log_time_ns"] < down_at
    ]
    # by time, not by ticks (an overloaded machine skips some): its 0.2 m at 0.5 m/s and 0.2 s
    assert down_at - lost[0]["log_time_ns"] > 0.4e9
    assert len(until_down) >= 2 and all(until_down[:-1]), until_down
    assert set(report.phases.values()) == {"landed"}


def test_that_a_uav_going_blind_beside_a_pole_comes_down_with_room_for_its_drift(tmp_path):
    """Rehearsal, swarm10 ``5:lighthouse-loss@6``: the UAV, 16 cm from a pole's surface when
    its positioning went, came straight down on its drifting estimate and touched the pole.
    Going blind within ``safety.blind_room`` of a pole (here Table III with a pole 16 cm from
    cf3's start, blind at the first tick), it now moves, its estimate still fresh, to a spot
    with that room as it comes down."""
    import numpy as np

    from rrtapf_flight.planning.world import World2D
    from rrtapf_flight.sim import LighthouseLoss

    text = (
        Path(SHORT)
        .read_text(encoding="utf-8")
        .replace("obstacles:\n", "obstacles:\n  - {center: [44, 36], radius: 10, height: 150}\n", 1)
    )
    (tmp_path / "pole.yaml").write_text(text, encoding="utf-8")
    mission = load_mission(tmp_path / "pole.yaml")
    world = World2D.from_mission(mission)
    room = mission.safety.blind_room_m
    start = np.array(mission.uavs[2].start_m[:2])
    assert world.clearance(start)[0] == pytest.approx(0.16)
    log_path = tmp_path / "blind-pole.mcap"
    with SimServer.from_mission(mission) as sim:
        inject = once_from(1, lambda: sim.inject(2, LighthouseLoss()))
        fly_mission(
            mission,
            FlightOptions(sim=True, status=False, on_tick=inject, log_path=str(log_path)),
            sim_server=sim,
        )
        truth = sim.ground_truth()
        assert not any(t.crashed for t in truth)
        assert all(t.position_m[2] < 0.05 for t in truth)
        down_room = world.clearance(np.array(truth[2].position_m[:2]))[0]
    log = read_flight_log(log_path)
    descent = [
        (r["x_m"], r["y_m"], r["z_m"])
        for r in log.messages("/rrtapf/setpoint")
        if r["uav_id"] == "cf3" and r["kind"] == "blind_descent"
    ]
    first, last = np.array(descent[0]), np.array(descent[-1])
    assert world.clearance(first[:2])[0] < room - 0.02  # it went blind beside the pole
    assert world.clearance(last[:2])[0] >= room - 1e-9  # and came down with room
    assert np.hypot(*(last[:2] - first[:2])) <= room + 1e-9
    # the move is over by half the way down: nothing slides it along the floor
    moved = [np.hypot(*(np.array(d[:2]) - last[:2])) > 1e-9 for d in descent]
    low = [d[2] < 0.5 * first[2] for d in descent]
    assert not any(m and lo for m, lo in zip(moved, low, strict=True))
    assert down_room > mission.safety.uav_radius_m  # by ground truth: not touching it
    phases = [p for p in log.messages("/rrtapf/phase") if p["uav_id"] == "cf3"]
    assert any("away from the obstacles" in p["message"] for p in phases)


def test_that_a_send_over_a_radio_that_gets_no_ack_blocks_the_caller(mission):
    """The failure the senders exist for: over ``simradio://`` (a Crazyradio's acknowledged
    uplink) cflib's send_packet blocks while the drone does not answer."""
    import threading

    from rrtapf_flight.sim import LinkDrop

    with SimServer.from_mission(mission) as sim:
        uri = sim.uris[0].replace("udp://", "simradio://")
        register_driver(parse_uri(uri))
        with SyncCrazyflie(uri, cf=Crazyflie()) as scf:
            scf.wait_for_params()
            sim.inject(0, LinkDrop(duration_s=0.8))
            sent = []

            def stream():
                for _ in range(5):
                    scf.cf.commander.send_notify_setpoint_stop()
                    sent.append(sim.time_s())

            thread = threading.Thread(target=stream, daemon=True)
            thread.start()
            thread.join(0.5)
            # one frame in flight, one queued (cflib's pings compete for both): then it blocks
            assert len(sent) <= 2, sent
            thread.join(3.0)
            assert len(sent) == 5, "and goes on once the drone answers again"


def test_that_a_stalled_link_does_not_hold_up_the_other_uavs(tmp_path, mission):
    """One UAV's radio stops acknowledging for 0.3 s: its sends block on its own sender
    thread; the others get their setpoints on time all along, and the flight completes."""
    from rrtapf_flight.sim import LinkDrop

    samples, stalled_ns = [], []

    def stall(sim):
        stalled_ns.append(time.monotonic_ns())  # the runner's clock
        sim.inject(0, LinkDrop(duration_s=0.3))

    with SimServer.from_mission(mission) as sim:
        drop = once_from(100, lambda: stall(sim))

        def inject(tick):
            drop(tick)
            if 100 <= tick <= 114:
                samples.append((sim.time_s(), [s["setpoints_received"] for s in sim.stats()]))

        log_path = tmp_path / "stall.mcap"
        report = fly_mission(
            mission,
            FlightOptions(
                sim=True, status=False, on_tick=inject, sim_link="radio", log_path=str(log_path)
            ),
            sim_server=sim,
        )
        arrivals = [np.array(sim.setpoint_arrivals(k)) for k in range(len(mission.uavs))]
    assert report.outcome == "completed", report.message
    (start_s, first), (end_s, last) = samples[0], samples[-1]
    received = [b - a for a, b in zip(first, last, strict=True)]
    assert received[0] <= 2, received  # the stalled drone heard (almost) nothing
    # the others heard the loop all along: no gap between two of their setpoints' arrivals
    # near the 0.3 s a hold-up would leave (one setpoint replaced by the next: 40 ms)
    for k in range(1, len(mission.uavs)):
        seen = arrivals[k][(arrivals[k] >= start_s - 0.05) & (arrivals[k] <= end_s + 0.05)]
        assert len(seen) > 5 and np.diff(seen).max() < 0.1, (k, np.diff(seen))
    log = read_flight_log(log_path)
    blocked = kinds(log, "send_blocked")
    # cf1's stall is reported once (one report per stall): the report comes 0.1 s into it,
    # and another could come only 0.1 s after the link is back (0.4 s); on a loaded machine
    # a radio may wait 0.1 s for an acknowledgement at another time, which is reported too
    assert stalled_ns, "the stall was not injected"
    stall_log_ns = stalled_ns[0] + log.run_info["log_time_offset_ns"]
    during = [
        e["uav_id"]
        for e in blocked
        if stall_log_ns <= e["log_time_ns"] <= stall_log_ns + 350_000_000
    ]
    assert during.count("cf1") == 1, blocked
