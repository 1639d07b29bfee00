"""Mission files: YAML schema, validation with FILE:LINE errors, conversion to SI units."""

from rrtapf_flight.mission.loader import URI_SCHEMES, load_mission
from rrtapf_flight.mission.model import (
    Box,
    Mission,
    Obstacle,
    ObstacleMotion,
    RandomLayout,
    Tracked,
    Uav,
)

__all__ = [
    "URI_SCHEMES",
    "Box",
    "Mission",
    "Obstacle",
    "ObstacleMotion",
    "RandomLayout",
    "Tracked",
    "Uav",
    "load_mission",
]
