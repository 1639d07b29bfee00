"""The navigation loop of a flight log as aligned per-tick arrays.

Every per-tick channel (``/rrtapf/tick``, ``/rrtapf/reference``, ``/rrtapf/setpoint``,
``/rrtapf/forces``, ``/rrtapf/loop``) is matched by its ``tick`` number (and ``uav_id``) onto the
rows of ``/rrtapf/tick``, so that row k of every array describes the same loop tick. What a tick
did not record (a setpoint for a UAV that was not commanded, the last tick of a truncated log)
is NaN (False for flags).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrtapf_flight.flightlog import FlightLog
from rrtapf_flight.flightlog import channels as ch


@dataclass(frozen=True)
class FlightSeries:
    """The navigation loop, one row per recorded tick (T rows, N UAVs in ``uav_ids`` order)."""

    uav_ids: list[str]
    tick: np.ndarray
    """(T,) tick numbers."""
    t_ns: np.ndarray
    """(T,) log time of each tick, int64 ns."""
    position_m: np.ndarray
    """(T, N, 3) the pose each tick used (x, y NaN while a UAV's reference was held for a
    stale pose, all NaN before its first pose)."""
    active: np.ndarray
    """(T, N) commanded by the controller (flying)."""
    present: np.ndarray
    """(T, N) counted as a robot by the APF."""
    reference_m: np.ndarray
    """(T, N, 3) reference position after the tick (z: the UAV's altitude)."""
    reference_velocity_mps: np.ndarray
    """(T, N, 3)."""
    waiting: np.ndarray
    """(T, N) the reference waited for its UAV."""
    setpoint_m: np.ndarray
    """(T, N, 3) setpoint sent (NaN: none sent to that UAV that tick)."""
    total_force: np.ndarray
    """(T, N, 2) total APF force (eq. 11)."""
    equilibrium: np.ndarray
    """(T, N) force-equilibrium test of the tick."""
    in_safe_zone: np.ndarray
    """(T, N) the reference was in the safe zone for the tick's forces (as logged)."""
    at_goal: np.ndarray
    """(T, N) the navigator's goal test of the tick (as logged)."""
    period_s: np.ndarray
    """(T,) from ``/rrtapf/loop``; NaN where the loop record is missing (so are the next)."""
    compute_s: np.ndarray
    overrun: np.ndarray
    lateness_s: np.ndarray
    max_pose_age_s: np.ndarray

    @property
    def count(self) -> int:
        return len(self.tick)

    @property
    def t_s(self) -> np.ndarray:
        """(T,) seconds since the first tick (the start of navigation)."""
        if not len(self.t_ns):
            return np.zeros(0)
        return (self.t_ns - self.t_ns[0]) / 1e9

    def navigating(self, index: int) -> np.ndarray:
        """(T,) rows where UAV ``index`` was commanded and its horizontal pose is known."""
        xy = self.position_m[:, index, :2]
        return self.active[:, index] & np.all(np.isfinite(xy), axis=1)


def _per_uav(
    log: FlightLog, topic: str, rows: dict[int, int], ids: list[str], fields: tuple[str, ...]
) -> np.ndarray:
    out = np.full((len(rows), len(ids), len(fields)), np.nan)
    column = {uav: i for i, uav in enumerate(ids)}
    for m in log.messages(topic):
        row = rows.get(m.get("tick"))
        col = column.get(m.get("uav_id"))
        if row is None or col is None:
            continue
        out[row, col] = [np.nan if m.get(f) is None else m[f] for f in fields]
    return out


def _per_tick(
    log: FlightLog, topic: str, rows: dict[int, int], fields: tuple[str, ...]
) -> np.ndarray:
    out = np.full((len(rows), len(fields)), np.nan)
    for m in log.messages(topic):
        row = rows.get(m.get("tick"))
        if row is not None:
            out[row] = [np.nan if m.get(f) is None else float(m[f]) for f in fields]
    return out


FLAGS = ("equilibrium", "in_safe_zone", "at_goal")
"""Per-UAV booleans of ``/rrtapf/forces`` (False where a record lacks them)."""


def _forces(
    log: FlightLog, rows: dict[int, int], ids: list[str]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    total = np.full((len(rows), len(ids), 2), np.nan)
    flags = {key: np.zeros((len(rows), len(ids)), dtype=bool) for key in FLAGS}
    for m in log.messages(ch.FORCES):
        row = rows.get(m.get("tick"))
        if row is None or list(m["uav_ids"]) != ids:
            continue
        total[row] = np.column_stack([m["total_x"], m["total_y"]])
        for key in FLAGS:
            if m.get(key) is not None:
                flags[key][row] = np.asarray(m[key], dtype=bool)
    return total, flags


def flight_series(log: FlightLog) -> FlightSeries:
    """The per-tick channels of ``log`` aligned on its ``/rrtapf/tick`` rows."""
    inputs = log.tick_inputs()
    ids = inputs.uav_ids or log.uav_ids()
    rows = {int(t): k for k, t in enumerate(inputs.tick)}
    reference = _per_uav(
        log, ch.REFERENCE, rows, ids, ("x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "waiting")
    )
    setpoint = _per_uav(log, ch.SETPOINT, rows, ids, ("x_m", "y_m", "z_m"))
    loop = _per_tick(
        log, ch.LOOP, rows, ("period_s", "compute_s", "overrun", "lateness_s", "max_pose_age_s")
    )
    total, flags = _forces(log, rows, ids)
    n = len(ids)
    position = inputs.position_m if inputs.position_m.size else np.empty((0, n, 3))
    return FlightSeries(
        uav_ids=list(ids),
        tick=inputs.tick,
        t_ns=inputs.t_ns,
        position_m=position,
        active=inputs.active.reshape(len(rows), n),
        present=inputs.present.reshape(len(rows), n),
        reference_m=reference[..., 0:3],
        reference_velocity_mps=reference[..., 3:6],
        waiting=reference[..., 6] == 1.0,
        setpoint_m=setpoint,
        total_force=total,
        equilibrium=flags["equilibrium"],
        in_safe_zone=flags["in_safe_zone"],
        at_goal=flags["at_goal"],
        period_s=loop[:, 0],
        compute_s=loop[:, 1],
        overrun=loop[:, 2] == 1.0,
        lateness_s=loop[:, 3],
        max_pose_age_s=loop[:, 4],
    )


def obstacle_centers_per_tick(log: FlightLog, series: FlightSeries) -> np.ndarray:
    """(T, M, 2): where the controller had every obstacle at each tick of ``series``
    (``/rrtapf/obstacles``; the mission's centres for a tick without a record)."""
    scenes = log.obstacle_scenes()
    by_tick = {int(t): i for i, t in enumerate(scenes.tick)}
    out = np.repeat(log.mission().obstacle_centers_m()[None], series.count, axis=0)
    for k, tick in enumerate(series.tick):
        i = by_tick.get(int(tick))
        if i is not None:
            out[k] = scenes.centers_m[i]
    return out
