"""Moving obstacles bounce inside the zone and never enter the safe zone."""

import numpy as np

from rrtapf_flight.papersim.obstacles import move_obstacles, random_velocities

ZONE = (0.0, 100.0, 0.0, 100.0)
SAFE = (80.0, 100.0, 80.0, 100.0)


def test_that_an_obstacle_bounces_off_a_wall():
    centers = np.array([[97.5, 50.0]])
    vel = np.array([[1.0, 0.0]])
    new, new_vel = move_obstacles(centers, vel, np.array([2.0]), ZONE, SAFE, 1.0)
    np.testing.assert_allclose(new, [[97.5, 50.0]])  # 98.5 mirrored at the wall x = 98
    np.testing.assert_allclose(new_vel, [[-1.0, 0.0]])
    np.testing.assert_allclose(centers, [[97.5, 50.0]])  # inputs unchanged


def test_that_an_obstacle_turns_back_at_the_safe_zone_border():
    centers = np.array([[77.5, 90.0]])
    vel = np.array([[1.0, 0.2]])
    new, new_vel = move_obstacles(centers, vel, np.array([2.0]), ZONE, SAFE, 1.0)
    np.testing.assert_allclose(new, centers)
    np.testing.assert_allclose(new_vel, [[-1.0, 0.2]])


def test_that_obstacles_stay_in_the_zone_and_out_of_the_safe_zone_for_a_long_run():
    rng = np.random.default_rng(0)
    radii = rng.uniform(2.0, 4.0, 30)
    centers = np.column_stack([rng.uniform(5, 70, 30), rng.uniform(5, 70, 30)])
    vel = random_velocities(rng, 30, (0.1, 1.5))
    for _ in range(3000):
        centers, vel = move_obstacles(centers, vel, radii, ZONE, SAFE, 1.0)
        assert np.all(centers - radii[:, None] >= -1e-9)
        assert np.all(centers + radii[:, None] <= 100 + 1e-9)
        gap_x = np.maximum(SAFE[0] - centers[:, 0], 0.0)
        gap_y = np.maximum(SAFE[2] - centers[:, 1], 0.0)
        assert np.all(gap_x**2 + gap_y**2 >= radii**2 - 1e-9)
    speeds = np.hypot(vel[:, 0], vel[:, 1])
    assert np.all((speeds >= 0.1) & (speeds <= 1.5))
