"""Flying through cflib: position streaming, the high-level commander, priorities, watchdogs,
emergency stop and crashes, observed through cflib and the simulator's ground truth."""

from __future__ import annotations

import time

import pytest
from cflib.utils.reset_estimator import reset_estimator
from sim_helpers import start_log, stream_position, wait_until

from rrtapf_flight.sim import CylinderSpec

pytestmark = pytest.mark.realtime


def _z(server, i: int = 0) -> float:
    return server.ground_truth()[i].position_m[2]


def _take_off(scf, server, height_m: float = 0.5, i: int = 0) -> None:
    scf.cf.high_level_commander.takeoff(height_m, 1.0)
    assert wait_until(lambda: abs(_z(server, i) - height_m) < 0.02, 3.0)


def test_that_position_streaming_moves_the_drone_with_a_realistic_time_constant(
    make_server, connect
):
    server = make_server(1)
    scf = connect(server.uris[0])
    _take_off(scf, server)
    x0 = server.ground_truth()[0].position_m[0]
    target = (x0 + 0.4, 0.0, 0.5)
    trace = []
    t0 = server.time_s()  # the simulator's clock: how the drone moved, not how fast we asked
    while server.time_s() - t0 < 2.5:
        scf.cf.commander.send_position_setpoint(*target, 0.0)
        truth = server.ground_truth()[0]
        trace.append((truth.time_s - t0, truth.position_m[0] - x0, truth.velocity_mps[0]))
        time.sleep(0.02)

    def progress_at(t_s: float) -> float:
        return next(dx for t, dx, _ in trace if t >= t_s) / 0.4

    assert 0.02 < progress_at(0.2) < 0.6, "moving at once, but no teleporting"
    assert 0.5 < progress_at(0.8) < 1.0, "time constant about half a second"
    assert trace[-1][1] == pytest.approx(0.4, abs=0.02)
    assert max(abs(v) for *_, v in trace) <= 1.0 + 1e-6
    assert scf.cf.supervisor.is_flying
    assert not scf.cf.supervisor.hl_control_active, "a streamed setpoint stops the HL planner"


def _min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _trace(server, duration_s: float, axis: int) -> list[tuple[float, float]]:
    """(simulator time, true position on ``axis``) for ``duration_s``."""
    out = []
    end = server.time_s() + duration_s
    while server.time_s() < end:
        truth = server.ground_truth()[0]
        out.append((truth.time_s, truth.position_m[axis]))
        time.sleep(0.02)
    return out


def test_that_high_level_takeoff_go_to_and_land_follow_their_durations(make_server, connect):
    """With the Mellinger controller, which uses the trajectory's velocity and acceleration."""
    server = make_server(1)
    scf = connect(server.uris[0])
    scf.cf.param.set_value("stabilizer.controller", 2)
    hl = scf.cf.high_level_commander
    t0 = server.time_s()
    hl.takeoff(0.6, 2.0)
    trace = _trace(server, 2.4, axis=2)
    for t, z in trace:
        assert z == pytest.approx(0.6 * _min_jerk((t - t0) / 2.0), abs=0.06)
    assert trace[-1][1] == pytest.approx(0.6, abs=0.02)
    assert any(0.2 < z < 0.4 for _, z in trace), "smooth, not a jump"
    x0 = server.ground_truth()[0].position_m[0]
    t0 = server.time_s()
    hl.go_to(x0 + 1.0, 0.0, 0.6, 0.0, 2.0)
    trace = _trace(server, 2.4, axis=0)
    for t, x in trace:
        assert x - x0 == pytest.approx(_min_jerk((t - t0) / 2.0), abs=0.08)
    assert trace[-1][1] - x0 == pytest.approx(1.0, abs=0.02)
    t0 = server.time_s()
    hl.land(0.0, 1.5)
    trace = _trace(server, 1.8, axis=2)
    for t, z in trace:
        assert z == pytest.approx(0.6 * (1 - _min_jerk((t - t0) / 1.5)), abs=0.06)
    assert wait_until(lambda: not server.ground_truth()[0].flying, 1.0)
    assert server.ground_truth()[0].position_m[2] == 0.0


