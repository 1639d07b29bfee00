"""Safety monitors: each condition gives one event with its reaction, once per occurrence."""

import numpy as np
import pytest

from rrtapf_flight.mission.model import Box
from rrtapf_flight.params.control import SafetyParams
from rrtapf_flight.runner.monitors import TickSnapshot, check

ZONE = Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5)
CENTERS = np.array([[1.0, 1.0]])
RADII = np.array([0.1])
HEIGHTS = np.array([1.5])


def snapshot(**overrides):
    fields = dict(
        uav_ids=("cf1", "cf2"),
        flying=np.array([True, True]),
        position_m=np.array([[0.3, 0.3, 0.5], [1.5, 0.3, 0.5]]),
        pose_age_s=np.array([0.01, 0.01]),
        battery_v=np.array([3.9, 3.9]),
        link_up=np.array([True, True]),
        consecutive_overruns=0,
    )
    fields.update(overrides)
    return TickSnapshot(**fields)


DEFAULTS = SafetyParams()


def run(snap, params=DEFAULTS, active=frozenset()):
    return check(snap, params, 0.15, ZONE, CENTERS, RADII, HEIGHTS, active)


def kinds(events):
    return sorted((e.kind, e.uav_id, e.reaction) for e in events)


def test_that_a_healthy_tick_raises_nothing():
    events, active = run(snapshot())
    assert events == [] and active == frozenset()


def test_that_each_condition_has_its_reaction():
    cases = [
        (dict(pose_age_s=np.array([0.2, 0.01])), ("stale_pose_hold", "cf1", "hold")),
        (dict(pose_age_s=np.array([0.9, 0.01])), ("stale_pose_land", "cf1", "land_uav")),
        (dict(battery_v=np.array([3.9, 3.0])), ("low_battery", "cf2", "land_uav")),
        (dict(link_up=np.array([False, True])), ("link_lost", "cf1", "land_all")),
        (
            dict(position_m=np.array([[2.1, 0.3, 0.5], [1.5, 0.3, 0.5]])),
            ("geofence", "cf1", "land_uav"),
        ),
        (
            dict(position_m=np.array([[1.0, 0.88, 0.5], [1.5, 0.3, 0.5]])),
            ("clearance", "cf1", "land_uav"),
        ),
        (
            dict(position_m=np.array([[0.3, 0.3, 0.5], [0.3, 0.4, 0.5]])),
            ("separation", "cf1/cf2", "land_all"),
        ),
        (dict(consecutive_overruns=1), ("loop_overrun", None, "none")),
        (dict(positioning_ok=np.array([True, False])), ("positioning_lost", "cf2", "land_uav")),
        (dict(consecutive_overruns=25), ("loop_overrun_abort", None, "land_all")),
    ]
    for overrides, expected in cases:
        events, _ = run(snapshot(**overrides))
        assert kinds(events) == [expected], overrides


def test_that_the_link_loss_policy_can_continue():
    events, _ = run(
        snapshot(link_up=np.array([False, True])), SafetyParams(on_link_loss="continue")
    )
    assert kinds(events) == [("link_lost", "cf1", "none")]


def test_that_vertical_separation_counts_and_obstacle_tops_can_be_overflown():
    stacked = np.array([[0.3, 0.3, 0.2], [0.3, 0.3, 0.5]])
    assert run(snapshot(position_m=stacked))[0] == []
    above = np.array([[1.0, 1.0, 1.6], [1.5, 0.3, 0.5]])
    events, _ = check(
        snapshot(position_m=above),
        SafetyParams(),
        0.15,
        Box(0.0, 2.0, 0.0, 2.0, 0.0, 2.0),
        CENTERS,
        RADII,
        HEIGHTS,
        frozenset(),
    )
    assert events == []


def test_that_a_lasting_condition_is_reported_once_and_again_after_it_clears():
    low = snapshot(battery_v=np.array([3.0, 3.9]))
    first, active = run(low)
    second, active = run(low, active=active)
    cleared, active = run(snapshot(), active=active)
    again, _ = run(low, active=active)
    assert len(first) == 1 and second == [] and cleared == [] and len(again) == 1


def test_that_uavs_not_flying_are_not_monitored():
    events, _ = run(snapshot(flying=np.array([False, True]), battery_v=np.array([1.0, 3.9])))
    assert events == []


