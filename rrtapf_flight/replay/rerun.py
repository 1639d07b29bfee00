"""``rrtapf replay LOG --rerun``: the recorded inputs through today's controller, outputs compared.

A fresh :class:`~rrtapf_flight.controller.navigator.Navigator` is built from the recorded mission,
smoothed paths and seed, and fed, tick by tick in log order, exactly what the runner fed its own
navigator: the horizontal poses of ``/rrtapf/tick`` (NaN while a reference was held for a stale
pose), the ``active`` and ``present`` masks, and, for a mission with tracked obstacles, where
each obstacle was (``/rrtapf/obstacles``); a path re-planned in flight is swapped in at the
tick the runner swapped it in (``/rrtapf/replan``). Its references (position and velocity),
setpoints and total APF forces are compared with the recorded ones, matched by (tick, UAV).
The navigator uses the nominal control period, not the ticks' timestamps, so the timestamps
are compared only in that the ticks are replayed in their recorded order.

A log re-run by the code that wrote it matches exactly (every difference 0.0): the reader returns
the very floats the runner wrote and the navigator is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.controller.obstacles import ObstacleScene
from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import FlightLog
from rrtapf_flight.replay.series import FlightSeries, flight_series

COMPARED = ("reference_m", "reference_velocity_mps", "setpoint_m", "total_force")
"""What is compared: FlightSeries fields, each (T, N, D)."""


@dataclass(frozen=True)
class UavRerun:
    uav_id: str
    ticks_compared: int
    max_difference: dict[str, float]
    """Largest absolute difference per compared quantity (m, m/s, force unit)."""
    first_divergent_tick: int | None
    """First tick where some output differs by more than the tolerance; None: none."""

    @property
    def max_position_difference_m(self) -> float:
        return max(self.max_difference["reference_m"], self.max_difference["setpoint_m"])


@dataclass(frozen=True)
class RerunResult:
    ticks: int
    tolerance: float
    uavs: list[UavRerun]

    @property
    def matches(self) -> bool:
        return all(u.first_divergent_tick is None for u in self.uavs)

    @property
    def first_divergent_tick(self) -> int | None:
        ticks = [u.first_divergent_tick for u in self.uavs if u.first_divergent_tick is not None]
        return min(ticks) if ticks else None

    def as_dict(self) -> dict[str, Any]:
        return {
            "ticks": self.ticks,
            "tolerance": self.tolerance,
            "matches": self.matches,
            "first_divergent_tick": self.first_divergent_tick,
            "uavs": {
                u.uav_id: {
                    "ticks_compared": u.ticks_compared,
                    "max_difference": dict(u.max_difference),
                    "first_divergent_tick": u.first_divergent_tick,
                }
                for u in self.uavs
            },
        }


def rerun_outputs(log: FlightLog, series: FlightSeries) -> dict[str, np.ndarray]:
    """Today's navigator's outputs on the recorded inputs, as (T, N, D) arrays like ``series``'
    (setpoints NaN where the runner sent none: UAVs that were not active), and its goal test
    ``at_goal`` (T, N), which the log does not record."""
    if not series.count:
        raise FlightLogError(f"{log.path}: the log holds no navigation tick to re-run")
    mission = log.mission()
    ids = series.uav_ids
    if ids != [u.id for u in mission.uavs]:
        raise FlightLogError(f"{log.path}: the ticks list other UAVs than the mission")
    try:
        paths = [log.paths(uav)[1] for uav in ids]
    except KeyError as exc:
        raise FlightLogError(f"{log.path}: no plan recorded for UAV {exc}") from exc
    seed = log.seed
    if seed is None:
        raise FlightLogError(f"{log.path}: the log holds no seed")
    navigator = Navigator(mission, paths, seed)
    scenes = _recorded_scenes(log, mission)
    new_paths = _applied_replans(log, ids)
    t, n = series.count, len(ids)
    out = {name: np.full((t, n, 3), np.nan) for name in COMPARED[:3]}
    out["total_force"] = np.full((t, n, 2), np.nan)
    out["at_goal"] = np.zeros((t, n), dtype=bool)
    for k in range(t):
        active = series.active[k]
        obstacles = None
        if scenes is not None:
            obstacles = scenes.get(int(series.tick[k]))
            if obstacles is None:
                raise FlightLogError(
                    f"{log.path}: tick {int(series.tick[k])} has no "
                    "/rrtapf/obstacles record (a mission with tracked "
                    "obstacles needs one per tick)"
                )
        for index, path in new_paths.get(int(series.tick[k]), ()):
            navigator.replace_path(index, path)  # as the runner did, before this tick
        result = navigator.tick(
            series.position_m[k][:, :2], active, series.present[k], obstacles=obstacles
        )
        refs = result.references
        out["reference_m"][k] = np.column_stack([refs.position_m, navigator.altitudes_m])
        out["reference_velocity_mps"][k] = np.column_stack([refs.velocity_mps, np.zeros(n)])
        out["setpoint_m"][k, active] = result.setpoints_m[active]
        out["total_force"][k] = result.forces.total
        out["at_goal"][k] = result.at_goal
    return out


def _recorded_scenes(log: FlightLog, mission: Any) -> dict[int, ObstacleScene] | None:
    """The obstacles each tick used, by tick (None: the mission tracks none, all stood still)."""
    if not mission.tracked_indices():
        return None
    recorded = log.obstacle_scenes()
    return {
        int(tick): ObstacleScene(
            recorded.centers_m[i],
            recorded.radii_m[i],
            recorded.pose_age_s[i],
            recorded.stale[i],
            None if recorded.velocities_mps is None else recorded.velocities_mps[i],
        )
        for i, tick in enumerate(recorded.tick)
    }


def _applied_replans(log: FlightLog, ids: list[str]) -> dict[int, list[tuple[int, np.ndarray]]]:
    """The re-planned paths the runner swapped in, by tick (``/rrtapf/replan``, applied)."""
    out: dict[int, list[tuple[int, np.ndarray]]] = {}
    for m in log.messages("/rrtapf/replan"):
        if m["status"] == "applied":
            path = np.column_stack([m["x_m"], m["y_m"]]).astype(float)
            out.setdefault(int(m["tick"]), []).append((ids.index(m["uav_id"]), path))
    return out


def _difference(recorded: np.ndarray, replayed: np.ndarray) -> np.ndarray:
    """(T, N) largest absolute component difference; NaN on both sides is equal, NaN on one
    side is an infinite difference."""
    both_nan = np.isnan(recorded) & np.isnan(replayed)
    diff = np.abs(recorded - replayed)
    diff = np.where(both_nan, 0.0, np.where(np.isnan(diff), np.inf, diff))
    return diff.max(axis=2) if diff.shape[2] else np.zeros(diff.shape[:2])


def rerun(
    log: FlightLog, tolerance: float = 0.0, series: FlightSeries | None = None
) -> RerunResult:
    """Re-run the controller on the recorded inputs and compare (see the module docstring).

    A tick whose outputs were not all recorded (the last tick of a truncated log) is compared on
    what it recorded: missing recorded values are not differences.
    """
    series = series if series is not None else flight_series(log)
    replayed = rerun_outputs(log, series)
    diffs = {}
    for name in COMPARED:
        recorded = getattr(series, name)
        missing = np.all(np.isnan(recorded), axis=2, keepdims=True)
        diffs[name] = _difference(np.where(missing, replayed[name], recorded), replayed[name])
    uavs = []
    for i, uav in enumerate(series.uav_ids):
        worst = (
            np.max(np.stack([d[:, i] for d in diffs.values()]), axis=0)
            if series.count
            else np.zeros(0)
        )
        over = np.nonzero(worst > tolerance)[0]
        uavs.append(
            UavRerun(
                uav_id=uav,
                ticks_compared=series.count,
                max_difference={
                    name: float(d[:, i].max()) if series.count else 0.0 for name, d in diffs.items()
                },
                first_divergent_tick=int(series.tick[over[0]]) if len(over) else None,
            )
        )
    return RerunResult(ticks=series.count, tolerance=tolerance, uavs=uavs)


def format_rerun(result: dict[str, Any]) -> str:
    """The ``--rerun`` comparison (its :meth:`RerunResult.as_dict`) for a terminal."""
    verdict = (
        "outputs match"
        + (" exactly" if result["tolerance"] == 0 else f" within {result['tolerance']:g}")
        if result["matches"]
        else f"outputs DIVERGE from tick {result['first_divergent_tick']}"
    )
    lines = [f"re-run of {result['ticks']} ticks through today's controller: {verdict}"]
    for uav, u in result["uavs"].items():
        d = u["max_difference"]
        first = u["first_divergent_tick"]
        lines.append(
            f"  {uav}: max difference reference {d['reference_m']:.3g} m, velocity "
            f"{d['reference_velocity_mps']:.3g} m/s, setpoint {d['setpoint_m']:.3g} m, "
            f"force {d['total_force']:.3g}; "
            + ("no divergence" if first is None else f"first diverges at tick {first}")
        )
    return "\n".join(lines)
