"""Fixtures for the simulator tests: real cflib over loopback UDP, servers on free ports."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import cflib.crtp
import pytest
from cflib.crazyflie import Crazyflie
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
from sim_helpers import close_all

from rrtapf_flight.sim import CylinderSpec, SimDroneSpec, SimServer


@pytest.fixture(scope="session", autouse=True)
def _cflib_drivers() -> None:
    cflib.crtp.init_drivers()


@pytest.fixture
def make_server() -> Iterator[Callable[..., SimServer]]:
    """``make_server(n=1, obstacles=(), **opts)``: a started server on free ports."""
    servers: list[SimServer] = []

    def make(
        n: int = 1, obstacles: tuple[CylinderSpec, ...] = (), starts: Any = None, **opts: Any
    ) -> SimServer:
        starts = starts or [(0.5 * i, 0.0, 0.0) for i in range(n)]
        server = SimServer([SimDroneSpec(start_m=s) for s in starts], list(obstacles), **opts)
        servers.append(server.start())
        return server

    yield make
    for server in servers:
        server.stop()


@pytest.fixture
def connect() -> Iterator[Callable[..., SyncCrazyflie]]:
    """``connect(uri, cache_dir=None)``: an open, fully connected SyncCrazyflie."""
    links: list[SyncCrazyflie] = []

    def open_link(uri: str, cache_dir: str | None = None) -> SyncCrazyflie:
        scf = SyncCrazyflie(uri, cf=Crazyflie(rw_cache=cache_dir))
        scf.open_link()
        links.append(scf)
        scf.wait_for_params()
        return scf

    yield open_link
    close_all(links)