def test_that_a_landing_uav_too_close_to_a_flying_one_is_a_separation_event():
    close = np.array([[0.3, 0.3, 0.5], [0.3, 0.4, 0.5]])
    snap = snapshot(flying=np.array([True, False]), position_m=close, in_air=np.array([True, True]))
    assert kinds(run(snap)[0]) == [("separation", "cf1/cf2", "land_all")]
    grounded = snapshot(
        flying=np.array([True, False]), position_m=close, in_air=np.array([True, False])
    )
    assert run(grounded)[0] == []


def test_that_the_closest_approach_is_3d_between_uavs_and_horizontal_to_obstacle_surfaces():
    from rrtapf_flight.runner.navigate import closest_approach_m

    points = np.array([[0.0, 0.0, 0.2], [0.3, 0.4, 0.2], [0.0, 0.0, 1.2]])
    separation, clearance = closest_approach_m(points, CENTERS, RADII)
    assert separation == pytest.approx(0.5)
    assert clearance == pytest.approx(np.hypot(0.7, 0.6) - 0.1)
    assert closest_approach_m(points[:1], CENTERS[:0], RADII[:0]) == (np.inf, np.inf)


@pytest.mark.parametrize(
    "centre_to_surface_m, fires", [(0.09, True), (0.094, True), (0.096, False), (0.2, False)]
)
def test_that_the_clearance_monitor_counts_the_uavs_radius(centre_to_surface_m, fires):
    """The default radius 0.065 m plus the 0.03 m clearance: it fires 9.5 cm from the surface,
    while the propellers are still 3 cm away (it used to fire at 3 cm, after contact)."""
    y = 1.0 - RADII[0] - centre_to_surface_m
    snap = snapshot(position_m=np.array([[1.0, y, 0.5], [1.5, 0.3, 0.5]]))
    events, _ = run(snap)
    assert [e.kind for e in events] == (["clearance"] if fires else [])


# ---- the edges of every threshold (mutation testing found each of them untested)


def test_that_a_pose_exactly_as_old_as_a_threshold_is_not_yet_past_it():
    p = SafetyParams(stale_pose_hold_s=0.125, stale_pose_land_s=0.5)
    at_hold = snapshot(pose_age_s=np.array([0.125, 0.01]))
    assert run(at_hold, p)[0] == []
    at_land = run(snapshot(pose_age_s=np.array([0.5, 0.01])), p)[0]
    assert kinds(at_land) == [("stale_pose_hold", "cf1", "hold")]
    past_land = run(snapshot(pose_age_s=np.array([0.5001, 0.01])), p)[0]
    assert kinds(past_land) == [("stale_pose_land", "cf1", "land_uav")]


def test_that_a_battery_exactly_at_the_threshold_is_not_low():
    p = SafetyParams(low_battery_v=3.25)
    assert run(snapshot(battery_v=np.array([3.25, 3.9])), p)[0] == []
    assert kinds(run(snapshot(battery_v=np.array([3.2499, 3.9])), p)[0]) == [
        ("low_battery", "cf1", "land_uav")
    ]


EDGE = 2**-10
"""Just past an edge (a binary fraction: the comparison is exact)."""


@pytest.mark.parametrize(
    "edge, past",
    [
        ((0.0, 1.0, 0.5), (-EDGE, 1.0, 0.5)),
        ((2.0, 1.0, 0.5), (2.0 + EDGE, 1.0, 0.5)),
        ((1.5, 0.0, 0.5), (1.5, -EDGE, 0.5)),
        ((1.5, 2.0, 0.5), (1.5, 2.0 + EDGE, 0.5)),
        ((1.5, 1.5, 0.0), (1.5, 1.5, -EDGE)),
        ((1.5, 1.5, 1.5), (1.5, 1.5, 1.5 + EDGE)),
    ],
)
def test_that_every_edge_of_the_flight_zone_is_inside(edge, past):
    def kinds_at(point):
        return [e.kind for e in run(snapshot(position_m=np.array([point, [1.5, 0.3, 0.5]])))[0]]

    assert kinds_at(edge) == []
    assert kinds_at(past) == ["geofence"]


