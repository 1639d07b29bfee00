"""FlightLogWriter: one typed method per channel of the flight log.

The file (see :mod:`~rrtapf_flight.flightlog.mcapfile`) opens with magic, Header and the
``rrtapf`` Metadata record (format_version, run_info); the channels of
:data:`~rrtapf_flight.flightlog.channels.CHANNELS` follow, each Schema and Channel before its
first message, messages unchunked and in log-time order.

**Times.** Callers pass times on the runner's monotonic clock (integer ns); the writer adds
``log_time_offset_ns`` once chosen for the whole file (the runner gives Unix time minus
monotonic time at the start), so log times are Unix-epoch nanoseconds that never jump.

Thread safety: any thread may write (pose callbacks arrive on cflib's receive threads); JSON
encoding runs outside the lock, only the append to the file is serialised.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.closing import ClosedOnExit
from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import channels as ch
from rrtapf_flight.flightlog.codec import encode, omit_none
from rrtapf_flight.flightlog.mcapfile import DEFAULT_REORDER_WINDOW_NS, McapFile
from rrtapf_flight.flightlog.scene import SceneLog, typed_channels

DEFAULT_FLUSH_PERIOD_NS = 100_000_000


def default_log_path(mission_name: str, started_utc: datetime, directory: str = "logs") -> Path:
    """``logs/<mission>-<YYYYmmdd-HHMMSS>.mcap``: where ``rrtapf fly`` writes by default."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", mission_name).strip("._") or "mission"
    return Path(directory) / f"{safe}-{started_utc.strftime('%Y%m%d-%H%M%S')}.mcap"


