"""Tracked obstacles in flight, through real cflib: a simulated Crazyflie carries an obstacle
across the UAVs' paths; the runner reads its poses like a UAV's, never commands it, and the APF
avoids it where it is now. Its pose going stale grows it (logged); a tracker without
positioning stops the mission before takeoff."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from tick_actions import once_from

from rrtapf_flight.errors import PreflightError
from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.link.observer import ObserverLink
from rrtapf_flight.mission import load_mission
from rrtapf_flight.plots.replay_plot import moving_overlay
from rrtapf_flight.replay.rerun import rerun
from rrtapf_flight.replay.series import flight_series
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.sim import LighthouseLoss, LinkDrop, SimServer

pytestmark = pytest.mark.realtime

REPO = Path(__file__).resolve().parents[1]
CROSSING = str(REPO / "missions" / "dynamic-crossing.yaml")
WALKER = 3
"""The walker's carried Crazyflie: the simulator's drone after the three UAVs."""


@pytest.fixture(scope="module")
def mission():
    return load_mission(CROSSING)


def fly(mission, tmp_path, on_tick=None, before=None):
    log_path = str(tmp_path / "flight.mcap")
    sim = SimServer.from_mission(mission).start()
    try:
        if before is not None:
            before(sim)
        report = fly_mission(
            mission,
            FlightOptions(sim=True, status=False, log_path=log_path, on_tick=on_tick),
            sim_server=sim,
        )
        return report, read_flight_log(log_path), sim
    except BaseException:
        sim.stop()
        raise


def replan_workers():
    """Pids of this process's live re-planning worker children."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            stat = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError):
            continue
        if stat[0] != "Z" and int(stat[1]) == os.getpid() and b"replan_worker" in cmdline:
            pids.append(int(entry.name))
    return pids


def events(log, kind):
    return [e for e in log.events() if e["kind"] == kind]


def test_that_the_uavs_avoid_an_obstacle_walking_across_their_paths(tmp_path, mission):
    report, log, sim = fly(mission, tmp_path)
    try:
        stats = sim.stats()
        truth_now = np.array(sim.obstacle_truth())
    finally:
        sim.stop()

    assert report.outcome == "completed" and report.success, report.message
    assert not report.crashed
    scenes = log.obstacle_scenes()
    walker = scenes.obstacle_ids.index("walker")
    x = scenes.centers_m[:, walker, 0]
    assert x.max() - x.min() > 1.0  # the APF saw it cross the room
    fixed = [k for k in range(len(scenes.obstacle_ids)) if k != walker]
    assert np.all(scenes.centers_m[:, fixed] == scenes.centers_m[0, fixed])
    assert np.all(np.isnan(scenes.pose_age_s[:, fixed]))
    # fresh all along, but for a moment where an overloaded machine starves its link for
    # 0.2 s (it is then grown and logged, the reaction this file's stale tests check; failed
    # 2 of 10 six-process suite runs, never alone)
    assert scenes.stale[:, walker].mean() < 0.02
    # its measured velocity (what the braking cap of controller/braking.py uses) is logged
    speed = np.hypot(*scenes.velocities_mps[:, walker].T)
    assert np.median(speed) == pytest.approx(0.3, abs=0.05)
    assert np.all(scenes.velocities_mps[:, fixed] == 0.0)
    # where the controller placed it, against where the simulator had it at about that time
    truth = log.messages("/rrtapf/obstacle_truth")
    truth_x = np.interp(
        log.tick_inputs().t_ns[: len(x)].astype(float),
        [float(m["log_time_ns"]) for m in truth],
        [m["x_m"][walker] for m in truth],
    )
    assert np.median(np.abs(x - truth_x)) < 0.03
    assert truth_now[walker, 0] != pytest.approx(mission.obstacles[walker].center_m[0])
    # read like a UAV, never commanded
    assert len(log.messages("/rrtapf/obstacle_pose")) > 100
    assert stats[WALKER]["setpoints_received"] == 0
    assert [p["uav_id"] for p in log.messages("/rrtapf/preflight")].count("walker") == 2
    # it blocked paths ahead: re-planned from the reference to the goal, off the loop
    applied = [m for m in log.messages("/rrtapf/replan") if m["status"] == "applied"]
    assert applied and all(m["trigger"] == "blocked" for m in applied)
    for m in applied:
        assert (m["x_m"][0], m["y_m"][0]) == pytest.approx((m["start_x_m"], m["start_y_m"]))
        assert (m["x_m"][-1], m["y_m"][-1]) == pytest.approx(mission.goal_m)
        assert m["tick"] > m["requested_tick"]
    # the re-run feeds the recorded obstacles and new paths back: the same setpoints, exactly
    assert rerun(log).matches
    # the landing follows the last setpoint before the firmware's 0.5 s level-out watchdog
    last_tick = log.tick_inputs().t_ns[-1]
    landing = [
        m["log_time_ns"]
        for m in log.messages("/rrtapf/phase")
        if m["phase"] == "landing" and m["log_time_ns"] > last_tick
    ]
    assert len(landing) == 3 and max(landing) - last_tick < 0.5e9
    assert replan_workers() == []  # the worker did not outlive the flight
    # replay --plot draws the walker's track and the re-planned paths
    series = flight_series(log)
    overlay = moving_overlay(log, series)
    assert overlay["centers_m"].shape == (series.count, 4, 2)
    assert overlay["tracked"] == [walker] and len(overlay["replans"]) == len(applied)


