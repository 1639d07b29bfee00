"""Opening links: one, several in parallel, and every way a connection can fail (bounded)."""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterator

import pytest
from link_helpers import open_link, unused_udp_port, wait_until

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link import CrazyflieLink, SwarmLinks
from rrtapf_flight.sim import SimDroneSpec, SimServer

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("link-connect")]

"""cflib's threads poll with 1 s timeouts: giving up may take that long beyond the timeout."""


@pytest.fixture(scope="module")
def sim() -> Iterator[SimServer]:
    drones = [SimDroneSpec(start_m=(0.3 + 0.4 * i, 0.5, 0.4)) for i in range(4)]
    with SimServer(drones=drones) as server:
        yield server


def test_that_a_link_connects_fully_and_closes(sim: SimServer, toc_cache: str) -> None:
    link = open_link("cf1", sim.uris[0], toc_cache, telemetry=False)

    assert link.is_open and link.is_connected
    assert link.protocol_version == 12
    assert link.get_param("kalman.resetEstimation") == "0"
    assert link.connect_duration_s is not None and link.connect_duration_s > 0
    link.close()
    assert not link.is_open and not link.is_connected
    link.close()  # twice is harmless


def test_that_the_toc_cache_is_written_on_connect(sim: SimServer, tmp_path) -> None:
    link = open_link("cf1", sim.uris[0], str(tmp_path), telemetry=False)
    link.close()

    cached = sorted(p for p in os.listdir(tmp_path) if p.endswith(".json"))
    assert len(cached) == 2  # one log TOC, one param TOC, keyed by their CRCs
    again = open_link("cf1", sim.uris[0], str(tmp_path), telemetry=False)
    assert again.is_connected
    again.close()


def test_that_a_link_used_as_a_context_manager_opens_and_closes(sim: SimServer) -> None:
    with CrazyflieLink("cf2", sim.uris[1], open_timeout_s=5.0) as link:
        assert link.is_connected
    assert not link.is_open


def test_that_three_links_open_in_parallel_each_to_its_own_drone(
    sim: SimServer,
    toc_cache: str,
) -> None:
    uavs = [(f"cf{i}", sim.uris[i]) for i in range(3)]

    with SwarmLinks.open(uavs, timeout_s=5.0, toc_cache_dir=toc_cache) as swarm:
        assert [link.uav_id for link in swarm] == ["cf0", "cf1", "cf2"]
        poses = [link.wait_for_pose(2.0) for link in swarm]
        truth = sim.ground_truth()
        for pose, true in zip(poses, truth, strict=False):
            assert abs(pose.position_m[0] - true.position_m[0]) < 0.02
        assert swarm.connect_duration_s is not None
    assert not any(link.is_open for link in swarm)


def test_that_a_uri_nobody_listens_on_fails_fast_naming_the_uav() -> None:
    uri = f"udp://127.0.0.1:{unused_udp_port()}"
    link = CrazyflieLink("cf9", uri)

    with pytest.raises(LinkError) as caught:
        link.open(3.0)

    message = str(caught.value)  # "connection failed", not the 3 s timeout: it failed fast
    assert message.startswith(f"UAV cf9 ({uri}): connection failed")
    assert "refused" in message.lower()
    assert "Traceback" not in message
    assert not link.is_open


def test_that_a_bound_but_silent_port_times_out_instead_of_hanging() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as silent:
        silent.bind(("127.0.0.1", 0))
        uri = f"udp://127.0.0.1:{silent.getsockname()[1]}"
        link = CrazyflieLink("cf8", uri)

        with pytest.raises(LinkError) as caught:
            link.open(1.0)  # a hang would fail the run (conftest's guard), not this test

        assert (
            str(caught.value) == f"UAV cf8 ({uri}): no answer within 1 s "
            "(is the drone on and in range?)"
        )
        # cflib's first request: link source (among whatever else reached this client-range
        # port: a simulator may still stream to the closed client that had it before)
        silent.setblocking(False)
        received = []
        while True:
            try:
                received.append(silent.recv(64))
            except BlockingIOError:
                break
        assert b"\xfd\x00" in received
        assert not link.is_open