def _points_xy(values: Any, name: str) -> np.ndarray:
    points = np.asarray(values, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{name} must be a (K, 2) array, got shape {points.shape}")
    return points


def _ints_or_minus_one(values: Sequence[int | None], offset: int = 0) -> list[int]:
    """Items of an array field where "none" is -1 (the array cannot leave an item out)."""
    return [-1 if v is None else int(v) + offset for v in values]


def path_length_m(points: np.ndarray) -> float:
    """Length of a polyline, (K, 2) points."""
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def _rows(values: Any, count: int, name: str) -> list[list[float]]:
    rows = np.asarray(values, dtype=float).tolist()
    if len(rows) != count or any(len(r) != 3 for r in rows):
        raise ValueError(f"{name} must be an ({count}, 3) array")
    return rows


class FlightLogWriter(ClosedOnExit):
    """Writes one flight log; use as a context manager so that it is always finalised.

    :param path: file to create (parent directories are created; an existing file is replaced).
    :param run_info: JSON-able facts about the run (command line, sim or hardware, versions,
        start time...), stored in the ``rrtapf`` Metadata record.
    :param flush_period_ns: the buffer goes to the OS whenever the log time is this much past
        the previous flush (and after every once-only record: mission, plan, preflight, phase,
        event, outcome), so a killed process loses at most this plus the reorder window.
    :param clock_ns: the runner's clock (integer ns), used to stamp records written without a
        ``t_ns``; without it they take the latest log time written so far (0 at first).
    :param log_time_offset_ns: added to every time given (and to ``clock_ns()``): Unix time
        minus monotonic time, sampled once, makes log times Unix-epoch nanoseconds.
    :param reorder_window_ns: how long (in log time) a message waits for earlier ones, so that
        the file is in log-time order although several threads write.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        run_info: Mapping[str, Any],
        flush_period_ns: int = DEFAULT_FLUSH_PERIOD_NS,
        clock_ns: Callable[[], int] | None = None,
        log_time_offset_ns: int = 0,
        reorder_window_ns: int = DEFAULT_REORDER_WINDOW_NS,
    ) -> None:
        self.path = Path(path)
        self._clock_ns = clock_ns
        self.log_time_offset_ns = int(log_time_offset_ns)
        metadata = {
            "format_version": str(ch.FORMAT_VERSION),
            "run_info": encode(dict(run_info)).decode("utf-8"),
        }
        self._file = McapFile(
            self.path,
            metadata_name=ch.METADATA_NAME,
            metadata_items=metadata,
            channels=[(c.topic, c.schema_name, c.json_schema()) for c in ch.CHANNELS],
            typed_channels=typed_channels(),
            flush_period_ns=flush_period_ns,
            reorder_window_ns=reorder_window_ns,
        )
        self._scene = SceneLog(self._file.append)
        """The 3-D scene in Foxglove's schemas (:mod:`~rrtapf_flight.flightlog.scene`)."""
        self.context = self._file.context
        """The foxglove-sdk context of the file's channels (a live server can share it)."""

    # -- lifetime -------------------------------------------------------------------------

    def __enter__(self) -> FlightLogWriter:
        return self

    @property
    def closed(self) -> bool:
        return self._file.closed

    def flush(self) -> None:
        """Hand what is older than the reorder window to the OS (survives a killed process)."""
        self._file.flush()

    def resend_latched(self, topic: str) -> None:
        """Log the once-only scene messages of ``topic`` again (for a late live viewer)."""
        if not self.closed:
            self._scene.resend(topic)

    def close(self) -> None:
        """Finalise: DataEnd, summary, footer, fsync. Idempotent."""
        self._file.close()

    # -- the channels ---------------------------------------------------------------------

    def mission(self, mission: Any, *, seed: int, t_ns: int | None = None) -> None:
        """The mission as loaded (a Mission dataclass or its dict) and the run's seed."""
        t_log = self._log_ns(t_ns)
        self._write_log_time(
            ch.MISSION, t_log, {"mission": omit_none(mission), "seed": int(seed)}, flush=True
        )
        safety = getattr(mission, "safety", None)
        self._scene.mission(t_log, mission, getattr(safety, "uav_radius_m", 0.065))

    def plan(
        self,
        uav_id: str,
        raw_path_m: Any,
        smooth_path_m: Any,
        *,
        status: Any = "exact solution",
        iterations: int | None = None,
        nodes: int | None = None,
        raw_length_m: float | None = None,
        smooth_length_m: float | None = None,
        planning_time_s: float | None = None,
        min_clearance_m: float | None = None,
        t_ns: int | None = None,
    ) -> None:
        """One UAV's RRT path and smoothed path, (K, 2) arrays in metres, start first.

        ``status`` may be a string or an enum (its value is written).
        """
        raw = _points_xy(raw_path_m, "raw_path_m")
        smooth = _points_xy(smooth_path_m, "smooth_path_m")
        payload = {
            "uav_id": uav_id,
            "status": str(getattr(status, "value", status)),
            "raw_x_m": raw[:, 0].tolist(),
            "raw_y_m": raw[:, 1].tolist(),
            "smooth_x_m": smooth[:, 0].tolist(),
            "smooth_y_m": smooth[:, 1].tolist(),
            "iterations": iterations,
            "nodes": nodes,
            "raw_length_m": path_length_m(raw) if raw_length_m is None else raw_length_m,
            "smooth_length_m": (
                path_length_m(smooth) if smooth_length_m is None else smooth_length_m
            ),
            "planning_time_s": planning_time_s,
            "min_clearance_m": min_clearance_m,
        }
        t_log = self._log_ns(t_ns)
        self._write_log_time(ch.PLAN, t_log, payload, flush=True)
        self._scene.plan(t_log, uav_id, raw, smooth)

    def uav_plan(self, plan: Any, *, t_ns: int | None = None) -> None:
        """:meth:`plan` from a :class:`~rrtapf_flight.planning.plan.UavPlan` (duck-typed)."""
        self.plan(
            plan.uav_id,
            plan.raw_path_m,
            plan.smooth_path_m,
            status=plan.status,
            iterations=int(plan.iterations),
            nodes=len(plan.nodes_m),
            raw_length_m=float(plan.raw_length_m),
            smooth_length_m=float(plan.smooth_length_m),
            planning_time_s=float(plan.planning_time_s),
            min_clearance_m=float(plan.min_clearance_m),
            t_ns=t_ns,
        )

    def preflight(
        self,
        uav_id: str,
        check: str,
        ok: bool,
        value: float | None,
        message: str,
        *,
        t_ns: int | None = None,
    ) -> None:
        """The result of one preflight check; ``value`` is the number measured, or None."""
        if value is not None:
            value = float(value)
        payload = {
            "uav_id": uav_id,
            "check": check,
            "ok": bool(ok),
            "value": value,
            "message": message,
        }
        self.write(ch.PREFLIGHT, t_ns, payload, flush=True)

    def phase(
        self, phase: str, *, uav_id: str | None = None, message: str = "", t_ns: int | None = None
    ) -> None:
        """A state-machine transition of the swarm (``uav_id`` None) or of one UAV."""
        payload = {"uav_id": uav_id, "phase": phase, "message": message}
        self.write(ch.PHASE, t_ns, payload, flush=True)

    def pose(
        self,
        t_ns: int,
        uav_id: str,
        x_m: float,
        y_m: float,
        z_m: float,
        vx_mps: float,
        vy_mps: float,
        vz_mps: float,
        yaw_rad: float,
        estimator_ts_ms: int,
    ) -> None:
        """One pose as received; ``t_ns`` is the receive time on the runner's clock."""
        payload = {
            "uav_id": uav_id,
            "x_m": x_m,
            "y_m": y_m,
            "z_m": z_m,
            "vx_mps": vx_mps,
            "vy_mps": vy_mps,
            "vz_mps": vz_mps,
            "yaw_rad": yaw_rad if math.isfinite(yaw_rad) else None,
            "estimator_ts_ms": estimator_ts_ms,
        }
        t_log = self._log_ns(t_ns)
        self._write_log_time(ch.POSE, t_log, payload)
        if math.isfinite(x_m + y_m + z_m):
            self._scene.frame_thinned(t_log, uav_id, (x_m, y_m, z_m))

    def tick_input(
        self,
        t_ns: int,
        tick: int,
        uav_ids: Sequence[str],
        position_m: Any,
        velocity_mps: Any,
        yaw_rad: Any,
        pose_receive_ns: Sequence[int | None],
        estimator_ts_ms: Sequence[int | None],
        active: Sequence[bool],
        present: Sequence[bool] | None = None,
    ) -> None:
        """What the controller read at one tick: per UAV the pose it used and when it arrived.

        Arrays are in ``uav_ids`` order: positions (N, 3), velocities (N, 3), yaw (N,); a UAV
        without a pose yet has None in ``pose_receive_ns`` and ``estimator_ts_ms``.
        """
        count = len(uav_ids)
        pos = np.asarray(position_m, dtype=float).reshape(count, 3)
        vel = np.asarray(velocity_mps, dtype=float).reshape(count, 3)
        payload = {
            "tick": tick,
            "uav_ids": list(uav_ids),
            "x_m": pos[:, 0].tolist(),
            "y_m": pos[:, 1].tolist(),
            "z_m": pos[:, 2].tolist(),
            "vx_mps": vel[:, 0].tolist(),
            "vy_mps": vel[:, 1].tolist(),
            "vz_mps": vel[:, 2].tolist(),
            "yaw_rad": np.asarray(yaw_rad, dtype=float).reshape(count).tolist(),
            "pose_receive_ns": _ints_or_minus_one(pose_receive_ns, self.log_time_offset_ns),
            "estimator_ts_ms": _ints_or_minus_one(estimator_ts_ms),
            "active": [bool(a) for a in active],
            "present": [True] * count if present is None else [bool(p) for p in present],
        }
        self.write(ch.TICK_INPUT, t_ns, payload)

    def forces(
        self,
        t_ns: int,
        tick: int,
        uav_ids: Sequence[str],
        attractive: Any,
        repulsive_obstacles: Any,
        repulsive_robots: Any,
        total: Any,
        *,
        perturbation: Any = None,
        unperturbed_norm: Any = None,
        equilibrium: Any = None,
        in_safe_zone: Any = None,
        at_goal: Any = None,
    ) -> None:
        """APF forces of one tick: (N, 2) arrays in ``uav_ids`` order, (N,) for the keywords
        after ``perturbation``."""
        count = len(uav_ids)
        payload: dict[str, Any] = {"tick": tick, "uav_ids": list(uav_ids)}
        arrays = (attractive, repulsive_obstacles, repulsive_robots, perturbation, total)
        for (name, _, _), value in zip(ch.FORCE_KINDS, arrays, strict=True):
            if value is None:
                payload[f"{name}_x"] = payload[f"{name}_y"] = None
                continue
            xy = np.asarray(value, dtype=float).reshape(count, 2)
            payload[f"{name}_x"] = xy[:, 0].tolist()
            payload[f"{name}_y"] = xy[:, 1].tolist()
        payload["unperturbed_norm"] = (
            None if unperturbed_norm is None else np.asarray(unperturbed_norm, float).tolist()
        )
        for key, flags in (
            ("equilibrium", equilibrium),
            ("in_safe_zone", in_safe_zone),
            ("at_goal", at_goal),
        ):
            payload[key] = None if flags is None else [bool(f) for f in flags]
        t_log = self._log_ns(t_ns)
        self._write_log_time(ch.FORCES, t_log, payload)
        self._scene.forces(
            t_log, uav_ids, lambda: np.column_stack([payload["total_x"], payload["total_y"]])
        )

    def apf_forces(
        self,
        t_ns: int,
        tick: int,
        uav_ids: Sequence[str],
        forces: Any,
        *,
        in_safe_zone: Any = None,
        at_goal: Any = None,
    ) -> None:
        """:meth:`forces` from an :class:`~rrtapf_flight.apf.forces.ApfForces` (duck-typed),
        with the navigator's safe-zone mask and goal test."""
        self.forces(
            t_ns,
            tick,
            uav_ids,
            forces.attractive,
            forces.repulsive_obstacles,
            forces.repulsive_robots,
            forces.total,
            perturbation=forces.perturbation,
            unperturbed_norm=forces.unperturbed_norm,
            equilibrium=forces.at_equilibrium,
            in_safe_zone=in_safe_zone,
            at_goal=at_goal,
        )

    def reference(
        self,
        t_ns: int,
        tick: int,
        uav_id: str,
        position_m: Sequence[float],
        velocity_mps: Sequence[float],
        *,
        local_goal_m: Any = None,
        path_index: int | None = None,
        waiting: bool | None = None,
    ) -> None:
        """The controller's reference for one UAV at one tick (before the geofence clamp)."""
        x, y, z = position_m
        vx, vy, vz = velocity_mps
        payload = {
            "tick": tick,
            "uav_id": uav_id,
            "x_m": x,
            "y_m": y,
            "z_m": z,
            "vx_mps": vx,
            "vy_mps": vy,
            "vz_mps": vz,
            "local_goal_m": local_goal_m,
            "path_index": path_index,
            "waiting": waiting,
        }
        self.write(ch.REFERENCE, t_ns, payload)

    def references(
        self,
        t_ns: int,
        tick: int,
        uav_ids: Sequence[str],
        position_m: Any,
        velocity_mps: Any,
        *,
        waiting: Any = None,
    ) -> None:
        """:meth:`reference` for all UAVs of a tick: (N, 3) arrays in ``uav_ids`` order."""
        positions = _rows(position_m, len(uav_ids), "position_m")
        velocities = _rows(velocity_mps, len(uav_ids), "velocity_mps")
        waits = [None] * len(uav_ids) if waiting is None else [bool(w) for w in waiting]
        for uav_id, p, v, w in zip(uav_ids, positions, velocities, waits, strict=True):
            self.reference(t_ns, tick, uav_id, p, v, waiting=w)
        self._scene.frames(
            self._log_ns(t_ns), [f"{uav_id}/reference" for uav_id in uav_ids], positions
        )

    def setpoints(
        self,
        t_ns: int,
        tick: int | None,
        uav_ids: Sequence[str],
        position_m: Any,
        *,
        velocity_mps: Any = None,
        acceleration_mps2: Any = None,
        yaw_rad: Sequence[float] | None = None,
        kind: str = "full_state",
        clamped: Any = None,
    ) -> None:
        """:meth:`setpoint` for all UAVs: (N, 3) arrays in ``uav_ids`` order (velocity and
        acceleration None: zero)."""
        count = len(uav_ids)
        positions = _rows(position_m, count, "position_m")
        zeros = [[0.0, 0.0, 0.0]] * count
        velocities = zeros if velocity_mps is None else _rows(velocity_mps, count, "velocity")
        accels = (
            zeros if acceleration_mps2 is None else _rows(acceleration_mps2, count, "acceleration")
        )
        yaws = [0.0] * count if yaw_rad is None else [float(y) for y in yaw_rad]
        flags = [False] * count if clamped is None else [bool(c) for c in clamped]
        for uav_id, p, v, a, yaw, c in zip(
            uav_ids, positions, velocities, accels, yaws, flags, strict=True
        ):
            self.setpoint(
                t_ns,
                uav_id,
                p,
                yaw,
                velocity_mps=v,
                acceleration_mps2=a,
                tick=tick,
                kind=kind,
                clamped=c,
            )

    def setpoint(
        self,
        t_ns: int,
        uav_id: str,
        position_m: Sequence[float],
        yaw_rad: float,
        *,
        velocity_mps: Sequence[float] = (0.0, 0.0, 0.0),
        acceleration_mps2: Sequence[float] = (0.0, 0.0, 0.0),
        tick: int | None = None,
        kind: str = "full_state",
        clamped: bool = False,
    ) -> None:
        """A setpoint as handed to the link's sender: ``full_state`` (position with velocity and
        acceleration feed-forward), or ``blind_descent`` (a full-state setpoint that brings a UAV
        without positioning straight down)."""
        x, y, z = position_m
        vx, vy, vz = velocity_mps
        ax, ay, az = acceleration_mps2
        payload = {
            "tick": tick,
            "uav_id": uav_id,
            "kind": kind,
            "x_m": x,
            "y_m": y,
            "z_m": z,
            "vx_mps": vx,
            "vy_mps": vy,
            "vz_mps": vz,
            "ax_mps2": ax,
            "ay_mps2": ay,
            "az_mps2": az,
            "yaw_rad": yaw_rad,
            "clamped": clamped,
        }
        self.write(ch.SETPOINT, t_ns, payload)

    def loop(
        self,
        t_ns: int,
        tick: int,
        period_s: float,
        compute_s: float,
        overrun: bool,
        *,
        lateness_s: float | None = None,
        max_pose_age_s: float | None = None,
    ) -> None:
        """Timing of one loop tick."""
        payload = {
            "tick": tick,
            "period_s": period_s,
            "compute_s": compute_s,
            "overrun": bool(overrun),
            "lateness_s": lateness_s,
            "max_pose_age_s": max_pose_age_s,
        }
        self.write(ch.LOOP, t_ns, payload)

    def event(self, t_ns: int, kind: str, uav_id: str | None, message: str, reaction: str) -> None:
        """A safety-monitor or mission event and the reaction taken (flushed at once)."""
        payload = {"kind": kind, "uav_id": uav_id, "message": message, "reaction": reaction}
        self.write(ch.EVENT, t_ns, payload, flush=True)

    def monitor_event(self, t_ns: int, event: Any) -> None:
        """:meth:`event` from a :class:`~rrtapf_flight.runner.monitors.MonitorEvent`."""
        self.event(t_ns, event.kind, event.uav_id, event.message, event.reaction)

    def battery(
        self,
        t_ns: int,
        uav_id: str,
        vbat_v: float,
        *,
        pm_state: int | None = None,
        low: bool = False,
    ) -> None:
        """Battery voltage and power-management state of one UAV."""
        payload = {"uav_id": uav_id, "vbat_v": vbat_v, "pm_state": pm_state, "low": bool(low)}
        self.write(ch.BATTERY, t_ns, payload)

    def link_stats(
        self,
        t_ns: int,
        uav_id: str,
        *,
        connected: bool = True,
        pose_rate_hz: float | None = None,
        rx_packets: int | None = None,
        tx_packets: int | None = None,
        link_quality: float | None = None,
        latency_ms: float | None = None,
    ) -> None:
        """Link statistics of one UAV (None for what the link does not report)."""
        payload = {
            "uav_id": uav_id,
            "connected": bool(connected),
            "pose_rate_hz": pose_rate_hz,
            "rx_packets": rx_packets,
            "tx_packets": tx_packets,
            "link_quality": link_quality,
            "latency_ms": latency_ms,
        }
        self.write(ch.LINK_STATS, t_ns, payload)

    def truth(
        self,
        t_ns: int,
        uav_id: str,
        position_m: Sequence[float],
        velocity_mps: Sequence[float],
        crashed: bool,
    ) -> None:
        """The simulator's ground truth for one UAV (``--sim`` runs only)."""
        x, y, z = position_m
        vx, vy, vz = velocity_mps
        payload = {
            "uav_id": uav_id,
            "x_m": x,
            "y_m": y,
            "z_m": z,
            "vx_mps": vx,
            "vy_mps": vy,
            "vz_mps": vz,
            "crashed": bool(crashed),
        }
        t_log = self._log_ns(t_ns)
        self._write_log_time(ch.TRUTH, t_log, payload)
        self._scene.frame_thinned(t_log, f"{uav_id}/truth", (x, y, z))

    def obstacle_pose(
        self,
        t_ns: int,
        obstacle_id: str,
        position_m: Sequence[float],
        velocity_mps: Sequence[float],
        estimator_ts_ms: int,
    ) -> None:
        """One pose of a tracked obstacle as received (``t_ns``: receive time)."""
        x, y, z = position_m
        vx, vy, vz = velocity_mps
        self.write(
            ch.OBSTACLE_POSE,
            t_ns,
            {
                "obstacle_id": obstacle_id,
                "x_m": x,
                "y_m": y,
                "z_m": z,
                "vx_mps": vx,
                "vy_mps": vy,
                "vz_mps": vz,
                "estimator_ts_ms": estimator_ts_ms,
            },
        )

    def obstacles(
        self,
        t_ns: int,
        tick: int,
        obstacle_ids: Sequence[str],
        centers_m: Any,
        radii_m: Any,
        pose_ages_s: Any,
        stale: Any,
        velocities_mps: Any = None,
    ) -> None:
        """Every obstacle as the controller used it at ``tick`` (``velocities_mps`` None:
        zero)."""
        centers = np.asarray(centers_m, dtype=float).reshape(-1, 2)
        velocities = (
            np.zeros_like(centers)
            if velocities_mps is None
            else np.asarray(velocities_mps, dtype=float).reshape(-1, 2)
        )
        ages = [-1.0 if not math.isfinite(a) else float(a) for a in np.asarray(pose_ages_s)]
        t_log = self._log_ns(t_ns)
        stale_flags = [bool(v) for v in stale]
        self._write_log_time(
            ch.OBSTACLES,
            t_log,
            {
                "tick": tick,
                "obstacle_ids": list(obstacle_ids),
                "x_m": centers[:, 0].tolist(),
                "y_m": centers[:, 1].tolist(),
                "radius_m": np.asarray(radii_m, float).tolist(),
                "pose_age_s": ages,
                "stale": stale_flags,
                "vx_mps": velocities[:, 0].tolist(),
                "vy_mps": velocities[:, 1].tolist(),
            },
        )
        self._scene.obstacles(
            t_log, list(obstacle_ids), centers, radii_m, stale_flags, [a >= 0 for a in ages]
        )

    def obstacle_truth(self, t_ns: int, obstacle_ids: Sequence[str], centers_m: Any) -> None:
        """The simulator's ground truth of every obstacle's centre (``--sim`` only)."""
        centers = np.asarray(centers_m, dtype=float).reshape(-1, 2)
        self.write(
            ch.OBSTACLE_TRUTH,
            t_ns,
            {
                "obstacle_ids": list(obstacle_ids),
                "x_m": centers[:, 0].tolist(),
                "y_m": centers[:, 1].tolist(),
            },
        )

    def replan(
        self,
        t_ns: int,
        tick: int,
        uav_id: str,
        *,
        number: int,
        trigger: str,
        status: str,
        requested_tick: int,
        start_m: Sequence[float],
        latency_s: float,
        planning_time_s: float | None = None,
        iterations: int | None = None,
        path_m: Any = None,
        message: str = "",
    ) -> None:
        """A re-plan's outcome at ``tick`` (an ``applied`` one with its new path)."""
        path = np.zeros((0, 2)) if path_m is None else np.asarray(path_m, float).reshape(-1, 2)
        if len(path):
            self._scene.plan(self._log_ns(t_ns), uav_id, np.zeros((0, 2)), path)
        self.write(
            ch.REPLAN,
            t_ns,
            {
                "tick": tick,
                "uav_id": uav_id,
                "number": number,
                "trigger": trigger,
                "status": status,
                "requested_tick": requested_tick,
                "start_x_m": start_m[0],
                "start_y_m": start_m[1],
                "latency_s": latency_s,
                "planning_time_s": planning_time_s,
                "iterations": iterations,
                "x_m": path[:, 0].tolist(),
                "y_m": path[:, 1].tolist(),
                "message": message,
            },
        )

    def outcome(
        self,
        status: str,
        message: str,
        *,
        duration_s: float | None = None,
        uavs: Mapping[str, Mapping[str, Any]] | None = None,
        t_ns: int | None = None,
    ) -> None:
        """How the run ended; ``uavs`` maps each UAV id to facts such as ``{"landed": True,
        "reached_goal": True, "message": "..."}`` (written as a list with ``uav_id``)."""
        per_uav = [omit_none({"uav_id": uav_id, **facts}) for uav_id, facts in (uavs or {}).items()]
        payload = {"status": status, "message": message, "duration_s": duration_s, "uavs": per_uav}
        self.write(ch.OUTCOME, t_ns, payload, flush=True)

    # -- the machinery --------------------------------------------------------------------

    def write(
        self, topic: str, t_ns: int | None, payload: Mapping[str, Any], *, flush: bool = False
    ) -> None:
        """Append one message to a channel of :data:`CHANNELS` (the typed methods call this).

        :param t_ns: time in integer nanoseconds on the runner's clock; None stamps the
            message with ``clock_ns()``, or without a clock with the latest log time so far.
        """
        self._write_log_time(topic, self._log_ns(t_ns), payload, flush=flush)

    def _log_ns(self, t_ns: int | None) -> int | None:
        """The log time of a runner-clock time (None: ``clock_ns()`` now, or without a clock
        None, which the file reads as the latest log time so far)."""
        if t_ns is None and self._clock_ns is not None:
            t_ns = self._clock_ns()
        return None if t_ns is None else t_ns + self.log_time_offset_ns

    def _write_log_time(
        self, topic: str, t_log_ns: int | None, payload: Mapping[str, Any], *, flush: bool = False
    ) -> None:
        try:
            self._file.append(topic, t_log_ns, encode(payload), flush)
        except FlightLogError as exc:
            raise FlightLogError(f"{exc} (on {topic})") from exc
