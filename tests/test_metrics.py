"""Trajectory metrics against hand-built trajectories with known answers."""

import numpy as np
import pytest

from rrtapf_flight.metrics import (
    Distribution,
    count_obstacle_contacts,
    count_robot_collisions,
    heading_changes_rad,
    mean_distance_to_goal_m,
    path_length_m,
    path_smoothness,
    smoothness_per_robot,
)


def test_that_a_square_path_turns_a_quarter_turn_at_every_corner():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    assert path_smoothness(square) == pytest.approx(np.pi / 2)
    assert path_length_m(square) == pytest.approx(4.0)


def test_that_a_straight_path_has_zero_angular_change_and_pauses_are_skipped():
    line = np.array([[0, 0], [1, 0], [1, 0], [1, 0], [2, 0], [3, 0]], dtype=float)
    assert path_smoothness(line) == 0.0


def test_that_heading_changes_wrap_across_pi():
    # Headings +170 deg then -170 deg: a 20 deg turn, not 340.
    a = np.deg2rad(170.0)
    b = np.deg2rad(-170.0)
    first = np.array([np.cos(a), np.sin(a)])
    path = np.array([[0, 0], first, first + [np.cos(b), np.sin(b)]])
    np.testing.assert_allclose(heading_changes_rad(path), [np.deg2rad(20.0)])


def test_that_a_zigzag_has_its_turn_angle_per_step():
    path = np.array([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], dtype=float)
    assert path_smoothness(path) == pytest.approx(np.pi / 2)
    both = np.stack([path, np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]], float)], axis=1)
    np.testing.assert_allclose(smoothness_per_robot(both), [np.pi / 2, 0.0])


def test_that_robot_collisions_count_once_per_pair_and_episode():
    t = 10
    traj = np.zeros((t, 3, 2))
    traj[:, 1, 0] = 5.0
    traj[:, 2, 0] = 50.0
    traj[2:4, 1, 0] = 0.5  # robot 1 closes in on robot 0 for two samples
    traj[6, 1, 0] = 0.99  # and once more
    traj[8, 1, 0] = 1.0  # exactly 1 unit is not a collision
    assert count_robot_collisions(traj, threshold_m=1.0) == 2
    assert count_robot_collisions(traj[:, :1]) == 0


def test_that_obstacle_contacts_are_counted_separately_with_moving_obstacles():
    traj = np.zeros((5, 1, 2))
    centers = np.zeros((5, 1, 2))
    centers[:, 0, 0] = [10.0, 2.9, 2.9, 10.0, 2.4]  # radius 2: surfaces at 0.9, 0.4 from robot
    radii = np.array([2.0])
    assert count_obstacle_contacts(traj, centers, radii, robot_radius_m=0.0) == 0
    assert count_obstacle_contacts(traj, centers, radii, robot_radius_m=0.5) == 1
    assert count_obstacle_contacts(traj, centers, radii, robot_radius_m=1.0) == 2
    assert count_obstacle_contacts(traj, np.array([[1.0, 0.0]]), radii) == 1  # static, inside


def test_that_mean_distance_to_goal_averages_over_robots():
    traj = np.array([[[0, 0], [3, 4]], [[0, 6], [0, 10]]], dtype=float)
    np.testing.assert_allclose(
        mean_distance_to_goal_m(traj, np.array([0.0, 10.0])), [(10 + np.hypot(3, 6)) / 2, 2.0]
    )


def test_that_a_distribution_reports_median_and_percentiles():
    dist = Distribution.of(np.arange(101.0))
    assert (dist.median, dist.p5, dist.p95, dist.count) == (50.0, 5.0, 95.0, 101)
    assert Distribution.of([]).count == 0
