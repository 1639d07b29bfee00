"""``rrtapf sim``: standalone simulator process, URIs on stdout, clean Ctrl-C, fault syntax."""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import numpy as np
import pytest
from cflib.crazyflie import Crazyflie
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

from rrtapf_flight.commands.sim import parse_fault
from rrtapf_flight.errors import UsageError
from rrtapf_flight.sim import LinkDrop, PacketLoss, SimDroneSpec, SimServer

pytestmark = pytest.mark.realtime

RRTAPF = [sys.executable, "-m", "rrtapf_flight.cli"]


def _free_base_port(n: int) -> int:
    probe = SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))] * n).start()
    base = probe.base_port
    probe.stop()
    return base


def test_that_rrtapf_sim_serves_cflib_and_stops_cleanly_on_ctrl_c():
    base = _free_base_port(2)
    proc = subprocess.Popen(
        [
            *RRTAPF,
            "sim",
            "--count",
            "2",
            "--base-port",
            str(base),
            "--json",
            "--fault",
            "1:loss=0.1",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        uris = json.loads(proc.stdout.readline())["uris"]
        assert uris == [f"udp://127.0.0.1:{base}", f"udp://127.0.0.1:{base + 1}"]
        with SyncCrazyflie(uris[1], cf=Crazyflie()) as scf:
            scf.wait_for_params()
            assert scf.cf.param.get_value("stabilizer.estimator") == "2"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
        assert "Traceback" not in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.parametrize(
    "argv",
    [
        ["sim"],
        ["sim", "--count", "0"],
        ["sim", "--count", "1", "--fault", "3:loss=0.5"],
        ["sim", "--count", "1", "--host", "0.0.0.0"],
        ["sim", "no-such-mission.yaml"],
        ["sim", "--count", "1", "--fault", "0:drop@inf"],
        ["sim", "--count", "1", "--base-port", "70000"],
        ["sim", "--count", "1", "--seed", "-1"],
    ],
)
def test_that_bad_sim_arguments_are_one_line_errors_with_status_2(argv):
    done = subprocess.run([*RRTAPF, *argv], capture_output=True, text=True, timeout=30)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_that_fault_options_parse_into_fault_objects():
    assert parse_fault("0:loss=0.25", 2) == (0, PacketLoss(0.25))
    assert parse_fault("1:drop=3", 2) == (1, LinkDrop(duration_s=3.0))
    assert parse_fault("1:drop", 2) == (1, LinkDrop())
    assert parse_fault("1:stall=0.3@2", 2) == (1, LinkDrop(duration_s=0.3))
    for bad in (
        "5:loss=0.1",
        "0:loss",
        "0:melt=1",
        "x:loss=1",
        "0:loss=2",
        "0:drop@nan",
        "0:latency=nan",
        "0:drop@-1",
        "0:stall=0",
        "0:low-battery=9",
    ):
        with pytest.raises(UsageError):
            parse_fault(bad, 2)


def test_that_count_drones_stand_a_metre_apart_so_example_scripts_cannot_collide_them():
    import argparse

    from rrtapf_flight.commands.sim import add_parser, build_server

    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    server = build_server(parser.parse_args(["sim", "--count", "4"]))
    starts = np.array([spec.start_m for spec in server.specs])
    gaps = np.linalg.norm(np.diff(starts, axis=0), axis=1)
    assert gaps.min() >= 1.0
