"""The flight as a 3-D scene in Foxglove's well-known schemas, beside the flight log's own channels.

Foxglove's 3-D panel draws these without any configuration (docs/foxglove-layout.json arranges
them with the plots and the event log). Frames: ``world`` is the mission's frame (metres, z up);
each UAV's estimated pose is the frame named by its id, its reference ``<id>/reference`` and, in
``--sim`` runs, the simulator's ground truth ``<id>/truth``.

=========================  =======================  ==============================================
topic                      schema                   what
=========================  =======================  ==============================================
``/tf``                    foxglove.FrameTransforms  poses (world -> ``<id>``) and ground truth at
                                                    up to 20 Hz per UAV, references every tick
``/scene/static``          foxglove.SceneUpdate     flight zone, safe zone, goal, fixed obstacles
``/scene/uavs``            foxglove.SceneUpdate     a body per UAV, locked to its frame
``/scene/paths``           foxglove.SceneUpdate     RRT path (grey) and smoothed path per UAV,
                                                    replaced by a re-planned one
``/scene/obstacles``       foxglove.SceneUpdate     tracked obstacles where the APF saw them
``/scene/forces``          foxglove.SceneUpdate     total APF force per UAV, an arrow at the UAV
                                                    (length 0.5 m x tanh(|F|)), at 10 Hz
=========================  =======================  ==============================================

The builders here are pure (values in, foxglove messages out); :class:`SceneLog` remembers what
a later message needs (altitudes, radii), thins the fast streams to what a viewer needs (building
a foxglove message costs microseconds per object: ``python -m rrtapf_flight.flightlog.bench``)
and hands messages to an ``emit(topic, t_ns, msg)``. The flight log's own channels keep every
record at full rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

WORLD = "world"
TF = "/tf"
STATIC = "/scene/static"
UAVS = "/scene/uavs"
PATHS = "/scene/paths"
OBSTACLES = "/scene/obstacles"
FORCES = "/scene/forces"
FORCE_ARROW_MAX_M = 0.5
POSE_FRAME_PERIOD_NS = 50_000_000
FORCE_PERIOD_NS = 100_000_000

_PALETTE = (
    (0.12, 0.47, 0.71),
    (1.0, 0.5, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.4, 0.74),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.5, 0.5, 0.5),
    (0.74, 0.74, 0.13),
    (0.09, 0.75, 0.81),
)


def _m() -> Any:
    import foxglove.messages as m

    return m


def typed_channels() -> dict[str, Any]:
    """topic -> foxglove-sdk channel class of each scene channel (protobuf-encoded)."""
    from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel

    return {
        TF: FrameTransformsChannel,
        STATIC: SceneUpdateChannel,
        UAVS: SceneUpdateChannel,
        PATHS: SceneUpdateChannel,
        OBSTACLES: SceneUpdateChannel,
        FORCES: SceneUpdateChannel,
    }


def timestamp(t_ns: int) -> Any:
    return _m().Timestamp(int(t_ns) // 1_000_000_000, int(t_ns) % 1_000_000_000)


def color(index: int, alpha: float = 1.0) -> Any:
    r, g, b = _PALETTE[index % len(_PALETTE)]
    return _m().Color(r=r, g=g, b=b, a=alpha)


def _rgba(r: float, g: float, b: float, a: float) -> Any:
    return _m().Color(r=r, g=g, b=b, a=a)


def _pose(x: float, y: float, z: float, yaw_rad: float = 0.0) -> Any:
    m = _m()
    return m.Pose(
        position=m.Vector3(x=x, y=y, z=z),
        orientation=m.Quaternion(z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2)),
    )


def _box(box: Any, rgba: Any, height_cap_m: float) -> Any:
    m = _m()
    z_max = box.z_max_m if math.isfinite(box.z_max_m) else box.z_min_m + height_cap_m
    return m.CubePrimitive(
        pose=_pose(
            (box.x_min_m + box.x_max_m) / 2,
            (box.y_min_m + box.y_max_m) / 2,
            (box.z_min_m + z_max) / 2,
        ),
        size=m.Vector3(
            x=box.x_max_m - box.x_min_m, y=box.y_max_m - box.y_min_m, z=z_max - box.z_min_m
        ),
        color=rgba,
    )


def _cylinder(x: float, y: float, radius_m: float, height_m: float, rgba: Any) -> Any:
    m = _m()
    return m.CylinderPrimitive(
        pose=_pose(x, y, height_m / 2),
        size=m.Vector3(x=2 * radius_m, y=2 * radius_m, z=height_m),
        bottom_scale=1.0,
        top_scale=1.0,
        color=rgba,
    )


def _entity(t_ns: int, entity_id: str, frame_id: str = WORLD, **primitives: Any) -> Any:
    return _m().SceneEntity(
        timestamp=timestamp(t_ns),
        frame_id=frame_id,
        id=entity_id,
        frame_locked=frame_id != WORLD,
        **primitives,
    )


def static_scene(t_ns: int, mission: Any) -> Any:
    """Flight zone (a faint box), safe zone (green), goal (a marker) and fixed obstacles."""
    m = _m()
    height = _scene_height_m(mission)
    entities = [
        _entity(
            t_ns, "flight_zone", cubes=[_box(mission.zone, _rgba(0.5, 0.5, 0.5, 0.08), height)]
        ),
        _entity(
            t_ns, "safe_zone", cubes=[_box(mission.safe_zone, _rgba(0.2, 0.8, 0.2, 0.2), 0.02)]
        ),
        _entity(
            t_ns,
            "goal",
            spheres=[
                m.SpherePrimitive(
                    pose=_pose(*mission.goal_m, 0.0),
                    size=m.Vector3(x=0.06, y=0.06, z=0.06),
                    color=_rgba(0.1, 0.6, 0.1, 1.0),
                )
            ],
        ),
    ]
    for index, obstacle in enumerate(mission.obstacles):
        if obstacle.tracked is not None:
            continue  # drawn as it moves, on /scene/obstacles
        entities.append(
            _entity(
                t_ns,
                f"obstacle/{obstacle.id or index}",
                cylinders=[
                    _cylinder(
                        *obstacle.center_m,
                        obstacle.radius_m,
                        obstacle.height_m or height,
                        _rgba(0.6, 0.3, 0.1, 0.8),
                    )
                ],
            )
        )
    return m.SceneUpdate(entities=entities)


def _scene_height_m(mission: Any) -> float:
    zone = mission.zone
    if math.isfinite(zone.z_max_m):
        return zone.z_max_m - zone.z_min_m
    return max((u.start_m[2] for u in mission.uavs), default=1.0) + 0.5


def uav_bodies(t_ns: int, uav_ids: Sequence[str], radius_m: float) -> Any:
    """A flat disc of the UAV's radius per UAV, locked to its estimated-pose frame."""
    m = _m()
    return m.SceneUpdate(
        entities=[
            _entity(
                t_ns,
                f"uav/{uav_id}",
                frame_id=uav_id,
                cylinders=[
                    m.CylinderPrimitive(
                        pose=_pose(0, 0, 0),
                        size=m.Vector3(x=2 * radius_m, y=2 * radius_m, z=0.03),
                        bottom_scale=1.0,
                        top_scale=1.0,
                        color=color(i, 0.9),
                    )
                ],
                texts=[
                    m.TextPrimitive(
                        pose=_pose(0, 0, 0.08),
                        billboard=True,
                        font_size=14,
                        scale_invariant=True,
                        color=color(i),
                        text=uav_id,
                    )
                ],
            )
            for i, uav_id in enumerate(uav_ids)
        ]
    )


