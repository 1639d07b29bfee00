"""Load and validate a mission YAML file into a frozen, SI-unit :class:`Mission`.

Every mistake raises :class:`MissionError` whose text is ``FILE:LINE: field.path: what is wrong``.
The schema (see README "Mission files"):

.. code-block:: yaml

    name: table3                 # required
    units: cm                    # required: m, cm or mm; every length in the file uses it
    seed: 1                      # optional (0): the planner's and the perturbation's seed
    flight_zone: {x: [0, 200], y: [0, 200], z: [0, 150]}
    goal: [170, 170]             # x, y; each UAV keeps its own altitude
    safe_zone: {x: [145, 195], y: [145, 195]}
    uavs:                        # id, uri, start x/y/z
      - {id: cf1, uri: radio://0/80/2M/E7E7E7E701, start: [18, 42, 20]}
    obstacles:                   # vertical cylinders; height optional; tracked ones move
      - {center: [80, 80], radius: 10, height: 150}     # (see mission/obstacles.py)
    random_layout: {...}         # optional: per-seed layouts of the paper's simulation study
    planner: {...}               # RrtParams, smoothing: SmoothingParams, replan: ReplanParams,
                                 # apf: ApfParams,
    control: {...}               # ControlParams, safety: SafetyParams; keys are the field
                                 # names without unit suffix (step_m -> step)
"""

from __future__ import annotations

import math
import os

from rrtapf_flight.errors import MissionError
from rrtapf_flight.mission import fields as f
from rrtapf_flight.mission.model import Box, Mission, RandomLayout, Uav
from rrtapf_flight.mission.obstacles import MAX_OBSTACLES, parse_obstacles
from rrtapf_flight.mission.uris import FORMS, uri_identity, uri_problem
from rrtapf_flight.mission.yamlnodes import Node, compose_file
from rrtapf_flight.params.apf import ApfParams
from rrtapf_flight.params.control import ControlParams, SafetyParams
from rrtapf_flight.params.planning import ReplanParams, RrtParams, SmoothingParams

