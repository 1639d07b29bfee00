"""Connecting unmodified cflib to simulated drones: TOCs, cache, parameters, scan, bind rules."""

from __future__ import annotations

import os
import random
import socket
import threading
import time

import cflib.crtp
import pytest
from cflib.crazyflie import Crazyflie
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
from sim_helpers import close_all, wait_until

from rrtapf_flight.errors import LinkError, UsageError
from rrtapf_flight.sim import SimDroneSpec, SimServer
from rrtapf_flight.sim.toc import LOG_VARS, PARAMS

pytestmark = pytest.mark.realtime

LOG_TYPE_NAMES = {
    1: "uint8_t",
    2: "uint16_t",
    3: "uint32_t",
    4: "int8_t",
    5: "int16_t",
    6: "int32_t",
    7: "float",
    8: "FP16",
}


def _open_many(uris: list[str], cache_dir: str | None) -> list[SyncCrazyflie]:
    links: list[SyncCrazyflie] = [SyncCrazyflie(u, cf=Crazyflie(rw_cache=cache_dir)) for u in uris]
    errors: list[BaseException] = []

    def open_one(scf: SyncCrazyflie) -> None:
        try:
            scf.open_link()
            scf.wait_for_params()
        except BaseException as err:  # noqa: BLE001 - reported below
            errors.append(err)

    threads = [threading.Thread(target=open_one, args=(scf,)) for scf in links]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert not errors
    return links


def test_that_one_drone_connects_with_complete_and_typed_tocs(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    log_toc = scf.cf.log.toc.toc
    assert sum(len(g) for g in log_toc.values()) == len(LOG_VARS)
    for var in LOG_VARS:
        assert log_toc[var.group][var.name].ctype == LOG_TYPE_NAMES[var.type_code]
    param_toc = scf.cf.param.toc.toc
    assert sum(len(g) for g in param_toc.values()) == len(PARAMS)
    assert param_toc["stabilizer"]["estimator"].ctype == "uint8_t"
    assert param_toc["kalman"]["initialX"].ctype == "float"
    assert param_toc["lighthouse"]["bsAvailable"].get_readable_access() == "RO"
    assert scf.cf.param.get_value("stabilizer.estimator") == "2"
    assert float(scf.cf.param.get_value("hlCommander.vtoff")) == pytest.approx(0.5)
    assert scf.cf.platform.get_protocol_version() == 12
    # a drone with only a Lighthouse deck: every stock deck driver's flag, as the Crazyflie
    # client's flight tab reads them (deck.bcZRanger was a KeyError there)
    assert param_toc["deck"]["bcZRanger"].get_readable_access() == "RO"
    decks = {name: scf.cf.param.get_value(f"deck.{name}") for name in param_toc["deck"]}
    assert {name for name, value in decks.items() if value != "0"} == {"bcLighthouse4"}
    assert {"bcZRanger", "bcZRanger2", "bcFlow2", "bcMultiranger", "bcLedRing"} <= set(decks)


@pytest.mark.parametrize("use_cache", [False, True])
def test_that_ten_drones_connect_in_parallel(make_server, tmp_path, use_cache):
    server = make_server(10)
    cache = str(tmp_path) if use_cache else None
    links = _open_many(server.uris, cache)
    try:
        assert all(scf.cf.param.get_value("commander.enHighLevel") == "0" for scf in links)
    finally:
        close_all(links)
    if use_cache:
        files = sorted(os.listdir(tmp_path))
        assert len(files) == 2, "log and param TOCs need distinct CRCs"
        first_connect = server.stats()[0]["packets_in"]
        again = _open_many(server.uris[:3], cache)
        cached_connect = server.stats()[0]["packets_in"] - first_connect
        toc_items = len(LOG_VARS) + len(PARAMS)
        assert cached_connect <= first_connect - toc_items, (
            "a cache hit skips the TOC item requests"
        )
        try:
            assert all(len(scf.cf.log.toc.toc["stateEstimate"]) == 16 for scf in again)
        finally:
            close_all(again)


def test_that_parameters_round_trip_through_set_and_get(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    updated = threading.Event()
    scf.cf.param.add_update_callback(
        group="kalman", name="initialX", cb=lambda name, value: updated.set()
    )
    scf.cf.param.set_value("kalman.initialX", 1.25)
    assert updated.wait(2.0)
    assert float(scf.cf.param.get_value("kalman.initialX")) == pytest.approx(1.25)
    scf.cf.param.set_value("hlCommander.groupmask", 3)
    assert wait_until(lambda: scf.cf.param.get_value("hlCommander.groupmask") == "3", 2.0)
    assert server.drones[0].param("hlCommander", "groupmask") == 3
    with pytest.raises(AttributeError):
        scf.cf.param.set_value("lighthouse.bsAvailable", 1)


def test_that_scan_interfaces_finds_a_drone_on_a_scanned_port():
    for port in range(19859, 19849, -1):
        try:
            server = SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))], base_port=port).start()
            break
        except LinkError:
            continue
    else:
        pytest.skip("all scanned UDP ports are in use")
    try:
        found = [uri for uri, _ in cflib.crtp.scan_interfaces()]
        assert f"udp://127.0.0.1:{port}" in found
    finally:
        server.stop()


