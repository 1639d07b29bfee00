"""One suite for every implementation of the Link seam: the cflib link against the simulator,
the same link in a link worker process, and the trivial kinematic link. Each test gets a fresh
UAV on the floor below ``uav.start``."""

from __future__ import annotations

import inspect
import itertools
from collections.abc import Iterator

import pytest
from link_helpers import ZONE, open_link, wait_until

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link import (
    CrazyflieLink,
    KinematicLink,
    Link,
    PoseSample,
    SwarmLinks,
    run_preflight,
)
from rrtapf_flight.link.workerpool import LinkWorkerPool, WorkerLink
from rrtapf_flight.sim import SimDroneSpec, SimServer

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("link-protocol")]

PER_KIND = 8
"""Simulated drones per kind of link (one fresh drone per test)."""
DRONES = 2 * PER_KIND
STARTS = [(0.3 + 0.2 * (i % PER_KIND), 0.7 + 0.7 * (i // PER_KIND), 0.4) for i in range(DRONES)]


@pytest.fixture(scope="module")
def sim() -> Iterator[SimServer]:
    with SimServer(drones=[SimDroneSpec(start_m=s) for s in STARTS]) as server:
        yield server


@pytest.fixture(scope="module")
def fresh_index() -> dict[str, Iterator[int]]:
    return {"crazyflie": itertools.count(), "worker": itertools.count(PER_KIND)}


@pytest.fixture(scope="module")
def pool(sim: SimServer, toc_cache) -> Iterator[LinkWorkerPool]:
    """The second half of the drones, their links in two worker processes."""
    uavs = [(f"w{i}", sim.uris[i]) for i in range(PER_KIND, DRONES)]
    with LinkWorkerPool(uavs, 2, toc_cache_dir=toc_cache) as workers:
        yield workers


class Uav:
    """A link under test and the truth about its UAV (simulator ground truth, or the point)."""

    def __init__(self, link: Link, start: tuple[float, float, float], truth) -> None:
        self.link = link
        self.start = start
        self._truth = truth

    def position_m(self) -> tuple[float, float, float]:
        return self._truth()[0]

    def flying(self) -> bool:
        return self._truth()[1]

    def locked(self) -> bool:
        return self._truth()[2]


@pytest.fixture(params=["crazyflie", "worker", "kinematic"])
def uav(request, sim: SimServer, fresh_index, toc_cache) -> Iterator[Uav]:
    index = next(fresh_index[request.param]) if request.param != "kinematic" else 0
    start = STARTS[index]
    if request.param != "kinematic":
        if request.param == "crazyflie":
            assert index < PER_KIND, "raise PER_KIND"
            link: Link = open_link(f"cf{index}", sim.uris[index], toc_cache)
        else:
            assert index < DRONES, "raise PER_KIND"
            link = request.getfixturevalue("pool").links[index - PER_KIND]
            link.open(5.0)
            link.start_telemetry()

        def truth():
            t = sim.ground_truth()[index]
            return t.position_m, t.flying, t.locked
    else:
        kinematic = KinematicLink("k0", start_m=start)
        kinematic.open()
        kinematic.start_telemetry()
        link = kinematic

        def truth():
            return kinematic.true_position_m(), kinematic.flying, kinematic.locked

    yield Uav(link, start, truth)
    link.close()


def _protocol_members() -> dict[str, object]:
    return {
        name: member
        for name, member in vars(Link).items()
        if not name.startswith("_") and (callable(member) or isinstance(member, property))
    }


@pytest.mark.parametrize("implementation", [CrazyflieLink, WorkerLink, KinematicLink])
def test_that_every_implementation_satisfies_the_protocol(implementation) -> None:
    """Every method of the Link seam, with the same parameters (names, order, kinds and
    defaults) and the same return annotation; every property as a property."""
    if implementation is not WorkerLink:  # a worker link is made by its pool
        assert isinstance(implementation("cf0", "udp://127.0.0.1:19850"), Link)
    for name, member in _protocol_members().items():
        theirs = getattr(implementation, name)
        if isinstance(member, property):
            assert isinstance(theirs, property), name
            continue
        ours = inspect.signature(member)
        actual = inspect.signature(theirs)
        assert list(actual.parameters) == list(ours.parameters), name
        for p, q in zip(actual.parameters.values(), ours.parameters.values(), strict=True):
            assert (p.kind, p.default) == (q.kind, q.default), (name, p.name)
        assert str(actual.return_annotation) == str(ours.return_annotation), name


def test_that_a_new_link_reports_its_uav_on_the_floor_below_the_start(uav: Uav) -> None:
    pose = uav.link.wait_for_pose(2.0)

    assert pose.position_m == pytest.approx((uav.start[0], uav.start[1], 0.0), abs=0.02)
    status = uav.link.wait_for_status(2.0)
    assert status.can_fly and not status.is_flying and not status.is_locked
    assert uav.link.is_connected


def test_that_takeoff_then_land_goes_up_and_comes_back_down(uav: Uav) -> None:
    uav.link.takeoff(0.4, 1.0)

    assert wait_until(lambda: uav.position_m()[2] > 0.35, timeout_s=4.0)
    assert uav.flying()
    uav.link.land(0.0, 1.0)
    assert wait_until(lambda: not uav.flying(), timeout_s=4.0)
    assert uav.position_m()[2] < 0.02


def test_that_position_setpoints_bring_the_uav_to_the_target(uav: Uav) -> None:
    uav.link.takeoff(0.4, 1.0)
    assert wait_until(lambda: uav.position_m()[2] > 0.35, timeout_s=4.0)
    target = (uav.start[0] + 0.05, uav.start[1] - 0.3, 0.5)

    for _ in range(100):
        uav.link.send_position_setpoint(*target, yaw_deg=0.0)
        uav.link.wait_for_pose(1.0, after_s=uav.link.now() + 0.015)

    assert uav.position_m() == pytest.approx(target, abs=0.05)
    assert uav.link.latest_pose().position_m == pytest.approx(target, abs=0.06)
    uav.link.notify_setpoint_stop()
    uav.link.land(0.0, 1.0)
    assert wait_until(lambda: not uav.flying(), timeout_s=4.0)


def test_that_listeners_see_every_pose_in_order(uav: Uav) -> None:
    seen: list[PoseSample] = []
    uav.link.add_pose_listener(seen.append)

    def count() -> int:
        uav.link.latest_pose()  # the kinematic link produces samples when asked
        return len(seen)

    assert wait_until(lambda: count() >= 20, timeout_s=5.0)
    uav.link.remove_pose_listener(seen.append)

    stamps = [s.timestamp_ms for s in seen]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)


def test_that_emergency_stop_leaves_the_uav_down_and_locked(uav: Uav) -> None:
    uav.link.takeoff(0.4, 1.0)
    assert wait_until(lambda: uav.position_m()[2] > 0.35, timeout_s=4.0)

    uav.link.emergency_stop()

    assert wait_until(lambda: uav.position_m()[2] < 0.02 and uav.locked(), timeout_s=3.0)
    assert wait_until(lambda: uav.link.latest_status().is_locked, timeout_s=1.0)
    uav.link.takeoff(0.4, 1.0)  # a locked drone does not take off again
    assert not wait_until(lambda: uav.position_m()[2] > 0.05, timeout_s=0.5)


def test_that_preflight_passes_on_a_healthy_uav(uav: Uav) -> None:
    results = run_preflight(uav.link, expected_start_m=uav.start, zone=ZONE)

    assert all(r.ok for r in results), [r.message for r in results]


def test_that_a_closed_link_refuses_commands_naming_the_uav(uav: Uav) -> None:
    uav.link.close()

    assert not uav.link.is_open and not uav.link.is_connected
    with pytest.raises(LinkError, match=rf"UAV {uav.link.uav_id} \(.*\): link is not open"):
        uav.link.takeoff(0.4, 1.0)


def test_that_a_swarm_can_be_built_from_any_link_factory() -> None:
    starts = {"a": (0.5, 0.5, 0.4), "b": (1.0, 0.5, 0.4)}

    def factory(uav_id: str, uri: str, **options: object) -> KinematicLink:
        return KinematicLink(uav_id, uri, start_m=starts[uav_id], **options)

    with SwarmLinks.open(
        [("a", "radio://0/80/2M/E7E7E7E701"), ("b", "radio://0/80/2M/E7E7E7E702")],
        link_factory=factory,
    ) as swarm:
        results = swarm.preflight(starts, ZONE)
        assert all(link.is_connected for link in swarm)

    assert {uav: all(r.ok for r in rs) for uav, rs in results.items()} == {"a": True, "b": True}
    assert not any(link.is_open for link in swarm)