def test_that_a_swarm_with_a_silent_uav_names_it_and_closes_the_others(sim: SimServer) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as silent:
        silent.bind(("127.0.0.1", 0))
        bad_uri = f"udp://127.0.0.1:{silent.getsockname()[1]}"
        uavs = [("cf0", sim.uris[0]), ("ghost", bad_uri), ("cf2", sim.uris[2])]

        with pytest.raises(LinkError) as caught:
            SwarmLinks.open(uavs, timeout_s=1.5)

    message = str(caught.value)
    assert message.startswith("1 of 3 UAVs did not connect (ghost): UAV ghost")
    assert "cf0" not in message and "cf2" not in message
    # the links that did open were closed: their drones hear nothing more (no pings)
    before = [sim.stats()[i]["packets_in"] for i in (0, 2)]
    time.sleep(0.3)
    assert [sim.stats()[i]["packets_in"] for i in (0, 2)] == before


def test_that_a_malformed_uri_in_a_swarm_fails_before_anything_is_opened(sim: SimServer) -> None:
    before = sim.stats()[3]["packets_in"]

    with pytest.raises(LinkError, match=r"UAV bad: URI 'udp://127\.0\.0\.1': port must be"):
        SwarmLinks.open([("cf3", sim.uris[3]), ("bad", "udp://127.0.0.1")], timeout_s=2.0)

    assert sim.stats()[3]["packets_in"] == before


def test_that_duplicate_uav_ids_are_refused(sim: SimServer) -> None:
    with pytest.raises(LinkError, match="duplicate UAV ids: cf0"):
        SwarmLinks.open([("cf0", sim.uris[0]), ("cf0", sim.uris[1])])


def test_that_opening_an_open_link_is_an_error(sim: SimServer) -> None:
    link = open_link("cf3", sim.uris[3], None, telemetry=False)
    try:
        with pytest.raises(LinkError, match="already open"):
            link.open(1.0)
    finally:
        link.close()
    assert wait_until(lambda: not link.is_open, 1.0)


def test_that_a_simulator_that_goes_away_is_a_lost_link_reported_by_cflib(toc_cache) -> None:
    server = SimServer(drones=[SimDroneSpec(start_m=(0.5, 0.5, 0.4))]).start()
    try:
        link = open_link("cf5", server.uris[0], toc_cache)
    finally:
        server.stop()  # its port is closed: the next ping draws "connection refused"

    assert link.link_lost.wait(3.0)
    assert link.link_lost_reason is not None
    assert link.link_lost_reason.startswith("cflib: ")
    assert "refused" in link.link_lost_reason.lower()
    assert not link.is_connected
    with pytest.raises(LinkError, match=r"UAV cf5 \(udp://.*\): cflib: "):
        link.send_position_setpoint(0.5, 0.5, 0.4, yaw_deg=0.0)
    link.close()
    assert not link.is_open


def test_that_a_closed_link_can_be_opened_again_and_keeps_its_listeners(
    sim: SimServer,
    toc_cache,
) -> None:
    link = CrazyflieLink("cf3", sim.uris[3], toc_cache_dir=toc_cache)
    seen = []
    link.add_pose_listener(seen.append)
    per_session = []
    for _ in range(2):
        link.open(5.0)
        link.start_telemetry()
        assert link.wait_for_pose(2.0) is not None
        link.close()
        assert not link.is_open
        per_session.append(link.stats().pose_samples)  # counters restart with each open

    assert all(n > 0 for n in per_session)
    assert len(seen) == sum(per_session)  # one listener call per pose, across both sessions


def test_that_ten_links_open_in_parallel_and_all_stream(toc_cache) -> None:
    drones = [
        SimDroneSpec(start_m=(0.2 + 0.3 * (i % 5), 0.3 + 0.4 * (i // 5), 0.4)) for i in range(10)
    ]
    with SimServer(drones=drones) as server:
        uavs = [(f"cf{i}", uri) for i, uri in enumerate(server.uris)]
        with SwarmLinks.open(uavs, timeout_s=10.0, toc_cache_dir=toc_cache) as swarm:
            poses = [link.wait_for_pose(2.0) for link in swarm]
            truth = server.ground_truth()

    assert len(poses) == 10
    for pose, true in zip(poses, truth, strict=True):
        assert pose.position_m[:2] == pytest.approx(true.position_m[:2], abs=0.02)


@pytest.mark.parametrize("uri", ["radio://0/80/2M/E7E7E7E7E7", "usb://0"])
def test_that_a_hardware_uri_without_its_drone_is_a_link_error_naming_the_uav(uri: str) -> None:
    link = CrazyflieLink("cf6", uri)

    with pytest.raises(LinkError) as caught:
        link.open(2.0)  # no Crazyradio here: fails at once; with one but no drone: times out

    assert str(caught.value).startswith(f"UAV cf6 ({uri}): ")
    assert "Traceback" not in str(caught.value)
    assert not link.is_open