def test_that_binding_a_non_loopback_address_needs_an_explicit_option():
    with pytest.raises(UsageError, match="allow_remote"):
        SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))], host="0.0.0.0")


def test_that_a_busy_port_is_a_link_error(make_server):
    server = make_server(1)
    with pytest.raises(LinkError, match="in use"):
        SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))], base_port=server.base_port).start()


def test_that_set_by_name_defaults_and_persistence_queries_are_answered(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    scf.cf.param.set_value_raw("kalman.initialY", 0x06, 0.75)
    assert wait_until(lambda: float(scf.cf.param.get_value("kalman.initialY")) == 0.75, 2.0)
    answers: dict[str, object] = {}
    done = threading.Event()

    def on_default(name: str, value: object) -> None:
        answers[name] = value
        done.set()

    scf.cf.param.get_default_value("hlCommander.vland", on_default)
    assert done.wait(2.0)
    assert answers["hlCommander.vland"] == pytest.approx(0.5)
    assert scf.cf.param.toc.get_element_by_complete_name("supervisor.tmblChckEn").is_persistent()
    done.clear()
    scf.cf.param.persistent_get_state("supervisor.tmblChckEn", on_default)
    assert done.wait(2.0)
    state = answers["supervisor.tmblChckEn"]
    assert not state.is_stored and state.default_value == 1


def test_that_malformed_packets_are_survived_and_the_drone_still_connects(make_server, connect):
    server = make_server(1)
    port = server.base_port
    rng = random.Random(7)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for _ in range(3000):
            header = rng.choice(
                [
                    0x2C,
                    0x2D,
                    0x2E,
                    0x2F,
                    0x3C,
                    0x4C,
                    0x5C,
                    0x5D,
                    0x6D,
                    0x7C,
                    0x7D,
                    0x8C,
                    0x9C,
                    0x9D,
                    0xDC,
                    0xDD,
                    0xFD,
                    rng.randrange(256),
                ]
            )
            body = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 31)))
            sock.sendto(bytes((header,)) + body, ("127.0.0.1", port))
        # the scan probe is answered in order: once its reply is here, the burst is processed
        # (cflib's first request must not arrive while the burst still fills the socket)
        sock.settimeout(0.2)
        deadline = time.monotonic() + 10.0
        answered = False
        while not answered and time.monotonic() < deadline:
            sock.sendto(b"\xff", ("127.0.0.1", port))
            try:
                while not answered:
                    answered = sock.recv(64) == b"\xff"
            except TimeoutError:
                pass
        assert answered
    scf = connect(server.uris[0])
    assert scf.cf.param.get_value("stabilizer.controller") in {str(v) for v in range(256)}
    assert server.internal_errors == 0
