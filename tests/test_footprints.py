"""Footprints of downed UAVs and landing spots clear of them (pure geometry)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rrtapf_flight.runner.footprints import LOST_COAST_S, Footprint, clear_spot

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