EXACT = SafetyParams(uav_radius_m=0.0625, min_obstacle_clearance_m=0.03125)
"""Binary fractions: the clearance threshold is exactly 0.09375 m from the surface."""


def _clearance_events(y: float, z: float = 0.5, params: SafetyParams = EXACT) -> list:
    centers, radii, heights = np.array([[1.0, 1.0]]), np.array([0.125]), np.array([0.5])
    snap = snapshot(position_m=np.array([[1.0, y, z], [1.5, 0.3, 0.5]]))
    return check(snap, params, 0.15, ZONE, centers, radii, heights, frozenset())[0]


def test_that_a_uav_exactly_at_the_clearance_threshold_is_not_too_close():
    assert _clearance_events(1.0 - 0.125 - 0.09375) == []
    [event] = _clearance_events(1.0 - 0.125 - 0.09375 + EDGE)
    assert event.kind == "clearance"
    assert "centre 0.093 m" in event.message and "edge 0.030 m" in event.message


def test_that_the_clearance_is_measured_in_x_and_y():
    centers, radii, heights = np.array([[0.5, 1.0]]), np.array([0.1]), np.array([1.5])
    snap = snapshot(position_m=np.array([[0.65, 1.0, 0.5], [1.5, 0.3, 0.5]]))
    events = check(snap, SafetyParams(), 0.15, ZONE, centers, radii, heights, frozenset())[0]
    assert [e.kind for e in events] == ["clearance"]  # 5 cm from the surface along x


def test_that_an_obstacle_counts_up_to_and_including_its_top():
    assert [e.kind for e in _clearance_events(0.8, z=0.5)] == ["clearance"]  # at the top
    assert _clearance_events(0.8, z=0.5 + EDGE) == []  # just above it


def test_that_two_uavs_exactly_at_the_minimum_separation_are_not_too_close():
    at = np.array([[0.5, 0.5, 0.5], [0.5, 0.625, 0.5]])
    assert (
        check(
            snapshot(position_m=at),
            SafetyParams(),
            0.125,
            ZONE,
            CENTERS,
            RADII,
            HEIGHTS,
            frozenset(),
        )[0]
        == []
    )
    inside = np.array([[0.5, 0.5, 0.5], [0.5, 0.625 - EDGE, 0.5]])
    assert [
        e.kind
        for e in check(
            snapshot(position_m=inside),
            SafetyParams(),
            0.125,
            ZONE,
            CENTERS,
            RADII,
            HEIGHTS,
            frozenset(),
        )[0]
    ] == ["separation"]


def test_that_a_landing_uav_counts_for_separation_while_its_pose_is_no_older_than_the_limit():
    close = np.array([[0.3, 0.3, 0.5], [0.3, 0.4, 0.5]])
    p = SafetyParams(stale_pose_land_s=0.5)

    def events(age: float) -> list:
        snap = snapshot(
            flying=np.array([True, False]),
            position_m=close,
            pose_age_s=np.array([0.01, age]),
            in_air=np.array([True, True]),
        )
        return run(snap, p)[0]

    assert [e.kind for e in events(0.5)] == ["separation"]
    assert events(0.5001) == []


def test_that_a_uav_neither_flying_nor_landing_has_no_link_to_lose():
    grounded = snapshot(flying=np.array([False, True]), link_up=np.array([False, True]))
    assert run(grounded)[0] == []  # landing=None: only the flying ones are commanded
    landing = snapshot(
        flying=np.array([False, True]),
        link_up=np.array([False, True]),
        landing=np.array([True, False]),
    )
    assert kinds(run(landing)[0]) == [("link_lost", "cf1", "land_all")]


