"""The channel contract between the flight runner, the log and replay.

One table, :data:`CHANNELS`, names every channel, its fields, their JSON types and units, and how
often it is written. The writer writes a JSON-schema per channel from it, docs/flightlog.md
documents it, and a test checks that the two agree.

Type names used in the table: ``number``, ``integer``, ``string``, ``boolean``; ``T[]`` is an
array of T; ``vec`` is an array of numbers (a point or a vector); ``T|null`` may be absent;
``mission`` is the Mission dataclass as an object; ``uav_outcome[]`` an array of
{uav_id, landed, reached_goal, message} objects.

The JSON-schemas stay inside what Foxglove's JSON-schema reader accepts: one ``type`` per field,
objects with ``properties``, arrays of scalars or objects, never arrays of arrays (per-UAV points
are one array per component: ``x_m``, ``y_m``, ...). Foxglove refuses a list of types such as
``["number", "null"]``, so a field without a value is *left out* of its message (it is not in
the schema's ``required`` list) instead of being written as null, and the reader gives it back
as None. Inside arrays, where nothing can be left out, "none" is -1 (receive times, firmware
timestamps, pose ages, all otherwise >= 0). Every message therefore validates against its
channel's schema.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from rrtapf_flight.flightlog.codec import dataclass_json_schema

FORMAT_VERSION = 3
"""Bumped whenever a change would make an older reader misread a log."""
METADATA_NAME = "rrtapf"
"""Name of the MCAP Metadata record that follows the Header: format_version and run_info."""
WRITER_LIBRARIES = ("foxglove-sdk-python", "rrtapf_flight.flightlog")
"""How the MCAP Header's library starts in our logs: foxglove-sdk's writer since format 3, our
own before."""
MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
TIME_KEY = "log_time_ns"
"""Key the reader adds to every decoded message: the record's log time, integer nanoseconds."""


@dataclass(frozen=True)
class Field:
    name: str
    type: str
    unit: str
    description: str


@dataclass(frozen=True)
class ChannelSpec:
    topic: str
    schema_name: str
    rate: str
    description: str
    fields: tuple[Field, ...]

    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def json_schema(self) -> bytes:
        """The channel's JSON-schema, as written in its Schema record."""
        schema = {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": self.schema_name,
            "description": f"{self.description} Rate: {self.rate}.",
            "type": "object",
            "properties": {
                **{
                    f.name: {**type_schema(f.type), "description": _describe(f)}
                    for f in self.fields
                },
                "nonfinite": NONFINITE_SCHEMA,
            },
            "required": [f.name for f in self.fields if not f.type.endswith("|null")],
        }
        return json.dumps(schema, separators=(",", ":")).encode("utf-8")


NONFINITE_SCHEMA: dict[str, Any] = {
    "type": "array",
    "description": "Floats JSON cannot hold (nan, inf), noted instead of written: the field, the "
    "index in its array (0.0 stands there; a scalar is left out), and the value; "
    "present only when there are any",
    "items": {
        "type": "object",
        "properties": {
            "field": {"type": "string"},
            "index": {"type": "integer"},
            "value": {"type": "string", "enum": ["nan", "inf", "-inf"]},
        },
        "required": ["field", "value"],
    },
}


def _describe(f: Field) -> str:
    text = f"{f.description} [{f.unit}]" if f.unit else f.description
    return f"{text}; left out when there is none" if f.type.endswith("|null") else text


UAV_OUTCOME_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "uav_id": {"type": "string", "description": "UAV id"},
        "landed": {"type": "boolean", "description": "The UAV was seen landed"},
        "reached_goal": {"type": "boolean", "description": "It reached the goal area"},
        "message": {"type": "string", "description": "What happened to it"},
    },
    "required": ["uav_id"],
    "additionalProperties": True,
}


def type_schema(type_name: str) -> dict[str, Any]:
    """JSON-schema of a table type name (nullability is left to the description)."""
    base = type_name.replace("|null", "")
    if base.endswith("[]"):
        return {"type": "array", "items": type_schema(base[:-2])}
    if base == "vec":
        return {"type": "array", "items": {"type": "number"}}
    if base == "mission":
        from rrtapf_flight.mission.model import Mission

        return dataclass_json_schema(Mission)
    if base == "uav_outcome":
        return UAV_OUTCOME_SCHEMA
    if base not in ("number", "integer", "string", "boolean"):
        raise ValueError(f"unknown field type {type_name!r}")
    return {"type": base}


