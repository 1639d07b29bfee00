"""One real ``--sim`` flight for the replay tests, flown once per session.

Table III through real cflib against the simulator, with a fault injected mid-flight so that
the log holds safety events and a UAV that leaves the navigation: 2 s into the navigation cf3
stops receiving poses (it is held, then landed) while cf1 and cf2 fly on to the time limit.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from tick_actions import once_from

from rrtapf_flight.mission import load_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.sim import PacketLoss, SimServer

REPO = Path(__file__).resolve().parents[2]
TABLE3 = REPO / "missions" / "table3.yaml"
FAULT_TICK = 100


@pytest.fixture(scope="session")
def sim_flight(tmp_path_factory):
    """(log path, FlightReport) of the faulted Table III flight."""
    mission = load_mission(str(TABLE3))
    path = tmp_path_factory.mktemp("replay") / "table3-fault.mcap"
    sim = SimServer.from_mission(mission).start()

    inject = once_from(FAULT_TICK, lambda: sim.inject(2, PacketLoss(1.0, streams={"log"})))

    try:
        report = fly_mission(
            mission,
            FlightOptions(
                sim=True, status=False, log_path=str(path), on_tick=inject, time_limit_s=3.5
            ),
            sim_server=sim,
        )
    finally:
        sim.stop()
    return path, report
