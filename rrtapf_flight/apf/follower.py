"""The local goal of the improved APF: a look-ahead point on each robot's smoothed path.

The paper uses "the second point from the smoothed path" as the APF's goal (Section II-B). Here
each robot has a progress index on its own smoothed path (arc-length resampled); each step the
index moves to the path point nearest the robot within a window ahead of it (never backwards),
and the local goal is the first path point at least ``lookahead_m`` further along the path (the
last point, the final goal, at the end). :func:`follow_step` is the pure update;
:class:`PathFollower` holds the index for callers that want an object.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathTrack:
    """N smoothed paths packed for vectorised following.

    ``points`` (N, P) complex, each row padded with its last point; ``last`` (N,) the index of
    each row's last point; ``ahead`` (N, P) the index of the local goal for each progress index;
    ``window`` how many points ahead of the progress index the nearest-point search looks.
    """

    points: np.ndarray
    last: np.ndarray
    ahead: np.ndarray
    window: int

    @classmethod
    def from_paths(
        cls, paths_m: Sequence[np.ndarray], lookahead_m: float, window_m: float
    ) -> PathTrack:
        """Pack (P_i, 2) paths; ``window_m`` is the search distance along the path."""
        if not paths_m:
            raise ValueError("no paths")
        longest = max(len(p) for p in paths_m)
        n = len(paths_m)
        points = np.empty((n, longest), dtype=np.complex128)
        ahead = np.empty((n, longest), dtype=np.intp)
        last = np.empty(n, dtype=np.intp)
        steps = []
        for i, path in enumerate(paths_m):
            xy = np.asarray(path, dtype=np.float64).reshape(-1, 2)
            if len(xy) == 0:
                raise ValueError(f"path {i} is empty")
            z = xy[:, 0] + 1j * xy[:, 1]
            points[i, : len(z)] = z
            points[i, len(z) :] = z[-1]
            arc = np.concatenate(([0.0], np.cumsum(np.abs(np.diff(z)))))
            idx = np.searchsorted(arc, arc + lookahead_m, side="left")
            np.minimum(idx, len(z) - 1, out=idx)
            ahead[i, : len(z)] = idx
            ahead[i, len(z) :] = len(z) - 1
            last[i] = len(z) - 1
            if len(z) > 1:
                steps.append(arc[-1] / (len(z) - 1))
        spacing = float(np.median(steps)) if steps else 1.0
        window = max(2, int(np.ceil(window_m / spacing)) + 1) if spacing > 0 else 2
        return cls(points=points, last=last, ahead=ahead, window=window)


def follow_step(
    track: PathTrack, indices: np.ndarray, positions_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Advance each robot's progress index and return ``(new_indices, local_goals_m (N, 2))``.

    The new index is the path point nearest the robot among ``indices[i] .. indices[i] +
    window - 1`` (so it never decreases); the local goal is ``ahead`` of it.
    """
    n = track.points.shape[0]
    rows = np.arange(n)[:, None]
    cand = indices[:, None] + np.arange(track.window)
    np.minimum(cand, track.last[:, None], out=cand)
    pos = positions_m[:, 0] + 1j * positions_m[:, 1]
    dist = np.abs(track.points[rows, cand] - pos[:, None])
    new = cand[rows[:, 0], np.argmin(dist, axis=1)]
    goal_idx = track.ahead[rows[:, 0], new]
    goals = track.points[rows[:, 0], goal_idx]
    return new, np.stack((goals.real, goals.imag), axis=1)


class PathFollower:
    """Per-robot smoothed paths and progress indices; :meth:`advance` gives the local goals.

    The only state is the index array, replaced (never mutated) by each :meth:`advance`.
    """

    def __init__(self, paths_m: Sequence[np.ndarray], lookahead_m: float, window_m: float):
        self.track = PathTrack.from_paths(paths_m, lookahead_m, window_m)
        self.indices = np.zeros(len(paths_m), dtype=np.intp)

    @classmethod
    def for_params(cls, paths_m: Sequence[np.ndarray], params) -> PathFollower:
        """A follower with ``params.lookahead_m`` and ``params.follower_window_m`` (ApfParams)."""
        return cls(paths_m, params.lookahead_m, params.follower_window_m)

    def advance(self, positions_m: np.ndarray) -> np.ndarray:
        """Move the progress indices for these (N, 2) positions; return (N, 2) local goals."""
        self.indices, goals = follow_step(self.track, self.indices, positions_m)
        return goals
