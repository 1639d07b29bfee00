"""``rrtapf fly --sim``: the Table III mission and every safety monitor, through real cflib.

The README's flight is Table III itself; the monitors' flights use Table III's room with a goal
0.7-1.0 m from the starts (``tests/missions/table3-short.yaml``): they check a reaction, not the
route.

Each flight runs the real mission state machine against the simulated Crazyflies over loopback
UDP; faults are injected into the simulator mid-flight (at a navigation tick) and the test
checks what the runner did, what the flight log says, and where the simulator's ground truth
left each drone.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from tick_actions import once_from

from rrtapf_flight.errors import LinkError, PreflightError
from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.flightlog.mcapfile import DEFAULT_REORDER_WINDOW_NS, RELEASE_PERIOD_NS
from rrtapf_flight.flightlog.writer import DEFAULT_FLUSH_PERIOD_NS
from rrtapf_flight.mission import load_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.sim import LinkDrop, LowBattery, PacketLoss, SimServer

pytestmark = pytest.mark.realtime

REPO = Path(__file__).resolve().parents[1]
TABLE3 = str(REPO / "missions" / "table3.yaml")
SHORT = str(REPO / "tests" / "missions" / "table3-short.yaml")
RRTAPF = str(Path(sys.executable).with_name("rrtapf"))
FAULT_TICK = 100  # 2 s into the navigation
LOGGED_DOWN_M = 0.1
"""The last ground truth in a log is written as the runner sees the UAV down (its estimate
below 5 cm), a few millimetres before the simulated drone rests on the floor."""


@pytest.fixture(scope="module")
def mission():
    return load_mission(SHORT)


def kinds(log, kind):
    return [e for e in log.events() if e["kind"] == kind]


def assert_down(sim, indices):
    """The simulator's ground truth: these drones stand on the floor, motors off, intact."""
    truths = sim.ground_truth()
    for i in indices:
        truth = truths[i]
        assert truth.position_m[2] < 0.05, (i, truth)
        assert not truth.crashed, (i, truth)


def fly_with_fault(mission, tmp_path, index, fault, **options):
    log_path = str(tmp_path / "flight.mcap")
    sim = SimServer.from_mission(mission).start()

    inject = once_from(FAULT_TICK, lambda: sim.inject(index, fault))

    try:
        report = fly_mission(
            mission,
            FlightOptions(sim=True, status=False, log_path=log_path, on_tick=inject, **options),
            sim_server=sim,
        )
        time.sleep(0.3)
        return report, read_flight_log(log_path), sim
    except BaseException:
        sim.stop()
        raise