_TOP_REQUIRED = ("name", "units", "flight_zone", "goal", "safe_zone", "uavs")
_TOP_OPTIONAL = (
    "seed",
    "obstacles",
    "random_layout",
    "planner",
    "smoothing",
    "replan",
    "apf",
    "control",
    "safety",
    "description",
)
URI_SCHEMES = tuple(f"{scheme}://" for scheme in FORMS)
"""URI schemes a UAV may use (``--sim`` replaces them with the simulator's)."""


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read, validate and convert the mission file at ``path``."""
    path = os.fspath(path)
    root = compose_file(path)
    items = f.mapping(root, _TOP_REQUIRED, _TOP_OPTIONAL)
    name = f.string(items["name"], max_length=MAX_NAME_CHARS)
    units = f.string(items["units"], choices=tuple(f.UNIT_SCALES_M))
    scale = f.UNIT_SCALES_M[units]
    seed = f.integer(items["seed"], minimum=0, maximum=MAX_SEED) if "seed" in items else 0
    zone = _box(items["flight_zone"], scale, with_z=True)
    goal_node = items["goal"]
    goal = f.point(goal_node, 2, scale)
    safe_zone = _box(items["safe_zone"], scale, with_z=False)
    uavs, start_nodes = _uavs(items["uavs"], scale)
    obstacles = parse_obstacles(
        items.get("obstacles"), scale, zone, {uri_identity(u.uri): u.id for u in uavs}, _box
    )
    layout = (
        _random_layout(items["random_layout"], scale, zone) if "random_layout" in items else None
    )
    planner = f.parameters(items.get("planner"), RrtParams, scale)
    mission = Mission(
        name=name,
        source_path=path,
        zone=zone,
        goal_m=(goal[0], goal[1]),
        safe_zone=safe_zone,
        uavs=uavs,
        obstacles=obstacles,
        planner=planner,
        smoothing=f.parameters(items.get("smoothing"), SmoothingParams, scale),
        replan=f.parameters(items.get("replan"), ReplanParams, scale),
        apf=f.parameters(items.get("apf"), ApfParams, scale),
        control=f.parameters(items.get("control"), ControlParams, scale),
        safety=f.parameters(items.get("safety"), SafetyParams, scale),
        seed=seed,
        random_layout=layout,
        units=units,
    )
    _check_geometry(mission, items, start_nodes, scale)
    return mission


def _box(node: Node, scale: float, *, with_z: bool) -> Box:
    axes = ("x", "y", "z") if with_z else ("x", "y")
    items = f.mapping(node, axes[:2] if not with_z else ("x", "y", "z"))
    bounds = []
    for axis in axes:
        low, high = f.interval(items[axis], scale)
        if not high > low:
            raise items[axis].error("must have low < high")
        bounds.extend((low, high))
    return Box(*bounds)


def _uavs(node: Node, scale: float) -> tuple[tuple[Uav, ...], list[Node]]:
    """The UAV list, and each UAV's ``start`` node (for errors found later)."""
    entries = f.sequence(node)
    uavs: list[Uav] = []
    start_nodes: list[Node] = []
    ids: dict[str, Node] = {}
    uris: dict[tuple, Node] = {}
    if len(entries) > MAX_UAVS:
        raise node.error(f"{len(entries)} UAVs: a mission flies at most {MAX_UAVS}")
    for entry in entries:
        items = f.mapping(entry, ("id", "uri", "start"), ("yaw_deg",))
        uav_id = f.string(items["id"])
        uri = f.string(items["uri"])
        problem = uri_problem(uri)
        if problem is not None:
            raise items["uri"].error(problem)
        if uav_id in ids:
            raise items["id"].error(
                f"duplicate UAV id {uav_id!r} (first on line {ids[uav_id].line})"
            )
        identity = uri_identity(uri)
        if identity in uris:
            first = uris[identity]
            raise items["uri"].error(
                f"URI {uri!r} reaches the same Crazyflie as {first.value!r} (line {first.line})"
            )
        ids[uav_id] = items["id"]
        uris[identity] = items["uri"]
        start = f.point(items["start"], 3, scale)
        yaw = None
        if "yaw_deg" in items:
            yaw = math.radians(f.number(items["yaw_deg"], minimum=-180.0, maximum=180.0))
        uavs.append(Uav(id=uav_id, uri=uri, start_m=(start[0], start[1], start[2]), yaw_rad=yaw))
        start_nodes.append(items["start"])
    return tuple(uavs), start_nodes


def _random_layout(node: Node, scale: float, zone: Box) -> RandomLayout:
    items = f.mapping(
        node,
        ("robots", "obstacles", "start_zone", "obstacle_radius", "obstacle_speed"),
        ("altitude",),
    )
    radius = f.interval(items["obstacle_radius"], scale, minimum=0.0)
    if radius[0] <= 0:
        raise items["obstacle_radius"].error("radii must be > 0")
    start_zone = f.interval(items["start_zone"], scale)
    if not start_zone[1] > start_zone[0]:
        raise items["start_zone"].error("must have low < high")
    if not (zone.x_min_m <= start_zone[0] and start_zone[1] <= zone.x_max_m) or not (
        zone.y_min_m <= start_zone[0] and start_zone[1] <= zone.y_max_m
    ):
        raise items["start_zone"].error("the start zone must lie inside the flight zone")
    smallest = min(zone.x_max_m - zone.x_min_m, zone.y_max_m - zone.y_min_m)
    if radius[1] * 4 > smallest:
        raise items["obstacle_radius"].error(
            "obstacles this large do not fit the flight zone (a diameter is at most half of it)"
        )
    return RandomLayout(
        robots=f.integer(items["robots"], minimum=1, maximum=MAX_UAVS),
        obstacles=f.integer(items["obstacles"], minimum=0, maximum=MAX_OBSTACLES),
        start_zone_m=start_zone,
        obstacle_radius_m=radius,
        obstacle_speed_mps=f.interval(items["obstacle_speed"], scale, minimum=0.0),
        altitude_m=f.number(items["altitude"], minimum=0.0) * scale if "altitude" in items else 0.0,
    )


