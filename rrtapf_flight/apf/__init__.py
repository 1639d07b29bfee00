"""The improved artificial potential field (eqs. 4-11), vectorised over all robots."""

from rrtapf_flight.apf.follower import PathFollower, PathTrack, follow_step
from rrtapf_flight.apf.forces import (
    ApfForces,
    ApfWorkspace,
    apf_step,
    in_box_mask,
)
from rrtapf_flight.params.apf import ApfParams

__all__ = [
    "ApfForces",
    "ApfParams",
    "ApfWorkspace",
    "PathFollower",
    "PathTrack",
    "apf_step",
    "follow_step",
    "in_box_mask",
]