def test_that_table3_flies_to_the_goal_and_lands_through_the_console_script(tmp_path):
    mission = load_mission(TABLE3)
    log_path = tmp_path / "table3.mcap"
    result = subprocess.run(
        [RRTAPF, "fly", TABLE3, "--sim", "--quiet", "--json", "--log", str(log_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads(result.stdout)
    assert summary["outcome"] == "completed" and summary["success"]
    assert {facts["phase"] for facts in summary["uavs"].values()} == {"landed"}
    assert all(facts["distance_to_goal_m"] < 0.3 for facts in summary["uavs"].values())
    assert summary["crashed"] == []
    assert summary["truth_min_separation_m"] > mission.control.min_separation_m
    assert summary["truth_min_clearance_m"] > 0.0
    assert summary["loop"]["rate_hz"] == pytest.approx(50.0, abs=0.5)

    log = read_flight_log(log_path)
    assert not log.truncated
    assert log.outcome()["status"] == "completed"
    margin = mission.control.zone_margin_m
    setpoints = log.messages("/rrtapf/setpoint")
    assert len(setpoints) > 3 * 50 * 5
    for sp in setpoints:  # the geofence: no setpoint outside the zone minus the margin, ever
        assert margin - 1e-9 <= sp["x_m"] <= 2.0 - margin + 1e-9
        assert margin - 1e-9 <= sp["y_m"] <= 2.0 - margin + 1e-9
        assert margin - 1e-9 <= sp["z_m"] <= 1.5 - margin + 1e-9
    for uav in ("cf1", "cf2", "cf3"):
        poses = log.poses(uav)
        assert len(poses.position_m) > 50 * 5  # every pose received, ~100 Hz
        assert np.all(np.diff(poses.t_ns) >= 0)
        assert log.truth(uav).position_m[-1][2] < LOGGED_DOWN_M
    assert [r for r in log.messages("/rrtapf/preflight") if not r["ok"]] == []


def test_that_a_lost_link_lands_the_others_and_leaves_the_drone_to_its_watchdog(tmp_path, mission):
    report, log, sim = fly_with_fault(mission, tmp_path, 1, LinkDrop())
    try:
        lost = kinds(log, "link_lost")
        assert [(e["uav_id"], e["reaction"]) for e in lost] == [("cf2", "land_all")]
        assert "firmware watchdog" in lost[0]["message"]
        assert report.outcome == "land_all"
        assert report.phases == {"cf1": "landed", "cf2": "lost", "cf3": "landed"}
        assert_down(sim, [0, 2])
        deadline = time.monotonic() + 5.0
        while not sim.ground_truth()[1].locked and time.monotonic() < deadline:
            time.sleep(0.1)
        assert sim.ground_truth()[1].locked  # the firmware's 2 s setpoint watchdog
    finally:
        sim.stop()


def link_worker_pid(uav_id: str) -> int:
    """The link worker process (a child of this one) that owns ``uav_id``'s link."""
    for pid in Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").read_text().split():
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        if b"rrtapf_flight.link.worker" in cmdline and f'"{uav_id}"'.encode() in cmdline[-2]:
            return int(pid)
    raise AssertionError(f"no link worker owns {uav_id}")


def test_that_a_dead_link_worker_is_a_lost_link_and_the_others_land(tmp_path, mission):
    sim = SimServer.from_mission(mission).start()

    kill_cf2_worker = once_from(FAULT_TICK, lambda: os.kill(link_worker_pid("cf2"), signal.SIGKILL))

    try:
        report = fly_mission(
            mission,
            FlightOptions(
                sim=True,
                status=False,
                log_path=str(tmp_path / "flight.mcap"),
                link_workers=3,
                on_tick=kill_cf2_worker,
            ),
            sim_server=sim,
        )
        lost = kinds(read_flight_log(tmp_path / "flight.mcap"), "link_lost")
        assert [(e["uav_id"], e["reaction"]) for e in lost] == [("cf2", "land_all")]
        assert "link worker exited (exit code -9)" in lost[0]["message"]
        assert report.outcome == "land_all"
        assert report.phases == {"cf1": "landed", "cf2": "lost", "cf3": "landed"}
        assert_down(sim, [0, 2])
    finally:
        sim.stop()


def test_that_the_continue_policy_flies_on_without_the_lost_uav(tmp_path, mission):
    from dataclasses import replace

    keep_going = replace(mission, safety=replace(mission.safety, on_link_loss="continue"))
    report, log, sim = fly_with_fault(keep_going, tmp_path, 0, LinkDrop())
    try:
        assert [(e["uav_id"], e["reaction"]) for e in kinds(log, "link_lost")] == [("cf1", "none")]
        assert report.outcome == "partial"  # the others completed; cf1 never got there
        assert report.phases == {"cf1": "lost", "cf2": "landed", "cf3": "landed"}
        assert [u for u, facts in report.uavs.items() if facts.reached_goal] == ["cf2", "cf3"]
        assert_down(sim, [1, 2])
    finally:
        sim.stop()


def test_that_losing_every_pose_packet_holds_then_lands_that_uav(tmp_path, mission):
    report, log, sim = fly_with_fault(
        mission, tmp_path, 2, PacketLoss(1.0, streams={"log"}), time_limit_s=8
    )
    try:
        order = [
            (e["kind"], e["reaction"])
            for e in log.events()
            if e["uav_id"] == "cf3" and e["kind"].startswith("stale_pose")
        ]
        assert order[:2] == [("stale_pose_hold", "hold"), ("stale_pose_land", "land_uav")]
        assert set(report.phases.values()) == {"landed"}
        assert_down(sim, [0, 1, 2])
    finally:
        sim.stop()


def test_that_moderate_packet_loss_still_reaches_the_goal(tmp_path, mission):
    sim = SimServer.from_mission(mission).start()
    try:
        for index in range(3):
            sim.inject(index, PacketLoss(0.2))
        report = fly_mission(
            mission,
            FlightOptions(sim=True, status=False, log_path=str(tmp_path / "f.mcap")),
            sim_server=sim,
        )
        assert report.success, report
        assert_down(sim, [0, 1, 2])
    finally:
        sim.stop()


def test_that_a_bad_sim_fault_is_a_one_line_usage_error():
    result = subprocess.run(
        [RRTAPF, "fly", TABLE3, "--sim", "--sim-fault", "7:drop"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "rrtapf: --sim-fault 7:drop: drone index must be in 0..2"
    ]


def test_that_a_uav_that_never_connects_aborts_before_anything_takes_off(tmp_path, mission):
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))  # bound, never answers
    port = silent.getsockname()[1]
    log_path = tmp_path / "aborted.mcap"
    with SimServer.from_mission(mission) as sim:
        options = FlightOptions(
            sim=True,
            status=False,
            log_path=str(log_path),
            connect_timeout_s=2.0,
            uri_overrides={"cf2": f"udp://127.0.0.1:{port}"},
        )
        with pytest.raises(LinkError, match="cf2"):
            fly_mission(mission, options, sim_server=sim)
        assert all(not t.flying for t in sim.ground_truth())
    silent.close()
    log = read_flight_log(log_path)
    assert log.outcome()["status"] == "aborted"
    assert kinds(log, "connect_failed")


def test_that_a_failed_preflight_names_the_uav_and_nothing_takes_off(tmp_path, mission):
    with SimServer.from_mission(mission) as sim:
        sim.inject(2, LowBattery(3.4))
        with pytest.raises(PreflightError, match="cf3.*battery"):
            fly_mission(
                mission,
                FlightOptions(sim=True, status=False, log_path=str(tmp_path / "p.mcap")),
                sim_server=sim,
            )
        assert all(not t.flying for t in sim.ground_truth())
    failed = [
        r for r in read_flight_log(tmp_path / "p.mcap").messages("/rrtapf/preflight") if not r["ok"]
    ]
    assert [(r["uav_id"], r["check"]) for r in failed] == [("cf3", "battery")]


def _start_and_wait_for_navigation(tmp_path):
    log_path = tmp_path / "interrupted.mcap"
    process = subprocess.Popen(
        [RRTAPF, "fly", SHORT, "--sim", "--quiet", "--json", "--log", str(log_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        time.sleep(0.5)
        if log_path.exists():
            phases = [m["phase"] for m in read_flight_log(log_path).messages("/rrtapf/phase")]
            if "navigate" in phases:
                time.sleep(1.0)
                return process, log_path
    process.kill()
    pytest.fail("the flight never reached the navigation phase")


def test_that_ctrl_c_lands_every_uav(tmp_path):
    process, log_path = _start_and_wait_for_navigation(tmp_path)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, out + err
    assert "Traceback" not in err
    summary = json.loads(out)
    assert summary["outcome"] == "interrupted"
    assert {f["phase"] for f in summary["uavs"].values()} == {"landed"}
    log = read_flight_log(log_path)
    assert log.outcome()["status"] == "interrupted"
    for uav in ("cf1", "cf2", "cf3"):
        assert log.truth(uav).position_m[-1][2] < LOGGED_DOWN_M


def test_that_a_second_ctrl_c_stops_every_motor(tmp_path):
    process, log_path = _start_and_wait_for_navigation(tmp_path)
    process.send_signal(signal.SIGINT)
    time.sleep(0.3)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert "Traceback" not in err
    summary = json.loads(out)
    assert {f["phase"] for f in summary["uavs"].values()} == {"stopped"}
    log = read_flight_log(log_path)
    assert [e["reaction"] for e in kinds(log, "interrupted")] == ["emergency_stop"]
    assert os.path.getsize(log_path) > 0


def test_that_a_flight_log_that_fails_mid_flight_lands_every_uav(tmp_path, mission, capsys):
    log_path = tmp_path / "failing.mcap"
    ran = []  # the ticks the loop ran: an overrun skips tick numbers (RateSchedule)

    def close_the_log_file():  # as if the disk went away: the log's file descriptor closes
        for fd in os.listdir("/proc/self/fd"):
            try:
                if os.readlink(f"/proc/self/fd/{fd}") == str(log_path):
                    os.close(int(fd))
            except OSError:
                pass

    break_it = once_from(FAULT_TICK, close_the_log_file)

    def break_the_log_file(tick):
        ran.append(tick)
        break_it(tick)

    with SimServer.from_mission(mission) as sim:
        report = fly_mission(
            mission,
            FlightOptions(
                sim=True, status=False, log_path=str(log_path), on_tick=break_the_log_file
            ),
            sim_server=sim,
        )
        time.sleep(0.3)
        assert report.outcome == "land_all" and "flight log failed" in report.message
        assert set(report.phases.values()) == {"landed"}
        assert_down(sim, [0, 1, 2])
    assert "the flight log failed" in capsys.readouterr().err
    log = read_flight_log(log_path)  # readable up to the failure
    # every tick before it but the last few: what waited in the reorder window or the file
    # buffer (at most the window, the flush period and one release period of log time, as
    # mcapfile.py documents) and a flush in progress on another thread when the descriptor closed
    unwritten_s = (DEFAULT_REORDER_WINDOW_NS + DEFAULT_FLUSH_PERIOD_NS + RELEASE_PERIOD_NS) / 1e9
    lost_ticks_max = math.ceil(unwritten_s * mission.control.rate_hz) + 2
    setpoints = log.messages("/rrtapf/setpoint")
    ticks = sorted({m["tick"] for m in setpoints})
    assert log.truncated and ticks == ran[: len(ticks)]  # no hole: the first ticks that ran
    broken_at = next(k for k, tick in enumerate(ran) if tick >= FAULT_TICK)
    assert len(ticks) >= broken_at - lost_ticks_max
    assert len(setpoints) >= 3 * (len(ticks) - 1)  # every UAV's setpoint of every written tick
