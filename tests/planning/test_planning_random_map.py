"""random_obstacles: inside the bounds, no overlaps, keep-outs respected, seeded."""

from __future__ import annotations

import numpy as np
import pytest

from rrtapf_flight.errors import PlanningError
from rrtapf_flight.mission import Box
from rrtapf_flight.planning.random_map import random_obstacles


def test_that_random_obstacles_fit_the_bounds_and_keep_their_gaps():
    starts = [np.array([5.0, 5.0]), np.array([15.0, 12.0])]
    keep_out = [Box(80, 100, 80, 100)] + [(s, 1.5) for s in starts]
    for seed in range(20):
        centers, radii = random_obstacles(np.random.default_rng(seed), 20, (0, 100, 0, 100),
                                          (2.0, 4.0), keep_out, min_gap_m=0.5)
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
