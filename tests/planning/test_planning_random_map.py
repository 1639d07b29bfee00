"""random_obstacles: inside the bounds, no overlaps, keep-outs respected, seeded."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rrtapf_flight.errors import PlanningError
from rrtapf_flight.mission import Box
from rrtapf_flight.planning.random_map import random_obstacles


def test_that_random_obstacles_fit_the_bounds_and_keep_their_gaps():
    starts = [np.array([5.0, 5.0]), np.array([15.0, 12.0])]
    keep_out = [Box(80, 100, 80, 100)] + [(s, 1.5) for s in starts]
    for seed in range(20):
        centers, radii = random_obstacles(
            np.random.default_rng(seed), 20, (0, 100, 0, 100), (2.0, 4.0), keep_out, min_gap_m=0.5
        )
        assert centers.shape == (20, 2) and radii.shape == (20,)
        assert np.all((radii >= 2.0) & (radii <= 4.0))
        assert np.all(centers - radii[:, None] >= 0) and np.all(centers + radii[:, None] <= 100)
        gaps = np.hypot(*(centers[:, None] - centers[None]).transpose(2, 0, 1))
        gaps -= radii[:, None] + radii[None, :]
        np.fill_diagonal(gaps, np.inf)
        assert gaps.min() >= 0.5
        for s in starts:
            assert np.all(np.hypot(*(centers - s).T) - radii >= 1.5 + 0.5)
        # out of the safe zone box by at least the gap
        dx = np.maximum(80 - centers[:, 0], 0)
        dy = np.maximum(80 - centers[:, 1], 0)
        assert np.all(np.hypot(dx, dy) - radii >= 0.5)


def test_that_the_same_generator_state_gives_the_same_layout():
    a = random_obstacles(np.random.default_rng(3), 10, (0, 100, 0, 100), (2, 4))
    b = random_obstacles(np.random.default_rng(3), 10, (0, 100, 0, 100), (2, 4))
    c = random_obstacles(np.random.default_rng(4), 10, (0, 100, 0, 100), (2, 4))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_that_an_impossible_layout_is_a_planning_error_not_a_hang():
    with pytest.raises(PlanningError, match="could not place obstacle"):
        random_obstacles(np.random.default_rng(0), 30, (0, 10, 0, 10), (2.0, 2.0))


def test_that_a_random_scenario_follows_the_mission_layout():
    from rrtapf_flight.mission import load_mission
    from rrtapf_flight.planning.random_map import random_scenario

    missions = Path(__file__).resolve().parents[2] / "missions"
    mission = load_mission(str(missions / "paper-high.yaml"))
    clearance = mission.planner.clearance_m
    for seed in range(10):
        starts, centers, radii = random_scenario(mission, np.random.default_rng(seed))
        assert starts.shape == (6, 2) and centers.shape == (20, 2) and radii.shape == (20,)
        assert np.all((starts >= 0.0) & (starts <= 30.0))
        pair = np.hypot(*(starts[:, None] - starts[None]).transpose(2, 0, 1))
        np.fill_diagonal(pair, np.inf)
        assert pair.min() >= 2 * clearance
        to_starts = np.hypot(*(centers[:, None] - starts[None]).transpose(2, 0, 1))
        assert np.all(to_starts - radii[:, None] >= clearance)
        # out of the safe zone [70, 100]^2
        gap = np.hypot(np.maximum(70.0 - centers[:, 0], 0), np.maximum(70.0 - centers[:, 1], 0))
        assert np.all(gap >= radii)
    a = random_scenario(mission, np.random.default_rng(3))
    b = random_scenario(mission, np.random.default_rng(3))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