def test_that_the_pid_controller_lags_a_trajectory_it_gets_no_feed_forward_for(
    make_server, connect
):
    """Firmware ``position_controller_pid.c``: an absolute-position setpoint's velocity is
    replaced by the position loop's own (k_p 2 1/s), so the drone trails the trajectory by
    about speed / k_p and arrives after it has ended."""
    server = make_server(1)
    scf = connect(server.uris[0])
    _take_off(scf, server)
    x0 = server.ground_truth()[0].position_m[0]
    t0 = server.time_s()
    scf.cf.high_level_commander.go_to(x0 + 1.0, 0.0, 0.5, 0.0, 2.0)
    trace = _trace(server, 2.0, axis=0)
    lags = [_min_jerk((t - t0) / 2.0) - (x - x0) for t, x in trace]
    assert max(lags) > 0.15, "the peak speed is 0.94 m/s: about 0.4 m behind"
    assert min(lags) > -0.02, "never ahead of the trajectory"
    assert wait_until(lambda: abs(server.ground_truth()[0].position_m[0] - x0 - 1.0) < 0.02, 3.0)


def test_that_notify_setpoint_stop_hands_control_back_to_the_high_level_commander(
    make_server, connect
):
    server = make_server(1)
    scf = connect(server.uris[0])
    _take_off(scf, server)
    stream_position(scf, (0.3, 0.0, 0.5), 1.0)
    scf.cf.high_level_commander.go_to(0.3, 0.3, 0.5, 0.0, 1.0)
    stream_position(scf, (0.3, 0.0, 0.5), 0.3)
    assert server.ground_truth()[0].position_m[1] < 0.05, "HL ignored while priority is CRTP"
    scf.cf.commander.send_notify_setpoint_stop()
    scf.cf.high_level_commander.go_to(0.3, 0.3, 0.5, 0.0, 1.0)
    assert wait_until(lambda: server.ground_truth()[0].position_m[1] > 0.28, 2.0)
    assert _z(server) > 0.45


def test_that_the_setpoint_watchdog_levels_out_then_locks_the_drone(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    _take_off(scf, server)
    stream_position(scf, (0.0, 0.0, 0.5), 0.5)
    time.sleep(1.0)
    assert _z(server) == pytest.approx(0.5, abs=0.05), "level-out holds the altitude"
    assert not scf.cf.supervisor.is_locked
    assert wait_until(lambda: server.ground_truth()[0].locked, 1.5)
    assert wait_until(lambda: _z(server) == 0.0, 1.0), "motors off: it falls"
    assert scf.cf.supervisor.is_locked
    assert not scf.cf.supervisor.can_fly
    scf.cf.high_level_commander.takeoff(0.5, 1.0)
    time.sleep(0.3)
    assert _z(server) == 0.0, "locked until reboot"


def test_that_emergency_stop_and_its_watchdog_lock_the_drone(make_server, connect):
    server = make_server(2)
    a = connect(server.uris[0])
    b = connect(server.uris[1])
    _take_off(a, server, i=0)
    _take_off(b, server, i=1)
    a.cf.supervisor.send_emergency_stop()
    b.cf.supervisor.send_emergency_stop_watchdog()
    assert wait_until(lambda: server.ground_truth()[0].locked, 0.5)
    time.sleep(0.5)
    assert not server.ground_truth()[1].locked, "watchdog armed, not yet expired"
    assert wait_until(lambda: server.ground_truth()[1].locked, 1.5)
    assert wait_until(lambda: _z(server, 0) == 0.0 and _z(server, 1) == 0.0, 1.0)
    assert a.cf.supervisor.is_locked and b.cf.supervisor.is_locked


def test_that_flying_into_a_cylinder_or_another_drone_is_a_crash(make_server, connect):
    server = make_server(
        3,
        obstacles=(CylinderSpec(center_m=(0.0, 0.6), radius_m=0.1),),
        starts=[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.4, 0.0, 0.0)],
    )
    links = [connect(u) for u in server.uris]
    for scf in links:
        scf.cf.high_level_commander.takeoff(0.4, 1.0)
    assert wait_until(lambda: all(abs(_z(server, i) - 0.4) < 0.03 for i in range(3)), 3.0)
    links[0].cf.high_level_commander.go_to(0.0, 1.0, 0.4, 0.0, 2.0)
    links[1].cf.high_level_commander.go_to(1.2, 0.0, 0.4, 0.0, 1.5)
    links[2].cf.high_level_commander.go_to(1.2, 0.0, 0.4, 0.0, 1.5)
    assert wait_until(lambda: all(t.crashed for t in server.ground_truth()), 3.0)
    assert wait_until(lambda: all(_z(server, i) == 0.0 for i in range(3)), 1.0)
    assert server.ground_truth()[0].position_m[1] < 0.6
    sup = links[0].cf.supervisor
    assert sup.is_crashed and sup.is_tumbled and not sup.can_fly
    sup.send_crash_recovery_request()
    assert wait_until(lambda: not server.ground_truth()[0].crashed, 1.0)
    time.sleep(0.15)
    assert sup.can_fly and not sup.is_crashed