def test_that_near_a_moving_obstacle_the_clearance_monitor_reports_without_landing():
    centers, radii = np.array([[1.0, 1.0], [0.3, 1.7]]), np.array([0.125, 0.1])
    heights = np.array([0.5, 0.5])
    near_both = np.array([[1.0, 0.8, 0.4], [0.3, 1.55, 0.4]])
    snap = snapshot(position_m=near_both)
    moving = np.array([False, True])
    events, _ = check(snap, EXACT, 0.15, ZONE, centers, radii, heights, frozenset(), moving)
    by_uav = {e.uav_id: e for e in events}
    assert (by_uav["cf1"].kind, by_uav["cf1"].reaction) == ("clearance", "land_uav")
    assert (by_uav["cf2"].kind, by_uav["cf2"].reaction) == ("moving_obstacle_close", "none")
    assert by_uav["cf2"].message.startswith("centre 0.050 m from obstacle1's surface")
    named, _ = check(
        snap, EXACT, 0.15, ZONE, centers, radii, heights, frozenset(), moving, ["pole", "cart"]
    )
    # the obstacle by its mission name (a number was 0-based here and 1-based in replay)
    assert {e.uav_id: e for e in named}["cf2"].message.startswith(
        "centre 0.050 m from cart's surface"
    )
    assert by_uav["cf2"].message.endswith(
        ": the APF pushes it away (landing would leave it in the way)"
    )


def test_that_the_separation_test_is_the_distance_rule_at_the_limit_itself():
    """Pairs placed at the minimum separation in random directions (where rounding decides):
    an event exactly when the 3-D distance, as numpy computes it, is below the minimum."""
    rng = np.random.default_rng(5)
    minimum = 0.3
    for _ in range(300):
        a = rng.uniform(0.4, 1.6, 3) * [1.0, 1.0, 0.5]
        direction = rng.normal(size=3)
        b = a + minimum * direction / np.linalg.norm(direction)
        events, _ = check(
            snapshot(position_m=np.array([a, b])),
            DEFAULTS,
            minimum,
            ZONE,
            np.zeros((0, 2)),
            np.zeros(0),
            np.zeros(0),
            frozenset(),
        )
        delta = a - b
        expected = bool(np.sqrt(np.einsum("k,k->", delta, delta)) < minimum)
        assert any(e.kind == "separation" for e in events) == expected, (a, b)


def pole_and_cart(cart_velocity, active=frozenset(), duration_s=2.5):
    """cf1 8 cm from a fixed pole's surface, the cart 0.37 m below it moving at
    ``cart_velocity``: the monitors' events and active set."""
    return check(
        snapshot(position_m=np.array([[1.0, 0.82, 0.5], [1.8, 1.8, 0.5]])),
        DEFAULTS,
        0.15,
        ZONE,
        np.array([[1.0, 1.0], [1.0, 0.3]]),
        np.array([0.1, 0.15]),
        np.array([1.5, 1.5]),
        active,
        np.array([False, True]),
        ["pole", "cart"],
        np.array([[0.0, 0.0], cart_velocity]),
        duration_s,
    )


def test_that_near_a_pole_a_uav_in_a_moving_obstacles_way_keeps_flying_instead_of_landing():
    """Dynamic swarm, seed 0: cf3 landed 9.5 cm from a pole while the cart came at it, and the
    cart struck it during the descent. A landing must not leave a UAV in a moving obstacle's
    way: with the cart's sweep over the landing time reaching the spot the landing waits
    (logged); with the cart going away it lands."""

    def reaction(cart_velocity, duration_s=2.5):
        (event,) = pole_and_cart(cart_velocity, duration_s=duration_s)[0]
        assert event.uav_id == "cf1"
        return event.kind, event.reaction

    coming = pole_and_cart((0.0, 0.2))[0][0]  # 2.5 s at 0.2 m/s: 0.5 m, over the spot 0.52 m away
    assert (coming.kind, coming.reaction) == ("clearance_deferred", "none")
    assert "not landing while cart would pass over" in coming.message
    assert reaction((0.0, -0.2)) == ("clearance", "land_uav")  # going away
    assert reaction((0.2, 0.0)) == ("clearance", "land_uav")  # across, far from the spot
    assert reaction((0.0, 0.2), duration_s=1.0) == ("clearance", "land_uav")  # down first
    assert reaction((0.0, 0.0)) == ("clearance", "land_uav")  # standing still


def test_that_a_deferred_clearance_landing_happens_once_the_moving_obstacle_has_gone():
    active, seen = frozenset(), []
    for cart_velocity in [(0.0, 0.2)] * 3 + [(0.0, -0.2)] * 3:
        events, active = pole_and_cart(cart_velocity, active)
        seen.append([(e.kind, e.reaction) for e in events])
    assert seen == [[("clearance_deferred", "none")], [], [], [("clearance", "land_uav")], [], []]
