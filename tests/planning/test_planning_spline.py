"""Catmull-Rom smoothing: end points, resampling, and the clearance guarantee with repair."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planning_worlds import (
    TABLE3_GOAL,
    TABLE3_RRT,
    TABLE3_STARTS,
    inside_zone,
    random_world,
    sampled_clearance,
    table3_world,
)

from rrtapf_flight.params.planning import RrtParams, SmoothingParams
from rrtapf_flight.planning.rrt import plan_rrt
from rrtapf_flight.planning.spline import (
    catmull_rom_point,
    path_length,
    shortcut_path,
    smooth_path,
)
from rrtapf_flight.planning.world import World2D

SPACING = SmoothingParams(spacing_m=0.01)


def check_smoothed(world, raw, smooth, clearance, spacing):
    assert np.array_equal(smooth[0], raw[0])
    assert np.array_equal(smooth[-1], raw[-1])
    assert inside_zone(world, smooth)
    assert world.segments_are_free(smooth[:-1], smooth[1:], clearance).all()
    assert sampled_clearance(world, smooth) >= clearance - 1e-9
    gaps = np.hypot(*np.diff(smooth, axis=0).T)
    assert np.all(gaps <= spacing * (1 + 1e-9))
    assert np.all(gaps > 0)


@pytest.mark.parametrize("seed", range(30))
def test_that_smoothed_table3_paths_keep_the_clearance_and_the_end_points(seed):
    world = table3_world()
    for start in TABLE3_STARTS:
        raw = plan_rrt(start, TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(seed)).path_m
        smooth = smooth_path(raw, world, SPACING, TABLE3_RRT.clearance_m)
        check_smoothed(world, raw, smooth, TABLE3_RRT.clearance_m, SPACING.spacing_m)
        assert path_length(smooth) <= path_length(raw)


@pytest.mark.parametrize("seed", range(12))
def test_that_smoothed_paths_on_random_maps_keep_the_clearance(seed):
    world, starts = random_world(seed)
    params = RrtParams(step_m=1.0, max_iterations=1000, goal_bias=0.1, clearance_m=1.0)
    smoothing = SmoothingParams(spacing_m=0.1)
    for start in starts:
        result = plan_rrt(start, np.array([85.0, 85.0]), world, params, np.random.default_rng(seed))
        if not result.solved:
            continue
        smooth = smooth_path(result.path_m, world, smoothing, 1.0)
        check_smoothed(world, result.path_m, smooth, 1.0, 0.1)


def corner_case():
    """A right-angle corner with a pole just below its first edge.

    A uniform Catmull-Rom spline passes a corner vertex along the bisector, so it dips below
    the edge before the corner (by 7 cm here, at x = 0.91) and into the pole's clearance ring.
    """
    world = World2D(0, 2, 0, 2, np.array([[0.9, 0.15]]), np.array([0.05]))
    raw = np.array([[0.2, 0.3], [1.2, 0.3], [1.2, 1.3]])
    return world, raw, 0.095  # the polygon keeps 0.1 m, so 0.095 m is achievable


def distance_to_polygon(points, polygon):
    a, b = polygon[:-1], polygon[1:]
    ab = b - a
    t = np.clip(((points[:, None, :] - a) * ab).sum(2) / (ab * ab).sum(1), 0, 1)
    closest = a + t[:, :, None] * ab
    return np.sqrt(((points[:, None, :] - closest) ** 2).sum(2)).min(1)


def test_that_the_plain_spline_of_the_corner_case_violates_the_clearance():
    world, raw, clearance = corner_case()
    padded = np.vstack([raw[:1], raw, raw[-1:]])
    t = np.linspace(0, 1, 200)
    curve = np.vstack([catmull_rom_point(*padded[j : j + 4], t) for j in range(2)])
    assert world.clearance(curve).min() < 0.05
    assert world.path_clearance(raw) == pytest.approx(0.1)


@pytest.mark.parametrize("rounds", [0, 1, 6])
def test_that_the_repair_restores_the_clearance_at_a_corner(rounds):
    world, raw, clearance = corner_case()
    params = SmoothingParams(spacing_m=0.01, shortcut=False, repair_rounds=rounds)
    smooth = smooth_path(raw, world, params, clearance)
    check_smoothed(world, raw, smooth, clearance, 0.01)


def test_that_the_repaired_corner_is_still_a_curve_not_the_raw_polygon():
    world, raw, clearance = corner_case()
    params = SmoothingParams(spacing_m=0.01, shortcut=False, repair_rounds=6)
    smooth = smooth_path(raw, world, params, clearance)
    assert distance_to_polygon(smooth, raw).max() > 0.01


def test_that_smoothing_keeps_at_most_the_clearance_the_raw_path_had():
    world, raw, _ = corner_case()
    # Asked for more than the raw path has (0.1 m), the guarantee is the raw path's clearance.
    smooth = smooth_path(raw, world, SmoothingParams(spacing_m=0.01, shortcut=False), 0.5)
    assert world.path_clearance(smooth) >= world.path_clearance(raw) - 1e-12


def test_that_shortcutting_keeps_only_nodes_that_block_the_line_of_sight():
    world = World2D(0, 10, 0, 10, np.array([[3.0, 7.0]]), np.array([1.0]))
    raw = np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [8.0, 1.0], [9.0, 5.0], [9.0, 9.0]])
    assert shortcut_path(raw, world, 0.5).tolist() == [[1.0, 1.0], [9.0, 9.0]]
    world2 = World2D(0, 10, 0, 10, np.array([[5.0, 4.0]]), np.array([1.5]))
    kept = shortcut_path(raw, world2, 0.5)
    assert kept[0].tolist() == [1.0, 1.0] and kept[-1].tolist() == [9.0, 9.0]
    assert 2 < kept.shape[0] < raw.shape[0]
    assert world2.segments_are_free(kept[:-1], kept[1:], 0.5).all()


def test_that_a_straight_raw_path_is_resampled_on_the_line():
    world = World2D(0, 10, 0, 10)
    raw = np.array([[0.0, 0.0], [0.5, 0.5], [1.0, 1.0]])
    smooth = smooth_path(raw, world, SmoothingParams(spacing_m=0.1), 0.0)
    assert np.allclose(smooth[:, 0], smooth[:, 1])
    assert smooth.shape[0] == 16  # sqrt(2) / 0.1 = 14.1: 15 full steps and the goal
    assert path_length(smooth) == pytest.approx(np.sqrt(2))


def test_that_smoothing_is_deterministic():
    world = table3_world()
    rng = np.random.default_rng(2)
    raw = plan_rrt(TABLE3_STARTS[0], TABLE3_GOAL, world, TABLE3_RRT, rng).path_m
    params = replace(SPACING, samples_per_segment=12)
    first = smooth_path(raw, world, params, 0.08)
    assert np.array_equal(first, smooth_path(raw, world, params, 0.08))


def max_turn_deg(path):
    d = np.diff(path, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    return float(np.degrees(np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi).max()))


def total_turn_deg(path):
    d = np.diff(path, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    return float(np.degrees(np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi).sum()))


def test_that_a_long_edge_before_a_short_one_gives_no_loop():
    # Uniform Catmull-Rom through chords of 9.9 and 0.5 swings past the corner in a loop;
    # the graded control points avoid it.
    world = World2D(-5, 15, -5, 5)
    raw = np.array([[0.0, 0.0], [9.9, 0.0], [10.0, 0.5]])
    padded = np.vstack([raw[:1], raw, raw[-1:]])
    t = np.linspace(0, 1, 400)
    plain = np.vstack([catmull_rom_point(*padded[j : j + 4], t) for j in range(2)])
    assert total_turn_deg(plain) > 180.0 and plain[:, 0].max() > 10.5
    smooth = smooth_path(raw, world, SmoothingParams(spacing_m=0.05, shortcut=False), 0.0)
    # The polygon turns by atan(0.5 / 0.1) = 78.7 degrees.
    assert total_turn_deg(smooth) < 120.0
    assert smooth[:, 0].max() < 10.1


@pytest.mark.parametrize("seed", range(20))
def test_that_smoothed_table3_paths_have_no_cusps(seed):
    world = table3_world()
    for start in TABLE3_STARTS:
        raw = plan_rrt(start, TABLE3_GOAL, world, TABLE3_RRT, np.random.default_rng(seed)).path_m
        assert max_turn_deg(smooth_path(raw, world, SPACING, TABLE3_RRT.clearance_m)) < 90.0


def test_that_wide_clearance_table3_paths_have_no_hook_before_the_goal():
    # With 15 cm clearance the three rings overlap; forwards-only shortcutting then kept a node
    # just before the goal for some seeds (a 45 degree turn between two 1 cm samples).
    world = table3_world()
    params = replace(TABLE3_RRT, clearance_m=0.15)
    worst = 0.0
    for seed in range(40):
        children = np.random.SeedSequence(seed).spawn(3)  # as plan_paths draws (seed 35: a hook)
        for start, child in zip(TABLE3_STARTS, children, strict=True):
            raw = plan_rrt(start, TABLE3_GOAL, world, params, np.random.default_rng(child)).path_m
            smooth = smooth_path(raw, world, SPACING, params.clearance_m)
            worst = max(worst, max_turn_deg(smooth))
    assert worst < 20.0
