"""Eqs. 1, 2 and 3 of the paper against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from rrtapf_flight.planning.rrt import nearest_node, steer
from rrtapf_flight.planning.spline import catmull_rom_point


def test_that_eq1_steps_epsilon_along_the_unit_vector_towards_the_sample():
    # x_rand - x_nearest = (3, 4), norm 5: x_new = (1, 1) + 1 * (0.6, 0.8)
    assert steer(np.array([1.0, 1.0]), np.array([4.0, 5.0]), 1.0) == pytest.approx([1.6, 1.8])
    # epsilon 2.5 along (-6, 8)/10
    assert steer(np.array([0.0, 0.0]), np.array([-6.0, 8.0]), 2.5) == pytest.approx([-1.5, 2.0])


def test_that_eq1_stops_at_a_sample_closer_than_one_step():
    assert steer(np.array([0.0, 0.0]), np.array([0.3, 0.4]), 1.0) == pytest.approx([0.3, 0.4])


def test_that_eq2_picks_the_node_with_the_smallest_euclidean_distance():
    nodes = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0], [5.0, 5.0]])
    # distances to (1.9, 0.2): 1.910, 0.2236, 1.2042, 5.8
    assert nearest_node(nodes, np.array([1.9, 0.2])) == 1
    # distances to (1.2, 1.5): 1.921, 1.700, 0.539, 5.22
    assert nearest_node(nodes, np.array([1.2, 1.5])) == 2


P0, P1, P2, P3 = (np.array(p) for p in ([0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, 3.0]))


def test_that_eq3_passes_through_its_two_inner_control_points():
    assert catmull_rom_point(P0, P1, P2, P3, 0.0) == pytest.approx(P1)
    assert catmull_rom_point(P0, P1, P2, P3, 1.0) == pytest.approx(P2)


def test_that_eq3_at_half_weights_the_points_minus_one_sixteenth_and_nine_sixteenths():
    # t = 0.5: P = -1/16 P0 + 9/16 P1 + 9/16 P2 - 1/16 P3 = (1.5, 0.375)
    assert catmull_rom_point(P0, P1, P2, P3, 0.5) == pytest.approx([1.5, 0.375])


def test_that_eq3_at_a_quarter_matches_the_expanded_polynomial():
    # t = 0.25: weights -0.0703125, 0.8671875, 0.2265625, -0.0234375
    expected = -0.0703125 * P0 + 0.8671875 * P1 + 0.2265625 * P2 - 0.0234375 * P3
    assert catmull_rom_point(P0, P1, P2, P3, 0.25) == pytest.approx(expected)
    assert expected == pytest.approx([1.25, 0.15625])


def test_that_eq3_evaluates_many_parameters_at_once():
    t = np.array([0.0, 0.25, 0.5, 1.0])
    points = catmull_rom_point(P0, P1, P2, P3, t)
    assert points.shape == (4, 2)
    assert points[2] == pytest.approx([1.5, 0.375])


def test_that_eq3_through_evenly_spaced_collinear_points_is_the_straight_line():
    a, b, c, d = (np.array([x, 2.0 * x]) for x in (0.0, 1.0, 2.0, 3.0))
    t = np.linspace(0.0, 1.0, 11)
    assert catmull_rom_point(a, b, c, d, t) == pytest.approx(np.column_stack([1 + t, 2 + 2 * t]))