def path_lines(
    t_ns: int, uav_id: str, index: int, altitude_m: float, raw_xy: np.ndarray, smooth_xy: np.ndarray
) -> Any:
    """The RRT path (thin, grey) and the smoothed path (the UAV's colour) at its altitude."""
    m = _m()

    def strip(points: np.ndarray, thickness: float, rgba: Any) -> Any:
        return m.LinePrimitive(
            type=m.LinePrimitiveLineType.LineStrip,
            pose=_pose(0, 0, 0),
            thickness=thickness,
            scale_invariant=True,
            color=rgba,
            points=[m.Point3(x=float(x), y=float(y), z=altitude_m) for x, y in points],
        )

    lines = [strip(smooth_xy, 3.0, color(index))]
    if len(raw_xy):
        lines.insert(0, strip(raw_xy, 1.5, _rgba(0.6, 0.6, 0.6, 0.8)))
    return m.SceneUpdate(entities=[_entity(t_ns, f"path/{uav_id}", lines=lines)])


def moving_obstacles(
    t_ns: int,
    obstacle_ids: Sequence[str],
    centers_m: np.ndarray,
    radii_m: np.ndarray,
    stale: Sequence[bool],
    height_m: float,
) -> Any:
    """Tracked obstacles where the APF saw them this tick (red while stale)."""
    m = _m()
    entities = []
    for oid, (x, y), r, is_stale in zip(obstacle_ids, centers_m, radii_m, stale, strict=True):
        rgba = _rgba(0.9, 0.1, 0.1, 0.6) if is_stale else _rgba(0.8, 0.4, 0.0, 0.7)
        entities.append(
            _entity(
                t_ns,
                f"obstacle/{oid}",
                cylinders=[_cylinder(float(x), float(y), float(r), height_m, rgba)],
            )
        )
    return m.SceneUpdate(entities=entities)


def force_arrows(t_ns: int, uav_ids: Sequence[str], total: np.ndarray) -> Any:
    """The total APF force of each UAV as an arrow in its frame."""
    m = _m()
    entities = []
    for i, (uav_id, (fx, fy)) in enumerate(zip(uav_ids, np.asarray(total, float), strict=True)):
        if not (math.isfinite(fx) and math.isfinite(fy)):
            continue
        length = FORCE_ARROW_MAX_M * math.tanh(math.hypot(fx, fy))
        arrows = (
            []
            if length < 1e-3
            else [
                m.ArrowPrimitive(
                    pose=_pose(0, 0, 0, math.atan2(fy, fx)),
                    shaft_length=0.7 * length,
                    shaft_diameter=0.012,
                    head_length=0.3 * length,
                    head_diameter=0.03,
                    color=color(i),
                )
            ]
        )
        entities.append(_entity(t_ns, f"force/{uav_id}", frame_id=uav_id, arrows=arrows))
    return m.SceneUpdate(entities=entities)


