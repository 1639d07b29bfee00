"""The radio budget: packets per second per Crazyradio, and the warning before flight."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rrtapf_flight.link.budget import RADIO_CAPACITY_PPS, dongle, link_demand, radio_loads

RRTAPF = str(Path(sys.executable).with_name("rrtapf"))


def test_that_a_uav_at_the_default_rates_needs_120_exchanges_per_second():
    demand = link_demand(setpoint_hz=50, pose_hz=100)
    assert (demand.uplink_pps, demand.downlink_pps) == (60, 120)  # + pings and status
    assert demand.exchanges_pps == 120


@pytest.mark.parametrize("count, over", [(4, False), (5, True)])
def test_that_five_uavs_overload_one_radio_and_four_do_not(count, over):
    uavs = [(f"cf{k}", f"radio://0/80/2M/E7E7E7E70{k}") for k in range(count)]
    [load] = radio_loads(uavs, link_demand(50, 100))
    assert load.exchanges_pps == 120 * count and load.capacity_pps == RADIO_CAPACITY_PPS
    assert load.over_budget is over
    assert ("another Crazyradio" in load.line()) is over


def test_that_radios_are_counted_per_dongle_and_other_links_have_no_radio():
    uavs = [
        ("a", "radio://0/80/2M/E7E7E7E701"),
        ("b", "radio://1/90/2M/E7E7E7E702"),
        ("c", "radio://0/80/2M/E7E7E7E703"),
        ("d", "udp://127.0.0.1:19850"),
        ("e", "usb://0"),
    ]
    loads = radio_loads(uavs, link_demand(50, 100))
    assert [(load.radio, load.uav_ids) for load in loads] == [
        ("radio://0", ("a", "c")),
        ("radio://1", ("b",)),
    ]
    assert dongle("radio://E7E7E7E7E7/80/2M") == "radio://E7E7E7E7E7"


def _mission(tmp_path: Path, radios: list[int]) -> Path:
    uavs = "\n".join(
        f"  - {{id: cf{k}, uri: radio://{r}/80/2M/E7E7E7E70{k}, start: [{20 + 30 * k}, 20, 50]}}"
        for k, r in enumerate(radios)
    )
    path = tmp_path / "five.yaml"
    path.write_text(
        f"name: five\nunits: cm\nflight_zone: {{x: [0, 300], y: [0, 300], "
        f"z: [0, 150]}}\ngoal: [250, 250]\nsafe_zone: {{x: [200, 290], "
        f"y: [200, 290]}}\nuavs:\n{uavs}\n"
    )
    return path


def test_that_plan_prints_the_budget_and_warns_for_an_overloaded_radio(tmp_path):
    path = _mission(tmp_path, [0, 0, 0, 0, 0])
    text = subprocess.run([RRTAPF, "plan", str(path)], capture_output=True, text=True, timeout=60)
    assert text.returncode == 0, text.stderr
    assert "radio budget: WARNING: radio://0: 5 UAVs" in text.stdout
    document = json.loads(
        subprocess.run(
            [RRTAPF, "plan", str(path), "--json"], capture_output=True, text=True, timeout=60
        ).stdout
    )
    assert [(b["radio"], b["over_budget"]) for b in document["radio_budget"]] == [
        ("radio://0", True)
    ]


def test_that_fly_warns_before_connecting(tmp_path):
    result = subprocess.run(
        [
            RRTAPF,
            "fly",
            str(_mission(tmp_path, [0] * 5)),
            "--quiet",
            "--connect-timeout",
            "1",
            "--log",
            str(tmp_path / "f.mcap"),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    lines = result.stderr.strip().splitlines()
    assert lines[0].startswith("rrtapf: WARNING: radio://0: 5 UAVs"), result.stderr
    assert result.returncode == 1  # no Crazyradio on this machine: nothing flies


def test_that_the_crazyflies_of_tracked_obstacles_count_on_their_radio():
    from rrtapf_flight.link.budget import observer_demand

    uav, tracker = link_demand(50.0, 100.0), observer_demand(100.0)
    assert tracker.uplink_pps == 10.0 and tracker.downlink_pps == uav.downlink_pps
    loads = radio_loads(
        [("cf1", "radio://0/80/2M/E7E7E7E701")],
        uav,
        [("walker", "radio://0/80/2M/E7E7E7E7F1"), ("cart", "radio://1/80/2M/E7E7E7E7F2")],
        tracker,
    )
    assert [(load.radio, load.uav_ids, load.observers) for load in loads] == [
        ("radio://0", ("cf1", "walker"), 1),
        ("radio://1", ("cart",), 1),
    ]
    assert loads[0].exchanges_pps == uav.exchanges_pps + tracker.exchanges_pps
    assert "1 UAVs and 1 tracked obstacles (cf1, walker)" in loads[0].line()
    assert loads[1].line().startswith("radio://1: 1 tracked obstacles (cart)")