def _f(name: str, type_name: str, unit: str, description: str) -> Field:
    return Field(name, type_name, unit, description)


UAV = _f("uav_id", "string", "", "UAV id from the mission file")
UAV_OR_NONE = _f("uav_id", "string|null", "", "UAV id, or null when it concerns the whole swarm")
OBSTACLE = _f("obstacle_id", "string", "", "Obstacle id from the mission file")
STATE_ESTIMATE = (
    _f("x_m", "number", "m", "stateEstimate.x"),
    _f("y_m", "number", "m", "stateEstimate.y"),
    _f("z_m", "number", "m", "stateEstimate.z"),
    _f("vx_mps", "number", "m/s", "stateEstimate.vx"),
    _f("vy_mps", "number", "m/s", "stateEstimate.vy"),
    _f("vz_mps", "number", "m/s", "stateEstimate.vz"),
)
"""The pose log block's fields, as one pose message carries them."""
TICK = _f("tick", "integer", "", "Navigation loop tick number, 0 at the first tick")
UAV_IDS = _f("uav_ids", "string[]", "", "UAV ids; the arrays below are in this order")
FORCE_KINDS = (
    ("attractive", "number[]", "Attractive force (eqs. 4-5)"),
    ("repulsive_obstacles", "number[]", "Repulsion from obstacles (eqs. 8-10)"),
    ("repulsive_robots", "number[]", "Repulsion from other UAVs"),
    ("perturbation", "number[]|null", "Perturbation (eqs. 6-7)"),
    ("total", "number[]", "Total force, perturbation included (eq. 11)"),
)
"""(name, type, meaning) of the planar force components of /rrtapf/forces."""