def test_that_reset_estimator_converges_and_the_battery_drains_in_flight(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    reset_estimator(scf)
    rec = start_log(scf, ["pm.vbat", "kalman.varPX"], 100)
    assert wait_until(lambda: len(rec.snapshot()) >= 2, 2.0)
    on_ground = rec.latest()["pm.vbat"]
    assert rec.latest()["kalman.varPX"] < 1e-3
    _take_off(scf, server)
    time.sleep(0.3)
    assert rec.latest()["pm.vbat"] < on_ground - 0.1, "voltage sags under load"
    assert server.ground_truth()[0].battery_v < on_ground


def test_that_group_masks_select_which_drones_obey_high_level_commands(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    scf.cf.param.set_value("hlCommander.groupmask", 2)
    assert wait_until(lambda: scf.cf.param.get_value("hlCommander.groupmask") == "2", 2.0)
    scf.cf.high_level_commander.takeoff(0.5, 0.5, group_mask=1)
    time.sleep(0.3)
    assert _z(server) == 0.0, "not in group 1"
    scf.cf.high_level_commander.takeoff(0.5, 0.5, group_mask=2)
    assert wait_until(lambda: _z(server) > 0.3, 1.5)
    scf.cf.high_level_commander.set_group_mask(4)
    assert wait_until(lambda: scf.cf.param.get_value("hlCommander.groupmask") == "4", 2.0)


def test_that_yaw_is_degrees_on_the_stream_and_in_the_log_but_radians_for_the_hl(
    make_server, connect
):
    server = make_server(1)
    scf = connect(server.uris[0])
    rec = start_log(scf, ["stateEstimate.yaw"], 20)
    _take_off(scf, server)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.5:
        scf.cf.commander.send_position_setpoint(0.0, 0.0, 0.5, 90.0)
        time.sleep(0.02)
    assert rec.latest()["stateEstimate.yaw"] == pytest.approx(90.0, abs=2.0)
    scf.cf.commander.send_notify_setpoint_stop()
    scf.cf.high_level_commander.go_to(0.0, 0.0, 0.5, -1.0, 1.0)
    # -1 rad is -57.3 degrees; the 1 s trajectory ends, give a loaded machine time to show it
    reached = wait_until(lambda: abs(rec.latest()["stateEstimate.yaw"] + 57.3) < 2.0, 3.0)
    assert reached, rec.latest()


def test_that_writing_stabilizer_stop_is_an_emergency_stop(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    assert not scf.cf.supervisor.is_locked
    scf.cf.param.set_value("stabilizer.stop", 1)
    assert wait_until(lambda: server.ground_truth()[0].locked, 1.0)
    time.sleep(0.15)
    assert scf.cf.supervisor.is_locked


def test_that_velocity_and_hover_setpoints_move_the_drone_at_the_commanded_speed(
    make_server, connect
):
    server = make_server(1)
    scf = connect(server.uris[0])
    _take_off(scf, server)
    x0, y0, _ = server.ground_truth()[0].position_m
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:
        scf.cf.commander.send_velocity_world_setpoint(0.3, 0.0, 0.0, 0.0)
        time.sleep(0.02)
    truth = server.ground_truth()[0]
    assert truth.velocity_mps[0] == pytest.approx(0.3, abs=0.03)
    assert truth.position_m[2] == pytest.approx(0.5, abs=0.03), "vz 0 holds the altitude"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:
        scf.cf.commander.send_hover_setpoint(0.0, 0.2, 0.0, 0.7)
        time.sleep(0.02)
    truth = server.ground_truth()[0]
    assert truth.velocity_mps[1] == pytest.approx(0.2, abs=0.03)
    assert truth.position_m[2] > 0.6
    assert truth.position_m[0] - x0 > 0.27  # 0.3 m/s for 1 s, then braking


def test_that_a_full_state_setpoint_sets_the_yaw_from_its_quaternion(make_server, connect):
    """crtp_commander_generic.c decodes the orientation of a full-state setpoint; the
    controllers take their yaw reference from it (controller_pid.c, controller_mellinger.c)."""
    import math

    server = make_server(1)
    scf = connect(server.uris[0])
    _take_off(scf, server)
    x, y, _ = server.ground_truth()[0].position_m
    yaw = 0.7
    orientation = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.5:
        scf.cf.commander.send_full_state_setpoint(
            (x, y, 0.5), (0, 0, 0), (0, 0, 0), orientation, 0.0, 0.0, 0.0
        )
        time.sleep(0.02)
    assert server.ground_truth()[0].yaw_rad == pytest.approx(yaw, abs=0.03)
