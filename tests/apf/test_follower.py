"""The path follower: local goal = look-ahead point on the smoothed path, advancing."""

import numpy as np

from rrtapf_flight.apf import PathFollower, PathTrack, follow_step


def straight(x0, x1, spacing=0.1):
    xs = np.arange(x0, x1 + spacing / 2, spacing)
    return np.stack([xs, np.zeros_like(xs)], axis=1)


def test_that_the_local_goal_lies_the_lookahead_ahead_of_the_nearest_point():
    follower = PathFollower([straight(0, 10)], lookahead_m=1.0, window_m=2.0)
    goals = follower.advance(np.array([[0.0, 0.3]]))
    np.testing.assert_allclose(goals, [[1.0, 0.0]], atol=1e-9)


def test_that_the_index_never_moves_backwards():
    follower = PathFollower([straight(0, 10)], lookahead_m=1.0, window_m=2.0)
    seen = []
    rng = np.random.default_rng(0)
    x = 0.0
    for _ in range(200):
        x += rng.uniform(-0.1, 0.2)
        follower.advance(np.array([[x, rng.uniform(-0.5, 0.5)]]))
        seen.append(int(follower.indices[0]))
    assert all(b >= a for a, b in zip(seen, seen[1:], strict=False))
    assert seen[-1] > seen[0]


def test_that_the_search_window_limits_the_progress_per_step():
    follower = PathFollower([straight(0, 10)], lookahead_m=1.0, window_m=0.5)
    follower.advance(np.array([[9.0, 0.0]]))
    assert follower.indices[0] <= follower.track.window


def test_that_the_local_goal_is_the_final_point_at_the_end_and_paths_of_any_length_mix():
    # the last 1.0 of each path has the final point as its local goal
    paths = [straight(0, 10), straight(0, 3), np.array([[5.0, 5.0]])]
    track = PathTrack.from_paths(paths, lookahead_m=1.0, window_m=2.0)
    indices = np.zeros(3, dtype=np.intp)
    positions = np.array([[10.0, 0.1], [3.0, -0.1], [5.0, 5.0]])
    for _ in range(200):
        indices, goals = follow_step(track, indices, positions)
    np.testing.assert_allclose(goals, [[10.0, 0.0], [3.0, 0.0], [5.0, 5.0]], atol=1e-9)
    np.testing.assert_array_equal(indices, track.last)


def test_that_follow_step_is_pure():
    track = PathTrack.from_paths([straight(0, 10)], lookahead_m=1.0, window_m=2.0)
    indices = np.array([3])
    first = follow_step(track, indices, np.array([[2.0, 0.0]]))
    second = follow_step(track, indices, np.array([[2.0, 0.0]]))
    np.testing.assert_array_equal(indices, [3])
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