CHANNELS: tuple[ChannelSpec, ...] = (
    ChannelSpec(
        "/rrtapf/mission",
        "rrtapf.Mission",
        "once, before planning",
        "The mission as loaded (SI units) and the seed of the run.",
        (
            _f(
                "mission",
                "mission",
                "SI",
                "The Mission dataclass as an object (a float JSON "
                'cannot hold is written {"$float": "inf"})',
            ),
            _f("seed", "integer", "", "Seed of the planner and of the APF perturbation"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/plan",
        "rrtapf.Plan",
        "once per UAV, before connecting",
        "The RRT path and its Catmull-Rom smoothing for one UAV (horizontal plane, start first).",
        (
            UAV,
            _f("status", "string", "", 'Planner status, e.g. "exact solution"'),
            _f("raw_x_m", "number[]", "m", "RRT path, x of each point"),
            _f("raw_y_m", "number[]", "m", "RRT path, y of each point"),
            _f("smooth_x_m", "number[]", "m", "Smoothed, resampled path the APF follows, x"),
            _f("smooth_y_m", "number[]", "m", "Smoothed path, y"),
            _f("iterations", "integer|null", "", "RRT iterations used"),
            _f("nodes", "integer|null", "", "RRT tree size"),
            _f("raw_length_m", "number|null", "m", "Length of the RRT path"),
            _f("smooth_length_m", "number|null", "m", "Length of the smoothed path"),
            _f("planning_time_s", "number|null", "s", "Wall time to plan and smooth"),
            _f("min_clearance_m", "number|null", "m", "Smallest obstacle clearance of the path"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/preflight",
        "rrtapf.Preflight",
        "once per UAV and check",
        "The result of one preflight check.",
        (
            UAV,
            _f("check", "string", "", 'Check name, e.g. "battery", "lighthouse"'),
            _f("ok", "boolean", "", "Whether the check passed"),
            _f("value", "number|null", "", "Measured value (V, m, a status bit mask, ...)"),
            _f("message", "string", "", "What was checked and found"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/phase",
        "rrtapf.Phase",
        "at each transition",
        "A transition of the mission state machine (swarm or one UAV).",
        (
            UAV_OR_NONE,
            _f("phase", "string", "", "connect, preflight, takeoff, navigate, land, landed, ..."),
            _f("message", "string", "", "Why, if anything to say"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/pose",
        "rrtapf.Pose",
        "every pose received (the log block rate, 50-100 Hz) per UAV",
        "One state estimate as received from the Crazyflie; log time = receive time.",
        (
            UAV,
            *STATE_ESTIMATE,
            _f(
                "yaw_rad",
                "number|null",
                "rad",
                "Yaw (left out: the pose log block does not "
                "carry it; it comes with the status block)",
            ),
            _f("estimator_ts_ms", "integer", "ms", "Firmware timestamp of the log packet"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/tick",
        "rrtapf.TickInput",
        "every loop tick (50 Hz)",
        "The inputs of one loop tick: the latest pose of every UAV as the controller used it.",
        (
            TICK,
            UAV_IDS,
            _f("x_m", "number[]", "m", "Pose x per UAV"),
            _f("y_m", "number[]", "m", "Pose y per UAV"),
            _f("z_m", "number[]", "m", "Pose z per UAV"),
            _f("vx_mps", "number[]", "m/s", "Pose velocity x per UAV"),
            _f("vy_mps", "number[]", "m/s", "Pose velocity y per UAV"),
            _f("vz_mps", "number[]", "m/s", "Pose velocity z per UAV"),
            _f("yaw_rad", "number[]", "rad", "Pose yaw per UAV"),
            _f(
                "pose_receive_ns",
                "integer[]",
                "ns",
                "Log time at which each pose was received (-1: none yet)",
            ),
            _f(
                "estimator_ts_ms",
                "integer[]",
                "ms",
                "Firmware timestamp of each pose (-1: none yet)",
            ),
            _f("active", "boolean[]", "", "Whether the controller commands this UAV this tick"),
            _f(
                "present",
                "boolean[]",
                "",
                "Whether this UAV counts as a robot in the APF this "
                "tick (in the air: navigating, landing or recently lost)",
            ),
        ),
    ),
    ChannelSpec(
        "/rrtapf/forces",
        "rrtapf.Forces",
        "every loop tick (50 Hz)",
        "APF forces of one tick for all UAVs (eqs. 4-11), in the APF's force unit, one array per "
        "component so that Foxglove can plot them (e.g. /rrtapf/forces.total_x[0]).",
        (
            TICK,
            UAV_IDS,
            *(
                _f(f"{name}_{axis}", kind, "force", f"{what}, {axis} component, per UAV")
                for name, kind, what in FORCE_KINDS
                for axis in ("x", "y")
            ),
            _f(
                "unperturbed_norm",
                "number[]|null",
                "force",
                "|total - perturbation| per UAV, the quantity of the equilibrium test",
            ),
            _f("equilibrium", "boolean[]|null", "", "Force-equilibrium test per UAV"),
            _f(
                "in_safe_zone",
                "boolean[]|null",
                "",
                "The UAV's reference was inside the safe zone for this tick's forces",
            ),
            _f(
                "at_goal",
                "boolean[]|null",
                "",
                "The navigator's goal test per UAV: in the safe "
                "zone, at equilibrium or settled (the runner's end condition)",
            ),
        ),
    ),
    ChannelSpec(
        "/rrtapf/reference",
        "rrtapf.Reference",
        "every loop tick (50 Hz) per UAV",
        "The controller's reference for one UAV: its output before the geofence clamp.",
        (
            TICK,
            UAV,
            _f("x_m", "number", "m", "Reference position x"),
            _f("y_m", "number", "m", "Reference position y"),
            _f("z_m", "number", "m", "Reference position z"),
            _f("vx_mps", "number", "m/s", "Reference velocity x"),
            _f("vy_mps", "number", "m/s", "Reference velocity y"),
            _f("vz_mps", "number", "m/s", "Reference velocity z"),
            _f("local_goal_m", "vec|null", "m", "Local goal on the smoothed path"),
            _f("path_index", "integer|null", "", "Index of the local goal in smooth_path_m"),
            _f("waiting", "boolean|null", "", "Reference waits for a UAV that fell behind"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/setpoint",
        "rrtapf.Setpoint",
        "every loop tick (50 Hz) per UAV",
        "A setpoint as handed to the UAV's sender: full_state (cflib send_full_state_setpoint: "
        "position, velocity and acceleration feed-forward, yaw as the orientation quaternion) "
        "or blind_descent (a UAV without positioning brought down where it was, or moved "
        "clear of an obstacle on the way).",
        (
            _f("tick", "integer|null", "", "Loop tick that computed it (null outside the loop)"),
            UAV,
            _f("kind", "string", "", "full_state or blind_descent"),
            _f("x_m", "number", "m", "Setpoint x"),
            _f("y_m", "number", "m", "Setpoint y"),
            _f("z_m", "number", "m", "Setpoint z"),
            _f("vx_mps", "number", "m/s", "Velocity feed-forward x"),
            _f("vy_mps", "number", "m/s", "Velocity feed-forward y"),
            _f("vz_mps", "number", "m/s", "Velocity feed-forward z"),
            _f("ax_mps2", "number", "m/s^2", "Acceleration feed-forward x"),
            _f("ay_mps2", "number", "m/s^2", "Acceleration feed-forward y"),
            _f("az_mps2", "number", "m/s^2", "Acceleration feed-forward z"),
            _f("yaw_rad", "number", "rad", "Setpoint yaw"),
            _f("clamped", "boolean", "", "The geofence clamp moved it"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/loop",
        "rrtapf.Loop",
        "every loop tick (50 Hz)",
        "Timing of one loop tick.",
        (
            TICK,
            _f("period_s", "number", "s", "Time since the previous tick started"),
            _f("compute_s", "number", "s", "Time spent in this tick before sleeping"),
            _f("overrun", "boolean", "", "The tick missed its deadline"),
            _f("lateness_s", "number|null", "s", "Start of the tick minus its scheduled time"),
            _f("max_pose_age_s", "number|null", "s", "Oldest pose the tick used"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/event",
        "rrtapf.Event",
        "when it happens",
        "A safety monitor or mission event and the reaction taken.",
        (
            _f(
                "kind",
                "string",
                "",
                "The runner's monitor kinds (geofence, stale_pose_hold, "
                "stale_pose_land, link_lost, positioning_lost, separation, clearance, "
                "low_battery, loop_overrun, loop_overrun_abort) and others such as interrupt",
            ),
            UAV_OR_NONE,
            _f("message", "string", "", "What happened, with the numbers"),
            _f("reaction", "string", "", "none, hold, land_uav, land_all, emergency_stop, ..."),
        ),
    ),
    ChannelSpec(
        "/rrtapf/battery",
        "rrtapf.Battery",
        "as received (about 1-10 Hz) per UAV",
        "Battery state of one UAV.",
        (
            UAV,
            _f("vbat_v", "number", "V", "pm.vbat"),
            _f(
                "pm_state",
                "integer|null",
                "",
                "pm.state (0 battery, 1 charging, 2 charged, 3 low power)",
            ),
            _f("low", "boolean", "", "Below the mission's low-battery threshold"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/link_stats",
        "rrtapf.LinkStats",
        "about 1 Hz per UAV",
        "Link statistics of one UAV; null where the link does not report it.",
        (
            UAV,
            _f("connected", "boolean", "", "Link open"),
            _f("pose_rate_hz", "number|null", "Hz", "Poses received per second"),
            _f("rx_packets", "integer|null", "", "Packets received since connect"),
            _f("tx_packets", "integer|null", "", "Packets sent since connect"),
            _f("link_quality", "number|null", "%", "cflib link quality"),
            _f("latency_ms", "number|null", "ms", "Round-trip latency"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/truth",
        "rrtapf.Truth",
        "every loop tick (50 Hz) per UAV, --sim only",
        "The simulator's ground truth for one UAV (never seen by the controller).",
        (
            UAV,
            _f("x_m", "number", "m", "True x"),
            _f("y_m", "number", "m", "True y"),
            _f("z_m", "number", "m", "True z"),
            _f("vx_mps", "number", "m/s", "True velocity x"),
            _f("vy_mps", "number", "m/s", "True velocity y"),
            _f("vz_mps", "number", "m/s", "True velocity z"),
            _f("crashed", "boolean", "", "The simulator declared it crashed"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/obstacle_pose",
        "rrtapf.ObstaclePose",
        "every pose received from a tracked obstacle's Crazyflie (the log block rate)",
        "One state estimate of a tracked obstacle's Crazyflie; log time = receive time.",
        (
            OBSTACLE,
            *STATE_ESTIMATE,
            _f("estimator_ts_ms", "integer", "ms", "Firmware timestamp of the log packet"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/obstacles",
        "rrtapf.Obstacles",
        "every loop tick (50 Hz), missions with tracked obstacles only",
        "Every obstacle as the controller used it at one tick (tracked ones from their latest "
        "pose, predicted and grown while stale: rrtapf_flight/controller/obstacles.py).",
        (
            TICK,
            _f("obstacle_ids", "string[]", "", "Obstacle ids; the arrays below are in this order"),
            _f("x_m", "number[]", "m", "Centre x"),
            _f("y_m", "number[]", "m", "Centre y"),
            _f("radius_m", "number[]", "m", "Radius the APF avoids (grown while stale)"),
            _f(
                "pose_age_s",
                "number[]",
                "s",
                "Age of the pose the centre comes from (-1: a fixed obstacle)",
            ),
            _f("stale", "boolean[]", "", "The tracked obstacle's pose is stale"),
            _f("vx_mps", "number[]", "m/s", "Measured velocity x (0: fixed, stale or unknown)"),
            _f("vy_mps", "number[]", "m/s", "Measured velocity y (0: fixed, stale or unknown)"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/obstacle_truth",
        "rrtapf.ObstacleTruth",
        "every loop tick (50 Hz), --sim missions with tracked obstacles only",
        "The simulator's ground truth of every obstacle's centre (never seen by the controller).",
        (
            _f("obstacle_ids", "string[]", "", "Obstacle ids; the arrays below are in this order"),
            _f("x_m", "number[]", "m", "True centre x"),
            _f("y_m", "number[]", "m", "True centre y"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/replan",
        "rrtapf.Replan",
        "at each re-plan's outcome",
        "A re-plan in flight (rrtapf_flight/runner/replanning.py): what asked for it and what "
        "came of it at this tick; an applied path is followed from this tick on.",
        (
            TICK,
            UAV,
            _f("number", "integer", "", "The how-manyth re-plan of the flight"),
            _f(
                "trigger",
                "string",
                "",
                "blocked (a tracked obstacle on the path ahead) or "
                "stalled (no progress: a local minimum)",
            ),
            _f(
                "status",
                "string",
                "",
                "applied, failed (no path), late (no answer by replan.deadline)",
            ),
            _f("requested_tick", "integer", "", "The tick that asked for it"),
            _f("start_x_m", "number", "m", "Start of the new path (the UAV's reference)"),
            _f("start_y_m", "number", "m", "Start of the new path"),
            _f("latency_s", "number", "s", "From the request to this outcome"),
            _f("planning_time_s", "number|null", "s", "RRT and smoothing in the worker"),
            _f("iterations", "integer|null", "", "RRT iterations"),
            _f("x_m", "number[]", "m", "The new smoothed path's x (empty unless applied)"),
            _f("y_m", "number[]", "m", "The new smoothed path's y"),
            _f("message", "string", "", "Why it failed or was late"),
        ),
    ),
    ChannelSpec(
        "/rrtapf/outcome",
        "rrtapf.Outcome",
        "once, at the end",
        "How the run ended.",
        (
            _f("status", "string", "", "success, aborted, interrupted, failed, ..."),
            _f("message", "string", "", "One line for the user"),
            _f("duration_s", "number|null", "s", "Takeoff to landed"),
            _f(
                "uavs",
                "uav_outcome[]",
                "",
                "Per UAV: uav_id, landed, reached_goal, message "
                "(and any other facts the runner adds)",
            ),
        ),
    ),
)

BY_TOPIC: dict[str, ChannelSpec] = {c.topic: c for c in CHANNELS}

MISSION = "/rrtapf/mission"
PLAN = "/rrtapf/plan"
PREFLIGHT = "/rrtapf/preflight"
PHASE = "/rrtapf/phase"
POSE = "/rrtapf/pose"
TICK_INPUT = "/rrtapf/tick"
FORCES = "/rrtapf/forces"
REFERENCE = "/rrtapf/reference"
SETPOINT = "/rrtapf/setpoint"
LOOP = "/rrtapf/loop"
EVENT = "/rrtapf/event"
BATTERY = "/rrtapf/battery"
LINK_STATS = "/rrtapf/link_stats"
TRUTH = "/rrtapf/truth"
OBSTACLE_POSE = "/rrtapf/obstacle_pose"
OBSTACLES = "/rrtapf/obstacles"
OBSTACLE_TRUTH = "/rrtapf/obstacle_truth"
REPLAN = "/rrtapf/replan"
OUTCOME = "/rrtapf/outcome"


def _type_text(type_name: str) -> str:
    if type_name.endswith("|null"):
        return f"{_type_text(type_name[: -len('|null')])}, optional"
    if type_name.endswith("[]"):
        inner = _type_text(type_name[:-2])
        return f"({inner})[]" if " " in inner else f"{inner}[]"
    return type_name


def channels_markdown() -> str:
    """The channel reference of docs/flightlog.md, generated from :data:`CHANNELS`."""
    parts = []
    for spec in CHANNELS:
        parts.append(f"### `{spec.topic}` ({spec.schema_name})\n")
        parts.append(f"{spec.description} Rate: {spec.rate}.\n")
        parts.append("| field | type | unit | meaning |\n| --- | --- | --- | --- |")
        for f in spec.fields:
            unit = f.unit or "-"
            parts.append(f"| `{f.name}` | {_type_text(f.type)} | {unit} | {f.description} |")
        parts.append("")
    return "\n".join(parts)
