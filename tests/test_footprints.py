"""Footprints of downed UAVs and landing spots clear of them (pure geometry)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rrtapf_flight.planning.world import World2D
from rrtapf_flight.runner.footprints import (
    LOST_COAST_S,
    WAY_TOLERANCE_M,
    Footprint,
    clear_spot,
    roomy_spot,
)

LOW, HIGH = (0.1, 0.1), (1.9, 1.9)


def test_that_a_point_footprint_is_nearest_at_itself():
    f = Footprint.point("cf1", (1.0, 1.0))
    assert f.nearest_m(np.array([1.3, 1.4])) == pytest.approx((1.0, 1.0))


def test_that_a_coasting_footprint_runs_along_the_last_velocity_until_the_fall():
    f = Footprint.coasting("cf1", (1.0, 1.0), (0.2, -0.1))
    assert f.b_m == pytest.approx((1.0 + 0.2 * LOST_COAST_S, 1.0 - 0.1 * LOST_COAST_S))
    assert f.nearest_m(np.array([1.3, 0.9])) == pytest.approx((1.28, 0.86), abs=1e-9)
    assert f.nearest_m(np.array([0.0, 1.0])) == pytest.approx((1.0, 1.0))  # before its start
    assert f.nearest_m(np.array([5.0, 0.0])) == pytest.approx(f.b_m)  # past its end
    assert Footprint.coasting("cf1", (1.0, 1.0), (math.nan, 0.1)).b_m == pytest.approx(
        (1.0, 1.0 + 0.1 * LOST_COAST_S)
    )


def test_that_a_spot_already_clear_is_kept():
    assert clear_spot((1.0, 1.0), [Footprint.point("cf1", (1.3, 1.0))], 0.25, LOW, HIGH) is None
    assert clear_spot((1.0, 1.0), [], 0.25, LOW, HIGH) is None


@pytest.mark.parametrize("gap_m", [0.0, 0.05, 0.2, 0.2499])
def test_that_a_spot_too_close_moves_no_further_than_it_must(gap_m):
    spot, cleared = clear_spot(
        (1.0 + gap_m, 1.0), [Footprint.point("cf1", (1.0, 1.0))], 0.25, LOW, HIGH
    )
    assert cleared == "cf1"
    assert math.dist(spot, (1.0, 1.0)) >= 0.25
    assert math.dist(spot, (1.0 + gap_m, 1.0)) <= 0.25 - gap_m + 0.025 + 1e-9  # one ring step


def test_that_the_spot_clears_every_footprint_and_stays_in_the_zone():
    footprints = [
        Footprint.point("cf1", (1.0, 1.0)),
        Footprint.point("cf2", (1.3, 1.0)),
        Footprint.coasting("cf3", (1.6, 0.8), (0.0, 0.1)),
    ]
    spot, cleared = clear_spot((1.15, 1.0), footprints, 0.25, LOW, HIGH)
    assert cleared in ("cf1", "cf2")
    assert all(math.dist(spot, f.nearest_m(np.array(spot))) >= 0.25 for f in footprints)
    corner, _ = clear_spot((0.15, 0.15), [Footprint.point("cf1", (0.3, 0.3))], 0.25, LOW, HIGH)
    assert LOW[0] <= corner[0] <= HIGH[0] and LOW[1] <= corner[1] <= HIGH[1]


def test_that_a_spot_on_a_coasting_path_moves_sideways():
    path = Footprint.coasting("cf1", (1.0, 1.0), (0.2, 0.0))  # to (1.5, 1.0)
    spot, _ = clear_spot((1.25, 1.0), [path], 0.25, LOW, HIGH)
    assert spot[0] == pytest.approx(1.25) and abs(spot[1] - 1.0) == pytest.approx(0.25)


def test_that_with_no_clear_spot_in_reach_the_widest_gap_is_taken():
    crowd = [
        Footprint.point(f"cf{k}", (x, y))
        for k, (x, y) in enumerate(
            (x, y) for x in np.arange(0.1, 2.0, 0.1) for y in np.arange(0.1, 2.0, 0.1)
        )
    ]
    spot, _ = clear_spot((1.0, 1.0), crowd, 0.25, LOW, HIGH)
    assert LOW[0] <= spot[0] <= HIGH[0]


# ---- what mutation testing (tools/mutate.py --only runner/footprints.py) found untested

WIDE = (-10.0, -10.0), (10.0, 10.0)


def test_that_a_lost_uav_coasts_two_and_a_half_seconds_the_watchdog_and_its_fall():
    f = Footprint.coasting("cf1", (1.0, 1.0), (0.5, 0.25))
    assert f.b_m == (1.0 + 0.5 * 2.5, 1.0 + 0.25 * 2.5)


def test_that_a_spot_exactly_a_clearance_away_is_clear():
    assert clear_spot((1.25, 1.0), [Footprint.point("cf1", (1.0, 1.0))], 0.25, *WIDE) is None


def test_that_a_spot_is_searched_on_rings_a_tenth_of_the_clearance_apart_in_16_directions():
    here_east, here_north = (1.125, 1.0), (1.0, 1.125)  # 0.125 from the footprint
    pad = [Footprint.point("cf1", (1.0, 1.0))]
    spot, _ = clear_spot(here_east, pad, 0.25, *WIDE)
    assert spot == (1.25, 1.0)  # the fifth ring (0.125), straight on: exactly 0.25 away
    spot, _ = clear_spot(here_north, pad, 0.25, *WIDE)
    assert spot == pytest.approx((1.0, 1.25), abs=1e-15)  # a quarter turn is one of the 16
    here_3d = (1.125, 1.0, 0.4)  # a pose's z is ignored
    assert clear_spot(here_3d, pad, 0.25, *WIDE) == clear_spot(here_east, pad, 0.25, *WIDE)


def test_that_the_widest_gap_is_the_fallback_when_the_zone_holds_no_clear_spot():
    low, high = (0.9, 0.9), (1.1, 1.2)  # the far corners are hypot(0.1, 0.2) = 0.224 away
    spot, cleared = clear_spot((1.0, 1.0), [Footprint.point("cf1", (1.0, 1.0))], 0.25, low, high)
    assert cleared == "cf1"
    assert math.dist(spot, (1.0, 1.0)) == pytest.approx(math.hypot(0.1, 0.2), abs=1e-12)


def test_that_the_search_reaches_four_clearances_and_no_further():
    # a 1.52 m square filled with coasting paths 5 cm apart: clear only 0.25 m outside it,
    # 1.01 m from its centre, just past four clearances (1.0 m): the widest gap is taken
    fill = [Footprint("cf1", (-0.76, y), (0.76, y)) for y in np.linspace(-0.76, 0.76, 31).tolist()]
    spot, _ = clear_spot((0.0, 0.0), fill, 0.25, *WIDE)
    gap = min(math.dist(spot, f.nearest_m(np.array(spot))) for f in fill)
    assert gap < 0.25
    assert math.dist(spot, (0.0, 0.0)) <= 1.0 + 1e-12


def test_that_poses_velocities_and_bounds_in_3d_use_their_x_and_y():
    f = Footprint.coasting("cf1", (1.0, 2.0, 0.3), (0.5, 0.25, -1.0))
    assert (f.a_m, f.b_m) == ((1.0, 2.0), (1.0 + 0.5 * 2.5, 2.0 + 0.25 * 2.5))
    pad = [Footprint.point("cf1", (1.0, 1.0))]
    spot, _ = clear_spot((1.125, 1.0, 0.4), pad, 0.25, (-10.0, -10.0, 0.0), (10.0, 10.0, 2.0))
    assert spot == (1.25, 1.0)


def test_that_the_spot_and_the_move_to_it_keep_clear_of_the_obstacles():
    """table3 with cf2's link dropped 3 s in (`rrtapf rehearse`, case 1:drop@3): cf1 was sent
    0.19 m clear of cf2 and its propellers touched a pole 0.1 m wide on the way (0.0646 m
    from the pole's surface, under a Crazyflie's 6.5 cm radius)."""
    here = (0.804, 1.414)
    down = [Footprint.coasting("cf2", (0.528, 0.86), (0.13, 0.283))]  # its last pose, lost
    pole = World2D(0.0, 2.0, 0.0, 2.0, np.array([[1.0, 1.2]]), np.array([0.1]))
    keep = 0.095  # safety.uav_radius + safety.min_obstacle_clearance
    blind, _ = clear_spot(here, down, 0.25, LOW, HIGH)
    assert math.dist(blind, (1.0, 1.2)) - 0.1 < keep  # without the obstacles: into the pole
    spot, cleared = clear_spot(here, down, 0.25, LOW, HIGH, obstacles=pole, keep_m=keep)
    assert cleared == "cf2" and math.dist(spot, down[0].nearest_m(np.array(spot))) >= 0.25
    along = np.linspace(here, spot, 200)
    assert np.min(np.hypot(*(along - (1.0, 1.2)).T)) - 0.1 >= keep
    # boxed in by obstacles all round: it lands where it is rather than into one
    angles = np.linspace(0, 2 * math.pi, 12, endpoint=False)
    ring = np.column_stack([0.804 + 0.2 * np.cos(angles), 1.414 + 0.2 * np.sin(angles)])
    boxed = World2D(0.0, 2.0, 0.0, 2.0, ring, np.full(12, 0.09))
    assert clear_spot(here, down, 0.25, LOW, HIGH, obstacles=boxed, keep_m=keep) is None


POLE = World2D(0.0, 2.0, 0.0, 2.0, np.array([[1.0, 1.0]]), np.array([0.1]))


def test_that_a_uav_going_blind_beside_a_pole_is_given_room_for_its_drift():
    """swarm10 rehearsal, 5:lighthouse-loss@6: blind 16 cm from a pole's surface, it drifted
    into the pole coming straight down. The spot for its descent has the room, as near as
    can be, and the move there never comes nearer the pole."""
    here = (1.0, 0.74)  # 0.16 m from the pole's surface
    spot = roomy_spot(here, POLE, 0.2, LOW, HIGH)
    assert POLE.clearance(np.array(spot))[0] >= 0.2 - 1e-12
    assert math.dist(spot, here) == pytest.approx(
        0.04
    )  # the first ring with the room (0.16 + 0.04)
    assert spot[1] < here[1]  # away from the pole
    along = np.linspace(here, spot, 100)
    assert POLE.clearance(along).min() >= POLE.clearance(np.array(here))[0] - 1e-12
    assert roomy_spot((1.0, 0.6), POLE, 0.2, LOW, HIGH) is None  # room already: straight down


def test_that_the_blind_spot_keeps_clear_of_the_other_uavs():
    here = (1.0, 0.74)
    other = (1.0, 0.55)  # another UAV right where the room is
    spot = roomy_spot(here, POLE, 0.2, LOW, HIGH, [other], 0.25)
    assert math.dist(spot, other) >= math.dist(here, other) - 1e-12  # never nearer it
    assert POLE.clearance(np.array(spot))[0] > POLE.clearance(np.array(here))[0]
    # boxed in: a ring of poles round it, no spot with more room within reach
    angles = np.linspace(0, 2 * math.pi, 12, endpoint=False)
    ring = np.column_stack([1.0 + 0.2 * np.cos(angles), 1.0 + 0.2 * np.sin(angles)])
    boxed = World2D(0.0, 2.0, 0.0, 2.0, ring, np.full(12, 0.09))
    assert roomy_spot((1.0, 1.0), boxed, 0.2, LOW, HIGH) is None


def test_that_no_point_of_the_move_to_the_blind_spot_comes_nearer_another_uav():
    """The check at the spot alone let the move pass 1.8 cm nearer a UAV than it started
    (the review's search); every point of the way now keeps the distance."""
    here = np.array([1.0, 0.74])
    rng = np.random.default_rng(0)
    for _ in range(2000):
        other = here + rng.uniform(-0.4, 0.4, 2)
        start_gap = float(np.hypot(*(other - here)))
        spot = roomy_spot(here, POLE, 0.2, LOW, HIGH, [other], 0.25)
        if spot is None:
            continue
        way = np.linspace(here, spot, 200)
        assert np.hypot(*(way - other).T).min() >= min(start_gap, 0.25) - WAY_TOLERANCE_M - 1e-9


def test_that_a_uav_just_outside_the_zone_margin_still_gets_its_room():
    """A table3 flight: cf3 went blind 2 mm outside the zone's margin, 16 cm from a pole; every
    move away was clipped back inside first, 0.1 mm nearer the pole, and none was taken."""
    world = World2D(0.0, 2.0, 0.0, 2.0, np.array([[0.44, 0.36]]), np.array([0.1]))
    here = (0.4366, 0.0977)
    spot = roomy_spot(here, world, 0.2, (0.1, 0.1), (1.9, 1.9))
    assert spot is not None and world.clearance(np.array(spot))[0] >= 0.2


def test_that_a_blind_uavs_footprint_is_spread_by_its_drift():
    """Rehearsal swarm10 9:lighthouse-loss@6: cf10 came down blind 10 cm from where cf1 then
    landed on it; by the spot its descent held it was more than the landing clearance away.
    Its footprint is spread by the drift it may have had (``safety.blind_room``)."""
    blind = Footprint.point("cf10", (1.0, 1.0), spread_m=0.2)
    here = (1.0, 1.3)  # 0.3 m from the spot: clear of a point, not of a spread one
    assert clear_spot(here, [Footprint.point("cf10", (1.0, 1.0))], 0.25, LOW, HIGH) is None
    spot, cleared = clear_spot(here, [blind], 0.25, LOW, HIGH)
    assert cleared == "cf10" and math.dist(spot, (1.0, 1.0)) >= 0.45 - 1e-9
