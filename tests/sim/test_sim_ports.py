"""Which UDP ports a simulator listens on when none is given: not where the kernel puts
client sockets (``ip_local_port_range``), where a closed client's old simulator may still be
streaming (:func:`rrtapf_flight.sim.server.automatic_bases` says why)."""

from __future__ import annotations

import pytest
from cflib.crazyflie.log import LogConfig
from sim_helpers import wait_until

from rrtapf_flight.errors import LinkError
from rrtapf_flight.sim import SimDroneSpec, SimServer, server
from rrtapf_flight.sim.server import AUTOMATIC_PORTS, automatic_bases, client_port_range

pytestmark = pytest.mark.realtime

ONE = [SimDroneSpec(start_m=(0.0, 0.0, 0.0))]


def test_that_a_drone_on_a_closed_clients_port_answers_the_old_simulators_stream(
    make_server, connect
):
    """The hazard, with the port given by hand: the old drone goes on streaming to its closed
    client's port, and a drone listening there answers that stream, not its own client."""
    old = make_server(1)
    scf = connect(old.uris[0])
    config = LogConfig(name="x", period_in_ms=10)
    config.add_variable("stateEstimate.x", "float")
    scf.cf.log.add_config(config)
    config.start()
    client_port = scf.cf.link.socket.getsockname()[1]
    assert wait_until(lambda: old.stats()[0]["log_packets_sent"] > 5, 2.0)
    scf.close_link()
    sent = old.stats()[0]["log_packets_sent"]
    assert wait_until(lambda: old.stats()[0]["log_packets_sent"] > sent + 5, 2.0)
    low, high = client_port_range()
    assert low <= client_port <= high
    try:
        new = SimServer(ONE, base_port=client_port).start()
    except LinkError:  # another client got the port in between
        pytest.skip(f"port {client_port} was taken again")
    try:
        assert wait_until(lambda: new.stats()[0]["packets_in"] > 3, 2.0)
        assert new.client_of(0) == ("127.0.0.1", old.base_port)
    finally:
        new.stop()


@pytest.mark.parametrize(
    "clients", [(32768, 60999), (1024, 19999), (20000, 30000), (30000, 65535), (65535, 65535)]
)
@pytest.mark.parametrize("n", [1, 3, 30])
def test_that_automatic_bases_are_every_run_of_ports_outside_the_clients_range(
    monkeypatch, clients, n
):
    monkeypatch.setattr(server, "client_port_range", lambda: clients)
    low, high = clients
    first, last = AUTOMATIC_PORTS
    # ports b .. b + n - 1, all of them clear of low .. high
    expected = [b for b in range(first, last - n + 2) if b + n - 1 < low or b > high]
    assert automatic_bases(n) == expected


def test_that_started_simulators_never_listen_in_the_clients_range():
    low, high = client_port_range()
    ports = []
    for _ in range(60):
        sim = SimServer(ONE * 3).start()
        try:
            ports += [int(uri.rsplit(":", 1)[1]) for uri in sim.uris]
        finally:
            sim.stop()
    assert not [p for p in ports if low <= p <= high]


def test_that_a_machine_whose_clients_take_every_port_still_starts_a_simulator(monkeypatch):
    monkeypatch.setattr(server, "client_port_range", lambda: (1024, 65535))
    assert automatic_bases(3) == []
    sim = SimServer(ONE * 3).start()
    sim.stop()