def transforms(t_ns: int, children: Sequence[str], xyz: Sequence[Sequence[float]]) -> Any:
    """world -> each child frame, translation only (the pose log block carries no attitude)."""
    m = _m()
    stamp = timestamp(t_ns)
    return m.FrameTransforms(
        transforms=[
            m.FrameTransform(
                timestamp=stamp,
                parent_frame_id=WORLD,
                child_frame_id=child,
                translation=m.Vector3(x=float(x), y=float(y), z=float(z)),
                rotation=m.Quaternion(w=1.0),
            )
            for child, (x, y, z) in zip(children, xyz, strict=True)
        ]
    )


class SceneLog:
    """Turns the flight log's records into scene messages; ``emit(topic, t_ns, message)``."""

    def __init__(self, emit: Callable[[str, int | None, Any], None]) -> None:
        self._emit = emit
        self._altitude_m: dict[str, float] = {}
        self._index: dict[str, int] = {}
        self._height_m = 2.0
        self._last_frame_ns: dict[str, int] = {}
        self._last_forces_ns = -FORCE_PERIOD_NS
        self._latched: dict[tuple[str, str], Any] = {}

    def resend(self, topic: str) -> None:
        """Log again the latest once-only messages of ``topic`` (the static scene, the UAV
        bodies, each UAV's path): a live viewer that subscribes late then sees them too."""
        for (latched_topic, _), message in list(self._latched.items()):
            if latched_topic == topic:
                self._emit(topic, None, message)

    def _emit_latched(self, topic: str, key: str, t_ns: int | None, message: Any) -> None:
        self._latched[(topic, key)] = message
        self._emit(topic, t_ns, message)

    def mission(self, t_ns: int | None, mission: Any, uav_radius_m: float) -> None:
        if not hasattr(mission, "zone"):
            return  # a mission given as a plain dict (tests): nothing to draw from
        ids = [u.id for u in mission.uavs]
        self._altitude_m = {u.id: float(u.start_m[2]) for u in mission.uavs}
        self._index = {uav_id: i for i, uav_id in enumerate(ids)}
        self._height_m = _scene_height_m(mission)
        t = t_ns or 0
        self._emit_latched(STATIC, "", t_ns, static_scene(t, mission))
        self._emit_latched(UAVS, "", t_ns, uav_bodies(t, ids, uav_radius_m))

    def plan(
        self, t_ns: int | None, uav_id: str, raw_xy: np.ndarray, smooth_xy: np.ndarray
    ) -> None:
        self._emit_latched(
            PATHS,
            uav_id,
            t_ns,
            path_lines(
                t_ns or 0,
                uav_id,
                self._index.get(uav_id, 0),
                self._altitude_m.get(uav_id, 0.0),
                raw_xy,
                smooth_xy,
            ),
        )

    def frames(self, t_ns: int, children: Sequence[str], xyz: Sequence[Sequence[float]]) -> None:
        self._emit(TF, t_ns, transforms(t_ns, children, xyz))

    def frame_thinned(self, t_ns: int, child: str, xyz: Sequence[float]) -> None:
        """One frame at most every ``POSE_FRAME_PERIOD_NS`` (poses arrive at 100 Hz)."""
        if t_ns - self._last_frame_ns.get(child, -POSE_FRAME_PERIOD_NS) >= POSE_FRAME_PERIOD_NS:
            self._last_frame_ns[child] = t_ns
            self._emit(TF, t_ns, transforms(t_ns, (child,), (xyz,)))

    def forces(self, t_ns: int, uav_ids: Sequence[str], total: Callable[[], np.ndarray]) -> None:
        """``total()`` gives the (N, 2) forces, called only on the ticks drawn."""
        if t_ns - self._last_forces_ns >= FORCE_PERIOD_NS:
            self._last_forces_ns = t_ns
            self._emit(FORCES, t_ns, force_arrows(t_ns, uav_ids, total()))

    def obstacles(
        self,
        t_ns: int,
        obstacle_ids: Sequence[str],
        centers_m: np.ndarray,
        radii_m: np.ndarray,
        stale: Sequence[bool],
        tracked: Sequence[bool],
    ) -> None:
        keep = [i for i, is_tracked in enumerate(tracked) if is_tracked]
        if keep:
            self._emit(
                OBSTACLES,
                t_ns,
                moving_obstacles(
                    t_ns,
                    [obstacle_ids[i] for i in keep],
                    centers_m[keep],
                    np.asarray(radii_m)[keep],
                    [stale[i] for i in keep],
                    self._height_m,
                ),
            )
