"""The simulator in a child process answers like the in-process server."""

import os
import signal
import time

import pytest
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

from rrtapf_flight.link.crazyflie_link import CrazyflieLink
from rrtapf_flight.sim import LowBattery, SimDroneSpec, SimProcess

pytestmark = pytest.mark.realtime


def test_that_a_child_process_simulator_flies_like_the_in_process_one():
    with SimProcess(
        [SimDroneSpec(start_m=(0.5, 0.5, 0.4)), SimDroneSpec(start_m=(1.0, 0.5, 0.4))]
    ) as sim:
        assert len(sim.uris) == 2 and all(u.startswith("udp://127.0.0.1:") for u in sim.uris)
        truth = sim.ground_truth()
        assert truth[1].position_m[:2] == (1.0, 0.5) and not truth[1].flying
        with CrazyflieLink("cf1", sim.uris[0]) as link:
            link.start_telemetry()
            link.takeoff(0.4, 1.0)
            deadline = time.monotonic() + 5.0
            while sim.ground_truth()[0].position_m[2] < 0.35 and time.monotonic() < deadline:
                time.sleep(0.05)
            assert sim.ground_truth()[0].position_m[2] >= 0.35
            sim.inject(0, LowBattery(3.0))
            time.sleep(0.3)
            assert link.latest_status().battery_v < 3.3
            link.land(0.0, 1.0)
        assert sim.time_s() > 0


def test_that_the_child_ignores_ctrl_c_so_that_the_runner_can_land_its_drones():
    sim = SimProcess([SimDroneSpec(start_m=(0.5, 0.5, 0.4))]).start()
    try:
        os.kill(sim.pid, signal.SIGINT)
        time.sleep(0.3)
        assert sim.running
        with SyncCrazyflie(sim.uris[0]):
            pass
    finally:
        sim.stop()
    assert not sim.running
