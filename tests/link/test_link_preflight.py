"""Preflight against simulated drones: a healthy one passes, each injected fault fails the check
it should, with a message that names the UAV and says why."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from link_helpers import ZONE, open_link

from rrtapf_flight.errors import PreflightError
from rrtapf_flight.link import (
    CHECKS,
    CrazyflieLink,
    PreflightParams,
    PreflightResult,
    SwarmLinks,
    require_ok,
    run_preflight,
)
from rrtapf_flight.mission.model import Box
from rrtapf_flight.sim import LighthouseLoss, LowBattery, SimDroneSpec, SimServer

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("link-preflight")]

STARTS = [(0.3 + 0.3 * i, 0.5, 0.4) for i in range(6)]
HEALTHY, LOW_BATTERY, NO_LIGHTHOUSE, FAR, NOT_CONVERGING, QUIET = range(6)


@pytest.fixture(scope="module")
def sim() -> Iterator[SimServer]:
    with SimServer(drones=[SimDroneSpec(start_m=s) for s in STARTS]) as server:
        server.inject(LOW_BATTERY, LowBattery(3.5))
        server.inject(NO_LIGHTHOUSE, LighthouseLoss())
        server.inject(NOT_CONVERGING, LighthouseLoss())
        yield server


@pytest.fixture
def links(sim: SimServer, toc_cache: str) -> Iterator[dict[int, CrazyflieLink]]:
    opened: dict[int, CrazyflieLink] = {}

    def get(index: int, telemetry: bool = True) -> CrazyflieLink:
        opened[index] = open_link(f"cf{index}", sim.uris[index], toc_cache, telemetry=telemetry)
        return opened[index]

    yield get  # type: ignore[misc]
    for link in opened.values():
        link.close()


def by_check(results: list[PreflightResult]) -> dict[str, PreflightResult]:
    return {r.check: r for r in results}


def test_that_a_healthy_drone_passes_every_check(links) -> None:
    link = links(HEALTHY)

    results = run_preflight(link, expected_start_m=STARTS[HEALTHY], zone=ZONE)

    assert [r.check for r in results] == list(CHECKS)
    assert all(r.ok for r in results), [r.message for r in results]
    assert all(r.uav_id == "cf0" for r in results)
    checks = by_check(results)
    assert checks["battery"].value == pytest.approx(4.1, abs=0.1)
    assert checks["lighthouse"].value == 2
    assert checks["estimator"].value > 0  # seconds from reset to convergence
    assert checks["start"].value < 0.05
    require_ok(results)  # does not raise


def test_that_a_low_battery_fails_the_battery_check_with_its_voltage(links) -> None:
    link = links(LOW_BATTERY)

    results = by_check(run_preflight(link, expected_start_m=STARTS[LOW_BATTERY], zone=ZONE))

    battery = results["battery"]
    assert not battery.ok
    assert battery.value == pytest.approx(3.5, abs=0.05)
    assert battery.message == f"battery {battery.value:.2f} V is below 3.70 V: charge or swap it"
    assert results["estimator"].ok and results["start"].ok  # the other checks still ran


def test_that_the_battery_threshold_is_a_parameter(links) -> None:
    link = links(LOW_BATTERY)

    results = by_check(
        run_preflight(
            link,
            expected_start_m=STARTS[LOW_BATTERY],
            zone=ZONE,
            params=PreflightParams(min_battery_v=3.4),
        )
    )

    assert results["battery"].ok


def test_that_a_lost_lighthouse_fails_and_skips_the_estimator(links) -> None:
    link = links(NO_LIGHTHOUSE)

    results = by_check(run_preflight(link, expected_start_m=STARTS[NO_LIGHTHOUSE], zone=ZONE))

    assert not results["lighthouse"].ok
    assert results["lighthouse"].value == 0
    assert results["lighthouse"].message == (
        "Lighthouse status 0 (no base station received); needs >= 2"
    )
    assert [results[c].ok for c in ("estimator", "zone", "start")] == [False] * 3
    assert results["estimator"].message.startswith("not run")
    with pytest.raises(PreflightError) as caught:
        require_ok(list(results.values()))
    assert caught.value.uav_id == "cf2"
    assert str(caught.value) == (
        "preflight cf2: lighthouse: Lighthouse status 0 (no base station received); needs >= 2"
    )


def test_that_an_estimator_that_never_settles_fails_within_its_timeout(links) -> None:
    link = links(NOT_CONVERGING)
    params = PreflightParams(require_lighthouse=False, estimator_timeout_s=1.5)

    results = by_check(
        run_preflight(link, expected_start_m=STARTS[NOT_CONVERGING], zone=ZONE, params=params)
    )

    estimator = results["estimator"]
    assert not estimator.ok
    assert estimator.message.startswith("UAV cf4 (udp://")
    assert "estimator did not converge within 1.5 s" in estimator.message
    assert results["zone"].message.startswith("not run")


def test_that_a_drone_far_from_its_start_point_fails_the_start_check(links) -> None:
    link = links(FAR)
    expected = (STARTS[FAR][0] + 0.6, STARTS[FAR][1] + 0.8, 0.4)  # 1.0 m away

    results = by_check(run_preflight(link, expected_start_m=expected, zone=ZONE))

    start = results["start"]
    assert results["zone"].ok and not start.ok
    assert start.value == pytest.approx(1.0, abs=0.03)
    assert f"{start.value:.2f} m from the start point" in start.message  # noisy pose: ~1 m
    assert "tolerance 0.15 m" in start.message


def test_that_a_drone_outside_the_flight_zone_fails_the_zone_check(links) -> None:
    link = links(FAR)
    zone = Box(1.0, 2.0, 1.0, 2.0, 0.0, 1.5)

    results = by_check(run_preflight(link, expected_start_m=STARTS[FAR], zone=zone))

    assert not results["zone"].ok
    assert "outside the flight zone x 1..2, y 1..2, z 0..1.5 m" in results["zone"].message
    assert results["start"].ok


def test_that_without_telemetry_every_check_fails_within_its_timeout(links) -> None:
    link = links(QUIET, telemetry=False)

    results = run_preflight(
        link,
        expected_start_m=STARTS[QUIET],
        zone=ZONE,
        params=PreflightParams(status_timeout_s=0.3),
    )

    assert [r.ok for r in results] == [False] * len(CHECKS)
    assert "no status sample within 0.3 s" in results[0].message


def test_that_a_swarm_runs_preflight_on_every_uav_in_parallel(sim: SimServer, toc_cache) -> None:
    indices = (HEALTHY, LOW_BATTERY, FAR)
    uavs = [(f"cf{i}", sim.uris[i]) for i in indices]
    starts = {f"cf{i}": STARTS[i] for i in indices}

    with SwarmLinks.open(uavs, timeout_s=5.0, toc_cache_dir=toc_cache) as swarm:
        results = swarm.preflight(starts, ZONE)

    assert list(results) == ["cf0", "cf1", "cf3"]
    failed = {uav: [r.check for r in rs if not r.ok] for uav, rs in results.items()}
    assert failed == {"cf0": [], "cf1": ["battery"], "cf3": []}


@pytest.mark.parametrize(
    "battery_v, ok", [(3.7, True), (3.7001, True), (3.6999, False), (3.0, False)]
)
def test_that_the_battery_check_passes_at_its_threshold_and_fails_just_below(battery_v, ok):
    from rrtapf_flight.link import KinematicLink

    link = KinematicLink("k0", start_m=(0.5, 0.5, 0.0), battery_v=battery_v)
    with link:
        link.start_telemetry()
        results = {
            r.check: r
            for r in run_preflight(
                link,
                expected_start_m=(0.5, 0.5, 0.3),
                zone=ZONE,
                params=PreflightParams(min_battery_v=3.7),
            )
        }
    assert results["battery"].ok is ok, results["battery"].message
