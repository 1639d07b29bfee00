"""Which UDP ports a simulator listens on when none is given.

A simulated drone streams its log blocks to the last address that sent it a packet, and goes on
after its cflib client has closed. If a new simulator then listens on the port that client had,
the old stream reaches the new drone, which answers the stream's source instead of its own
client: in the test suite, a preflight heard no status from one drone for 2 s. The kernel hands
client ports out of ``ip_local_port_range``; a simulator without ``base_port`` keeps out of it.
"""

from __future__ import annotations

from cflib.crazyflie.log import LogConfig
from sim_helpers import wait_until

from rrtapf_flight.sim import SimDroneSpec, SimServer
from rrtapf_flight.sim.server import automatic_bases, client_port_range


def _streaming_to_a_closed_client(make_server, connect) -> tuple[SimServer, int]:
    """A simulator whose drone streams a 10 ms log block to a cflib client that has closed;
    returns it and the port that client had."""
    server = make_server(1)
    scf = connect(server.uris[0])
    config = LogConfig(name="x", period_in_ms=10)
    config.add_variable("stateEstimate.x", "float")
    scf.cf.log.add_config(config)
    config.start()
    client_port = scf.cf.link.socket.getsockname()[1]
    assert wait_until(lambda: server.stats()[0]["log_packets_sent"] > 5, 2.0)
    scf.close_link()
    sent = server.stats()[0]["log_packets_sent"]
    assert wait_until(lambda: server.stats()[0]["log_packets_sent"] > sent + 5, 2.0)
    return server, client_port


def test_that_a_drone_on_a_closed_clients_port_answers_the_stale_stream(make_server, connect):
    """The hazard: put a drone on the closed client's port by hand, and the old drone's
    stream becomes the new drone's client (what an automatic port must never allow)."""
    old, client_port = _streaming_to_a_closed_client(make_server, connect)
    low, high = client_port_range()
    assert low <= client_port <= high
    new = SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))], base_port=client_port).start()
    try:
        assert wait_until(lambda: new.stats()[0]["packets_in"] > 3, 2.0)
        assert new._endpoints[0].client == ("127.0.0.1", old.base_port)
    finally:
        new.stop()


def test_that_automatic_ports_are_never_a_clients_port(make_server, connect):
    _, client_port = _streaming_to_a_closed_client(make_server, connect)
    low, high = client_port_range()
    for n in (1, 3, 30):
        assert not any(base <= client_port < base + n for base in automatic_bases(n))
    ports = []
    for _ in range(60):
        server = SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))] * 3).start()
        ports += [int(uri.rsplit(":", 1)[1]) for uri in server.uris]
        server.stop()
    assert not [p for p in ports if low <= p <= high]


def test_that_a_machine_whose_clients_take_every_port_still_gets_automatic_ports(monkeypatch):
    from rrtapf_flight.sim import server

    monkeypatch.setattr(server, "client_port_range", lambda: (1024, 65535))
    assert server.automatic_bases(3) == list(range(20000, 65534))
