"""Reboot and power through cflib's PowerSwitch: a boot releases the commander priority a
closed session left held, starts the flight firmware afresh and keeps only what the EEPROM
keeps; power commands in flight drop the drone, as on hardware."""

from __future__ import annotations

import threading

import pytest
from cflib.crazyflie.mem import MemoryElement, Poly4D
from cflib.crazyflie.mem.lighthouse_memory import LighthouseBsGeometry, LighthouseMemHelper
from cflib.utils.power_switch import PowerSwitch
from sim_helpers import wait_until

pytestmark = pytest.mark.realtime


def _z(server) -> float:
    return server.ground_truth()[0].position_m[2]


def _power(uri: str, action: str) -> None:
    switch = PowerSwitch(uri)
    try:
        getattr(switch, action)()
    finally:
        switch.close()


def _takes_off(scf, server) -> bool:
    scf.cf.high_level_commander.takeoff(0.5, 1.0)
    return wait_until(lambda: _z(server) > 0.45, 3.0)


def test_that_a_power_cycle_releases_the_priority_a_closed_session_left_held(make_server, connect):
    server = make_server(1)
    uri = server.uris[0]
    first = connect(uri)
    first.cf.commander.send_position_setpoint(0.0, 0.0, 0.3, 0.0)
    first.close_link()  # cflib's close sends a zero setpoint: priority held, as on hardware
    second = connect(uri)
    assert not _takes_off(second, server), "high-level commands are dropped"
    second.close_link()
    _power(uri, "stm_power_cycle")
    third = connect(uri)
    assert _takes_off(third, server)
    assert [e for _, e in server.events(0) if e.startswith(("power", "boot"))] == [
        "power: stm-off",
        "boot",
    ]


def test_that_a_reboot_in_flight_drops_the_drone(make_server, connect):
    server = make_server(1)
    uri = server.uris[0]
    scf = connect(uri)
    assert _takes_off(scf, server)
    _power(uri, "reboot_to_fw")
    assert wait_until(lambda: _z(server) < 0.02, 3.0), "motors off at the reset: it falls"
    assert not server.ground_truth()[0].flying, "motors off, on the floor"


def _geometry(origin: list[float]) -> LighthouseBsGeometry:
    geo = LighthouseBsGeometry()
    geo.origin = origin
    geo.rotation_matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    geo.valid = True
    return geo


def _read_geos(scf) -> dict:
    done = threading.Event()
    out: dict = {}
    LighthouseMemHelper(scf.cf).read_all_geos(lambda r: (out.update(r), done.set()))
    assert done.wait(5.0)
    return out


def test_that_a_boot_keeps_only_what_the_eeprom_keeps(make_server, connect):
    server = make_server(1)
    uri = server.uris[0]
    scf = connect(uri)
    param = scf.cf.param
    param.set_value("ring.effect", 10)
    param.set_value("ring.solidRed", 200)
    stored = threading.Event()
    param.persistent_store("ring.effect", lambda _name, ok: ok and stored.set())
    assert stored.wait(2.0)
    helper = LighthouseMemHelper(scf.cf)
    written = threading.Event()
    helper.write_geos(
        {2: _geometry([1.0, 2.0, 3.0]), 3: _geometry([4.0, 5.0, 6.0])},
        lambda ok: ok and written.set(),
    )
    assert written.wait(5.0)
    persisted = threading.Event()
    scf.cf.add_port_callback(6, lambda pk: bytes(pk.data[:1]) == b"\x0b" and persisted.set())
    scf.cf.loc.send_lh_persist_data_packet([2], [])  # station 2 only
    assert persisted.wait(2.0)
    (trajectory_mem,) = scf.cf.mem.get_mems(MemoryElement.TYPE_TRAJ)
    trajectory_mem.trajectory = [Poly4D(1.0)]
    assert trajectory_mem.write_data_sync()
    scf.close_link()

    _power(uri, "reboot_to_fw")
    scf = connect(uri)
    assert scf.cf.param.get_value("ring.effect") == "10", "stored to EEPROM"
    assert scf.cf.param.get_value("ring.solidRed") == "20", "back to its default"
    geos = _read_geos(scf)
    assert geos[2].valid and geos[2].origin == pytest.approx([1.0, 2.0, 3.0])
    assert not geos[3].valid, "written but not persisted: lost"
    assert server.drones[0].memory.trajectory.data == bytes(4096), "RAM: cleared"


def test_that_an_unpowered_drone_answers_nothing(make_server, connect):
    server = make_server(1)
    uri = server.uris[0]
    _power(uri, "platform_power_down")
    with pytest.raises(Exception, match="Failed to connect"):
        _power(uri, "stm_power_up")


def test_that_powering_up_a_running_drone_leaves_it_flying(make_server, connect):
    server = make_server(1)
    uri = server.uris[0]
    scf = connect(uri)
    assert _takes_off(scf, server)
    _power(uri, "stm_power_up")
    assert not wait_until(lambda: _z(server) < 0.3, 1.0), "still hovering"
    assert not any(e == "boot" for _, e in server.events(0))


def test_that_a_boot_restarts_the_controller_and_clears_a_crash(make_server, connect):
    server = make_server(1)
    uri = server.uris[0]
    scf = connect(uri)
    scf.cf.param.set_value("stabilizer.controller", 2)
    assert wait_until(lambda: bool(server.world.feedforward[0]), 1.0)
    server.world.crashed[0] = True
    scf.close_link()
    _power(uri, "reboot_to_fw")
    assert not server.world.feedforward[0], "the build's default controller (PID)"
    assert not server.ground_truth()[0].crashed


def test_that_a_reboot_on_the_floor_puts_the_drone_back_on_its_start_pad(make_server, connect):
    server = make_server(1, starts=[(0.4, 0.3, 0.5)])
    uri = server.uris[0]
    scf = connect(uri)
    assert _takes_off(scf, server)
    scf.cf.high_level_commander.go_to(0.7, 0.0, 0.0, 0.0, 1.0, relative=True)
    assert wait_until(lambda: server.ground_truth()[0].position_m[0] > 1.05, 3.0)
    scf.cf.high_level_commander.land(0.0, 1.0)
    assert wait_until(lambda: _z(server) < 0.01 and not server.ground_truth()[0].flying, 4.0)
    moved = server.ground_truth()[0].position_m
    assert abs(moved[0] - 1.1) < 0.1
    scf.close_link()
    _power(uri, "stm_power_cycle")
    truth = server.ground_truth()[0]
    assert truth.position_m[:2] == pytest.approx((0.4, 0.3), abs=1e-9)
    assert truth.position_m[2] == pytest.approx(0.0, abs=1e-9)
    again = connect(uri)  # and it flies from there, with the estimate at the pad too
    assert _takes_off(again, server)
    assert server.ground_truth()[0].position_m[:2] == pytest.approx((0.4, 0.3), abs=0.05)