def _check_geometry(
    mission: Mission, items: dict[str, Node], start_nodes: list[Node], scale: float
) -> None:
    """Starts and goal inside the zone and clear of obstacles; starts apart from each other;
    a zone and a path resolution that a planning run can hold."""
    zone = mission.zone
    _check_extent(mission, items, scale)
    goal_node = items["goal"]
    gx, gy = mission.goal_m
    if not zone.contains_xy(gx, gy):
        raise goal_node.error(
            f"goal {_pt(mission.goal_m, scale, mission.units)} is outside the flight zone"
        )
    if not mission.safe_zone.contains_xy(gx, gy):
        raise items["safe_zone"].error("the safe zone must contain the goal")
    clearance = mission.planner.clearance_m
    obstacle_nodes = f.sequence(items["obstacles"]) if "obstacles" in items else []
    for obstacle, node in zip(mission.obstacles, obstacle_nodes, strict=True):
        gap = math.dist(obstacle.center_m, mission.goal_m) - obstacle.radius_m
        if gap < clearance:
            inside = "inside" if gap < 0 else "within planner.clearance of"
            raise node.error(
                f"the goal {_pt(mission.goal_m, scale, mission.units)} is {inside} this "
                "obstacle: no path can end there"
            )
        keep_out = mission.safety.braking_keep_out_m
        if obstacle.tracked is None and mission.control.fixed_obstacle_brake_mps2 > 0:
            if gap < keep_out:
                raise node.error(
                    f"the goal {_pt(mission.goal_m, scale, mission.units)} is "
                    f"{gap / scale:.3g} {mission.units} from this obstacle, closer than the "
                    f"braking keep-out ({keep_out / scale:.3g} {mission.units}: safety."
                    "uav_radius + 2 safety.min_obstacle_clearance), so no reference can reach "
                    "it; move the goal or set control.fixed_obstacle_brake: 0"
                )
    for index, (uav, start_node) in enumerate(zip(mission.uavs, start_nodes, strict=True)):
        x, y, z = uav.start_m
        where = _pt(uav.start_m, scale, mission.units)
        if not zone.contains(x, y, z):
            raise start_node.error(f"start {where} of {uav.id} is outside the flight zone")
        _check_altitude(mission, uav, start_node, scale)
        for obstacle in mission.obstacles:
            gap = math.dist(obstacle.center_m, (x, y)) - obstacle.radius_m
            if gap < clearance:
                inside = "inside" if gap < 0 else "within planner.clearance of"
                centre = _pt(obstacle.center_m, scale, mission.units)
                raise start_node.error(
                    f"start {where} of {uav.id} is {inside} the obstacle at {centre}"
                )
        for other in mission.uavs[:index]:
            separation_m = mission.control.min_separation_m
            if math.dist(other.start_m, uav.start_m) < separation_m:
                raise start_node.error(
                    f"start of {uav.id} overlaps the start of {other.id} (closer than "
                    f"control.min_separation = {separation_m / scale:g} {mission.units})"
                )
    if not mission.uavs and mission.random_layout is None:
        raise items["uavs"].error("a mission needs at least one UAV (or a random_layout)")


MAX_NAME_CHARS = 64
"""A mission's name becomes part of its log's file name."""
MAX_SEED = 2**63 - 1
"""The largest seed (as ``--seed`` takes it)."""
MAX_UAVS = 100
"""Most UAVs a mission may have (ten Crazyradios carry about 40; swarm30.yaml has 30)."""
MAX_ZONE_M = 1000.0
"""Largest extent of a flight zone (the paper's simulation study uses 100)."""
MAX_PATH_POINTS = 500_000
MAX_TOTAL_ITERATIONS = 500_000
"""The iteration budget summed over a mission's UAVs (swarm30.yaml asks for 120000)."""
MAX_SPLINE_SAMPLES = 1_000_000
"""Catmull-Rom samples (control points across the zone's diagonal times samples per segment)."""
"""A smoothed path across the zone's diagonal may have at most this many points."""