def fly_with_tracker_fault(mission, tmp_path, fault):
    servers = []

    inject = once_from(50, lambda: servers[0].inject(WALKER, fault))  # 1 s into the navigation

    report, log, sim = fly(mission, tmp_path, on_tick=inject, before=servers.append)
    sim.stop()
    return report, log


def test_that_an_obstacle_whose_link_drops_is_grown_then_every_uav_lands(tmp_path, mission):
    report, log = fly_with_tracker_fault(mission, tmp_path, LinkDrop())

    stale = events(log, "obstacle_stale")
    assert stale and stale[0]["reaction"] == "inflate" and "walker" in stale[0]["message"]
    lost = events(log, "obstacle_link_lost")
    assert len(lost) == 1 and lost[0]["reaction"] == "land_all"  # safety.on_obstacle_loss
    assert report.outcome == "land_all" and not report.crashed
    assert all(u.phase == "landed" for u in report.uavs.values())
    scenes = log.obstacle_scenes()
    walker = scenes.obstacle_ids.index("walker")
    grown = scenes.radii_m[scenes.stale[:, walker], walker]
    base = mission.obstacles[walker].radius_m
    assert len(grown) and grown.max() == pytest.approx(base + 1.0)  # capped growth
    assert np.all(np.diff(grown) >= 0)  # growing with the pose's age
    assert np.all(scenes.radii_m[~scenes.stale[:, walker], walker] == base)


def test_that_a_tracker_that_loses_its_positioning_lands_every_uav(tmp_path, mission):
    report, log = fly_with_tracker_fault(mission, tmp_path, LighthouseLoss())

    lost = events(log, "obstacle_positioning_lost")
    assert len(lost) == 1 and lost[0]["reaction"] == "land_all" and "walker" in lost[0]["message"]
    assert report.outcome == "land_all" and not report.crashed


def test_that_a_tracked_obstacle_without_positioning_stops_the_mission_before_takeoff(
    tmp_path, mission
):
    def before(sim):
        sim.inject(WALKER, LighthouseLoss())

    with pytest.raises(PreflightError, match="walker: lighthouse"):
        fly(mission, tmp_path, before=before)
    log = read_flight_log(str(tmp_path / "flight.mcap"))
    assert log.outcome()["status"] == "aborted"
    assert [p["phase"] for p in log.messages("/rrtapf/phase")] == ["plan", "connect", "preflight"]


def test_that_an_observer_link_offers_nothing_that_commands():
    commands = {
        "takeoff",
        "land",
        "go_to",
        "send_position_setpoint",
        "send_full_state_setpoint",
        "notify_setpoint_stop",
        "stop_motors",
        "emergency_stop",
        "emergency_keepalive",
        "arm",
        "set_param",
        "reset_estimator",
        "start_telemetry",
        "open",
        "close",
    }
    assert not commands & set(dir(ObserverLink))
    with pytest.raises(AttributeError):
        ObserverLink(object()).extra = 1  # no place to hang a link on by hand


def test_that_the_carried_drone_waits_for_the_navigation_and_then_follows_its_script(mission):
    with SimServer.from_mission(mission) as sim:
        time.sleep(0.3)
        before = sim.obstacle_truth()[WALKER]
        sim.start_motion()
        time.sleep(1.0)
        after = sim.obstacle_truth()[WALKER]
        truth = sim.ground_truth()[WALKER]
    assert before == pytest.approx(mission.obstacles[WALKER].center_m)
    assert 0.2 < after[0] - before[0] < 0.4 and after[1] == pytest.approx(before[1])
    assert truth.position_m[:2] == pytest.approx(after, abs=0.01)
    assert truth.position_m[2] == pytest.approx(1.0)


def test_that_a_dead_replanning_worker_ends_replanning_and_the_flight_goes_on(tmp_path, mission):
    from dataclasses import replace

    # this flight's worker: the newest
    kill_worker = once_from(25, lambda: os.kill(max(replan_workers()), signal.SIGKILL))
    # 4 s of navigation: the walker blocks a path at about tick 50, after the worker is gone
    # (`rrtapf fly missions/dynamic-crossing.yaml --sim --log F`: the /rrtapf/replan records
    # of F were asked at ticks 0, 0 and 50 on 2026-12-18)
    short = replace(mission, control=replace(mission.control, time_limit_s=4.0))

    report, log, sim = fly(short, tmp_path, on_tick=kill_worker)
    sim.stop()

    assert [e["kind"] for e in events(log, "replan_lost")] == ["replan_lost"]
    # the navigation went on to one of its ends (the APF alone may not clear the walker)
    assert report.navigation is not None and report.navigation.ticks > 100
    assert report.navigation.reason in ("completed", "time_limit", "land_all", "no_uav_flying")
    asked = [m["requested_tick"] for m in log.messages("/rrtapf/replan")]
    assert all(t <= 30 for t in asked), asked  # none asked once it was gone
