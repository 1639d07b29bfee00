"""The ``obstacles`` list of a mission file: fixed cylinders and tracked (moving) ones.

.. code-block:: yaml

    obstacles:
      - {center: [80, 80], radius: 10, height: 150}          # fixed; height optional
      - id: walker                                          # optional name (obstacle<index>)
        center: [100, 60]                                   # where it is expected at the start
        radius: 15
        tracked:                                            # live poses from a Crazyflie
          uri: radio://0/80/2M/E7E7E7E7F1                    # its motors stay off
          max_speed: 150                                    # units/s (default 1.5 m/s)
          stale_after: 0.2                                  # s (default)
          predict: true                                     # constant-velocity prediction
        motion: {waypoints: [[100, 160]], speed: 80, repeat: reverse}   # fly --sim only
      # or motion: {velocity: [50, 0], bounds: {x: [0, 200], y: [40, 160]}}  (bounce)

A ``motion`` needs ``tracked``: the flight stack sees an obstacle move only through its poses,
and a simulation that moved an untracked one would test a stack that cannot see it.
"""

from __future__ import annotations

from rrtapf_flight.mission import fields as f
from rrtapf_flight.mission.model import Box, Obstacle, Tracked
from rrtapf_flight.mission.motion import REPEATS, ObstacleMotion, bounce, waypoints
from rrtapf_flight.mission.uris import uri_identity, uri_problem
from rrtapf_flight.mission.yamlnodes import Node

MAX_WAYPOINTS = 1000
MAX_OBSTACLES = 2000
"""Most obstacles a mission may list (a room of poles has tens; the APF and the planner stay
real-time with hundreds)."""


def parse_obstacles(
    node: Node | None, scale: float, zone: Box, uav_uris: dict[tuple, str], box: object
) -> tuple[Obstacle, ...]:
    """The obstacles of the file; ``uav_uris`` maps each UAV's URI identity
    (:func:`~rrtapf_flight.mission.uris.uri_identity`) to its id (a tracker may not share one),
    ``box`` parses a ``{x: [..], y: [..]}`` node into a :class:`Box`."""
    if node is None:
        return ()
    obstacles: list[Obstacle] = []
    ids: dict[str, Node] = {}
    uris: dict[tuple, str] = {}
    entries = f.sequence(node)
    if len(entries) > MAX_OBSTACLES:
        raise node.error(f"{len(entries)} obstacles: a mission has at most {MAX_OBSTACLES}")
    for index, entry in enumerate(entries):
        items = f.mapping(entry, ("center", "radius"), ("height", "motion", "tracked", "id"))
        center = f.point(items["center"], 2, scale)
        radius = f.number(items["radius"], minimum=0.0, exclusive=True) * scale
        height = None
        if "height" in items:
            height = f.number(items["height"], minimum=0.0, exclusive=True) * scale
        name = f.string(items["id"]) if "id" in items else f"obstacle{index}"
        if name in ids:
            raise (items["id"] if "id" in items else entry).error(
                f"duplicate obstacle id {name!r} (first on line {ids[name].line})"
            )
        ids[name] = entry
        tracked = None
        if "tracked" in items:
            tracked = _tracked(items["tracked"], scale, uav_uris, uris, name)
        motion = None
        if "motion" in items:
            if tracked is None:
                raise items["motion"].error(
                    "a moving obstacle must be tracked (add tracked: {uri: ...}): the flight "
                    "stack sees an obstacle move only through its live poses"
                )
            motion = _motion(items["motion"], scale, zone, box)
        obstacles.append(Obstacle((center[0], center[1]), radius, height, motion, tracked, name))
    return tuple(obstacles)


def _tracked(
    node: Node, scale: float, uav_uris: dict[tuple, str], seen: dict[tuple, str], name: str
) -> Tracked:
    items = f.mapping(node, ("uri",), ("max_speed", "stale_after", "predict"))
    uri = f.string(items["uri"])
    problem = uri_problem(uri)
    if problem is not None:
        raise items["uri"].error(problem)
    identity = uri_identity(uri)
    owner = uav_uris.get(identity) or seen.get(identity)
    if owner is not None:
        raise items["uri"].error(
            f"URI {uri!r} reaches {owner}'s Crazyflie: a tracked obstacle has its own"
        )
    seen[identity] = f"obstacle {name}"
    defaults = Tracked(uri)
    speed = (
        f.number(items["max_speed"], minimum=0.0, maximum=100.0 / scale) * scale
        if "max_speed" in items
        else defaults.max_speed_mps
    )
    stale = (
        f.number(items["stale_after"], minimum=0.0, maximum=10.0, exclusive=True)
        if "stale_after" in items
        else defaults.stale_after_s
    )
    predict = f.boolean(items["predict"]) if "predict" in items else defaults.predict
    return Tracked(uri, speed, stale, predict)


def _motion(node: Node, scale: float, zone: Box, box: object) -> ObstacleMotion:
    if node.kind == "map" and "waypoints" in node.items:
        items = f.mapping(node, ("waypoints", "speed"), ("repeat",))
        entries = f.sequence(items["waypoints"])
        if not entries or len(entries) > MAX_WAYPOINTS:
            raise items["waypoints"].error(f"must list 1 to {MAX_WAYPOINTS} points")
        points = []
        for point_node in entries:
            x, y = f.point(point_node, 2, scale)
            if not zone.contains_xy(x, y):
                raise point_node.error("waypoint is outside the flight zone")
            points.append((x, y))
        speed = f.number(items["speed"], minimum=0.0, maximum=100.0 / scale) * scale
        repeat = f.string(items["repeat"], choices=REPEATS) if "repeat" in items else "reverse"
        return waypoints(points, speed, repeat)
    items = f.mapping(node, ("velocity",), ("bounds",))
    velocity = f.point(items["velocity"], 2, scale)
    if max(abs(v) for v in velocity) > 100.0:
        raise items["velocity"].error(f"at most {100.0 / scale:g} units/s")
    bounds = box(items["bounds"], scale, with_z=False) if "bounds" in items else zone
    return bounce(
        (velocity[0], velocity[1]), (bounds.x_min_m, bounds.x_max_m, bounds.y_min_m, bounds.y_max_m)
    )