def _check_extent(mission: Mission, items: dict[str, Node], scale: float) -> None:
    zone = mission.zone
    for axis, low, high in (
        ("x", zone.x_min_m, zone.x_max_m),
        ("y", zone.y_min_m, zone.y_max_m),
        ("z", zone.z_min_m, zone.z_max_m),
    ):
        if high - low > MAX_ZONE_M:
            raise items["flight_zone"].error(
                f"{axis} spans {(high - low) / scale:g} {mission.units}: a flight zone is at "
                f"most {MAX_ZONE_M / scale:g} {mission.units} across"
            )
    budget = mission.planner.max_iterations * max(1, len(mission.uavs))
    if budget > MAX_TOTAL_ITERATIONS:
        node = items.get("planner", items["uavs"])
        raise node.error(
            f"max_iterations {mission.planner.max_iterations} for {len(mission.uavs)} UAVs is "
            f"{budget} iterations in all: at most {MAX_TOTAL_ITERATIONS} (planning stays bounded)"
        )
    margin = mission.control.zone_margin_m
    smallest = min(
        zone.x_max_m - zone.x_min_m, zone.y_max_m - zone.y_min_m, zone.z_max_m - zone.z_min_m
    )
    if 2 * margin >= smallest:
        node = items.get("control", items["flight_zone"])
        raise node.error(
            f"zone_margin {margin / scale:g} {mission.units} leaves no flight zone "
            f"(the zone's smallest extent is {smallest / scale:g} {mission.units})"
        )
    diagonal = math.hypot(zone.x_max_m - zone.x_min_m, zone.y_max_m - zone.y_min_m)
    control = mission.smoothing.control_spacing_m
    samples = mission.smoothing.samples_per_segment
    if control > 0 and diagonal / control * samples > MAX_SPLINE_SAMPLES:
        node = items.get("smoothing", items["flight_zone"])
        raise node.error(
            f"control_spacing {control / scale:g} {mission.units} with samples_per_segment "
            f"{samples} is too fine for this zone: a spline across it would take "
            f"{diagonal / control * samples:.0f} samples (at most {MAX_SPLINE_SAMPLES})"
        )
    spacing = mission.smoothing.spacing_m
    if diagonal / spacing > MAX_PATH_POINTS:
        node = items.get("smoothing", items["flight_zone"])
        raise node.error(
            f"spacing {spacing / scale:g} {mission.units} is too fine for this zone: "
            f"a path across it would have {diagonal / spacing:.0f} points (at most "
            f"{MAX_PATH_POINTS})"
        )


def _check_altitude(mission: Mission, uav: Uav, node: Node, scale: float) -> None:
    """A start's z is the altitude the UAV flies at: it must be a safe flying height
    (``safety.min_altitude``, the explicit opt-in for lower) and inside the geofence, which
    would otherwise clamp it silently."""
    z = uav.start_m[2]
    units = mission.units
    low = mission.zone.z_min_m + mission.control.zone_margin_m
    high = mission.zone.z_max_m - mission.control.zone_margin_m
    if z < mission.safety.min_altitude_m:
        raise node.error(
            f"start altitude {z / scale:g} {units} of {uav.id} is below "
            f"safety.min_altitude ({mission.safety.min_altitude_m / scale:g} "
            f"{units}): its z is the altitude it flies at (lower "
            "safety.min_altitude to fly that low on purpose)"
        )
    if not low <= z <= high:
        raise node.error(
            f"start altitude {z / scale:g} {units} of {uav.id} is outside the "
            f"flight zone minus control.zone_margin ({low / scale:g} to "
            f"{high / scale:g} {units}): the geofence would move it"
        )


def _pt(point_m: tuple[float, ...], scale: float, units: str) -> str:
    return "(" + ", ".join(f"{v / scale:g}" for v in point_m) + f") {units}"


__all__ = ["load_mission", "MissionError", "URI_SCHEMES"]
