"""read_flight_log: a flight log back as decoded messages and numpy arrays.

:func:`~rrtapf_flight.flightlog.scan.scan` indexes the file in one pass from the start (a log
whose writer was killed reads up to its last complete record, with ``truncated`` set); messages
are decoded per channel on first use.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import channels as ch
from rrtapf_flight.flightlog import records as rec
from rrtapf_flight.flightlog.codec import dataclass_from_dict, dataclass_to_dict, decode
from rrtapf_flight.flightlog.scan import Scan, scan


@dataclass(frozen=True)
class PoseTrack:
    """Every pose received from one UAV, in arrival order."""

    t_ns: np.ndarray
    """(K,) receive times, int64 ns."""
    position_m: np.ndarray
    """(K, 3)."""
    velocity_mps: np.ndarray
    """(K, 3)."""
    yaw_rad: np.ndarray
    """(K,)."""
    estimator_ts_ms: np.ndarray
    """(K,) firmware timestamps, int64 ms."""


@dataclass(frozen=True)
class TruthTrack:
    """The simulator's ground truth for one UAV (empty outside ``--sim`` runs)."""

    t_ns: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    crashed: np.ndarray
    """(K,) bool."""


@dataclass(frozen=True)
class TickInputs:
    """The controller's inputs over the ticks (from ``/rrtapf/tick``), for a re-run."""

    t_ns: np.ndarray
    """(T,) log time of each tick, int64 ns."""
    tick: np.ndarray
    """(T,) tick numbers."""
    uav_ids: list[str]
    """Column order of the arrays below (that of the first tick)."""
    position_m: np.ndarray
    """(T, N, 3) the pose position each tick used."""
    velocity_mps: np.ndarray
    """(T, N, 3)."""
    yaw_rad: np.ndarray
    """(T, N)."""
    pose_receive_ns: np.ndarray
    """(T, N) int64 receive time of each pose used; -1 where there was none yet."""
    estimator_ts_ms: np.ndarray
    """(T, N) int64 firmware timestamps; -1 where there was none."""
    active: np.ndarray
    """(T, N) bool: commanded by the controller."""
    present: np.ndarray
    """(T, N) bool: counted as a robot by the APF."""


@dataclass(frozen=True)
class ObstacleScenes:
    """Every obstacle as the controller used it, over the ticks (from ``/rrtapf/obstacles``;
    empty for a mission without tracked obstacles)."""

    tick: np.ndarray
    """(T,) tick numbers."""
    obstacle_ids: list[str]
    centers_m: np.ndarray
    """(T, M, 2)."""
    radii_m: np.ndarray
    """(T, M) radius the APF avoided."""
    pose_age_s: np.ndarray
    """(T, M) age of each tracked obstacle's pose; NaN for fixed ones."""
    stale: np.ndarray
    """(T, M) bool."""
    velocities_mps: np.ndarray | None = None
    """(T, M, 2) measured velocities the controller used; None: a log written before they
    were recorded."""


ABSENT_MEANS_OFF: dict[tuple[str, str], float] = {
    ("control", "moving_obstacle_brake_mps2"): 0.0,
    ("control", "fixed_obstacle_brake_mps2"): 0.0,
    ("control", "accel_feedforward_smoothing_s"): 0.0,
}
"""Control laws added after logs were first recorded, and the value that turns each off: a
mission recorded without the field flew without the law, so its rebuilt mission (what
``replay --rerun`` flies again) has it off rather than at today's default."""


REMOVED: frozenset[tuple[str, str]] = frozenset({("control", "spin_wait_s")})
"""Fields older versions recorded that this one no longer has, dropped when a mission is
rebuilt: ``spin_wait_s`` was a busy wait before each tick's deadline (timing only: it changed
nothing the controller computes)."""


def _as_this_version(recorded: Any) -> Any:
    """``recorded`` (a mission dict) with the fields of :data:`REMOVED` dropped and every
    field of :data:`ABSENT_MEANS_OFF` that it lacks set to off (a new dict; anything that is
    not a mission dict as it is)."""
    if not isinstance(recorded, dict):
        return recorded
    out = dict(recorded)
    for section, name in REMOVED:
        part = out.get(section)
        if isinstance(part, dict) and name in part:
            out[section] = {k: v for k, v in part.items() if k != name}
    for (section, name), off in ABSENT_MEANS_OFF.items():
        part = out.get(section, {})
        if isinstance(part, dict) and name not in part:
            out[section] = {**part, name: off}
    return out


class FlightLog:
    """A flight log as read by :func:`read_flight_log`.

    :ivar path: the file.
    :ivar format_version: the format version the writer used (<= FORMAT_VERSION).
    :ivar run_info: the writer's ``run_info`` dict.
    :ivar truncated: the file ends before its Footer (the writer did not close it).
    :ivar library: the MCAP Header's library string.
    """

    def __init__(self, path: Path, data: bytes, scanned: Scan) -> None:
        self.path = path
        self.format_version = scanned.format_version
        self.run_info = scanned.run_info
        self.library = scanned.library
        self.truncated = scanned.truncated
        self._data = data
        self._topics = scanned.topics
        self._index = scanned.index
        self._decoded: dict[str, list[dict[str, Any]]] = {}
        self._mission_dict: dict[str, Any] | None = None

    def channels(self) -> list[str]:
        """Topics declared in the file, in file order."""
        return list(self._topics)

    def message_count(self, topic: str) -> int:
        channel_id = self._topic_id(topic)
        return 0 if channel_id is None else len(self._index[channel_id].starts)

    def messages(self, topic: str) -> list[dict[str, Any]]:
        """Decoded messages of one channel in file order, each with ``log_time_ns`` added and
        every field of the channel that the message leaves out given as None.

        The list is cached: treat it as read-only.
        """
        cached = self._decoded.get(topic)
        if cached is not None:
            return cached
        channel_id = self._topic_id(topic)
        out: list[dict[str, Any]] = []
        spec = ch.BY_TOPIC.get(topic)
        optional = () if spec is None else [f.name for f in spec.fields if f.type.endswith("|null")]
        if channel_id is not None:
            idx = self._index[channel_id]
            data = self._data
            for start, end, t_ns in zip(idx.starts, idx.ends, idx.times, strict=True):
                try:
                    msg = decode(data[start:end])
                except ValueError as exc:
                    raise FlightLogError(
                        f"{self.path}: corrupt message at byte {start} on {topic}: {exc}"
                    ) from exc
                for name in optional:
                    if name not in msg:
                        msg[name] = None
                msg[ch.TIME_KEY] = t_ns
                out.append(msg)
        self._decoded[topic] = out
        return out

    def time_range_ns(self) -> tuple[int, int] | None:
        """(first, last) log time over all messages, or None for a log without messages."""
        firsts = [min(idx.times) for idx in self._index.values() if idx.times]
        lasts = [max(idx.times) for idx in self._index.values() if idx.times]
        return (min(firsts), max(lasts)) if firsts else None

    # -- convenience accessors ------------------------------------------------------------

    @property
    def mission_dict(self) -> dict[str, Any] | None:
        """The mission as recorded, as the dict of the Mission dataclass (fields the record
        leaves out, such as an unbounded ``z_max_m``, given their defaults, except the control
        laws of :data:`ABSENT_MEANS_OFF`; the fields of :data:`REMOVED` dropped), or None.
        Cached: :meth:`mission` rebuilds from this dict."""
        if self._mission_dict is None:
            msgs = self.messages(ch.MISSION)
            if not msgs:
                return None
            recorded = _as_this_version(msgs[0]["mission"])
            try:
                self._mission_dict = dataclass_to_dict(self._rebuild_mission(recorded))
            except FlightLogError:  # another version's mission: as recorded
                self._mission_dict = recorded
        return self._mission_dict

    @property
    def seed(self) -> int | None:
        msgs = self.messages(ch.MISSION)
        return msgs[0]["seed"] if msgs else None

    def mission(self) -> Any:
        """The recorded mission rebuilt as a :class:`~rrtapf_flight.mission.model.Mission`."""
        as_dict = self.mission_dict
        if as_dict is None:
            raise FlightLogError(f"{self.path}: the log holds no mission")
        return self._rebuild_mission(as_dict)

    def _rebuild_mission(self, as_dict: dict[str, Any]) -> Any:
        from rrtapf_flight.mission.model import Mission

        try:
            return dataclass_from_dict(Mission, as_dict)
        except (TypeError, ValueError, KeyError) as exc:
            raise FlightLogError(
                f"{self.path}: the recorded mission does not fit this version's Mission: {exc}"
            ) from exc

    def uav_ids(self) -> list[str]:
        """UAV ids: the mission's order, else order of first appearance in plans and poses."""
        mission = self.mission_dict
        if mission is not None and isinstance(mission.get("uavs"), list):
            return [str(u["id"]) for u in mission["uavs"]]
        seen: dict[str, None] = {}
        for topic in (ch.PLAN, ch.POSE):
            for m in self.messages(topic):
                seen.setdefault(m["uav_id"], None)
        return list(seen)

    def plans(self) -> dict[str, dict[str, Any]]:
        """Plan message per UAV id (the last one, if a UAV was planned twice)."""
        return {m["uav_id"]: m for m in self.messages(ch.PLAN)}

    def paths(self, uav_id: str) -> tuple[np.ndarray, np.ndarray]:
        """(raw (K, 2), smoothed (P, 2)) planned paths of one UAV; KeyError if not planned."""
        plan = self.plans()[uav_id]
        raw = np.column_stack([plan["raw_x_m"], plan["raw_y_m"]]).astype(float).reshape(-1, 2)
        smooth = np.column_stack([plan["smooth_x_m"], plan["smooth_y_m"]]).astype(float)
        return raw, smooth.reshape(-1, 2)

    def events(self) -> list[dict[str, Any]]:
        return self.messages(ch.EVENT)

    def outcome(self) -> dict[str, Any] | None:
        """The outcome message, or None (e.g. a truncated log)."""
        msgs = self.messages(ch.OUTCOME)
        return msgs[-1] if msgs else None

    def columns(
        self, topic: str, fields: list[str] | tuple[str, ...], *, uav_id: str | None = None
    ) -> dict[str, np.ndarray]:
        """Selected fields of a channel as arrays (plus ``log_time_ns``), optionally one UAV's.

        null becomes nan (the array is then float); booleans stay bool, strings str.
        """
        msgs = self.messages(topic)
        if uav_id is not None:
            msgs = [m for m in msgs if m.get("uav_id") == uav_id]
        out = {ch.TIME_KEY: np.array([m[ch.TIME_KEY] for m in msgs], dtype=np.int64)}
        for name in fields:
            values = [m.get(name) for m in msgs]
            if any(v is None for v in values):
                values = [np.nan if v is None else v for v in values]
            out[name] = np.array(values) if values else np.empty(0)
        return out

    def poses(self, uav_id: str) -> PoseTrack:
        c = self.columns(ch.POSE, ch.BY_TOPIC[ch.POSE].field_names()[1:], uav_id=uav_id)
        return PoseTrack(
            t_ns=c[ch.TIME_KEY],
            position_m=_stack(c, "x_m", "y_m", "z_m"),
            velocity_mps=_stack(c, "vx_mps", "vy_mps", "vz_mps"),
            yaw_rad=c["yaw_rad"].astype(float),
            estimator_ts_ms=c["estimator_ts_ms"].astype(np.int64),
        )

    def truth(self, uav_id: str) -> TruthTrack:
        c = self.columns(ch.TRUTH, ch.BY_TOPIC[ch.TRUTH].field_names()[1:], uav_id=uav_id)
        return TruthTrack(
            t_ns=c[ch.TIME_KEY],
            position_m=_stack(c, "x_m", "y_m", "z_m"),
            velocity_mps=_stack(c, "vx_mps", "vy_mps", "vz_mps"),
            crashed=c["crashed"].astype(bool),
        )

    def tick_inputs(self) -> TickInputs:
        """The ``/rrtapf/tick`` messages as arrays (every tick must list the same UAVs)."""
        msgs = self.messages(ch.TICK_INPUT)
        ids = list(msgs[0]["uav_ids"]) if msgs else []
        for m in msgs:
            if m["uav_ids"] != ids:
                raise FlightLogError(f"{self.path}: tick {m['tick']} lists other UAVs than tick 0")
        n = len(ids)

        def ints(key: str) -> np.ndarray:
            rows = [[-1 if v is None else v for v in m[key]] for m in msgs]
            return np.array(rows, dtype=np.int64).reshape(len(msgs), n)

        def floats(*keys: str) -> np.ndarray:
            stacked = [np.column_stack([m[k] for k in keys]) for m in msgs]
            return np.array(stacked, dtype=float).reshape(len(msgs), n, len(keys))

        return TickInputs(
            t_ns=np.array([m[ch.TIME_KEY] for m in msgs], dtype=np.int64),
            tick=np.array([m["tick"] for m in msgs], dtype=np.int64),
            uav_ids=ids,
            position_m=floats("x_m", "y_m", "z_m"),
            velocity_mps=floats("vx_mps", "vy_mps", "vz_mps"),
            yaw_rad=floats("yaw_rad").reshape(len(msgs), n),
            pose_receive_ns=ints("pose_receive_ns"),
            estimator_ts_ms=ints("estimator_ts_ms"),
            active=np.array([m["active"] for m in msgs], bool).reshape(len(msgs), n),
            present=np.array([m.get("present", [True] * n) for m in msgs], bool).reshape(
                len(msgs), n
            ),
        )

    def obstacle_scenes(self) -> ObstacleScenes:
        """The ``/rrtapf/obstacles`` messages as arrays (every tick lists the same obstacles)."""
        msgs = self.messages(ch.OBSTACLES)
        ids = list(msgs[0]["obstacle_ids"]) if msgs else []
        if any(m["obstacle_ids"] != ids for m in msgs):
            raise FlightLogError(f"{self.path}: the ticks list different obstacles")
        t, m = len(msgs), len(ids)

        def floats(key: str, none: tuple[Any, ...] = (None,)) -> np.ndarray:
            rows = [[np.nan if v in none else v for v in msg[key]] for msg in msgs]
            return np.array(rows, dtype=float).reshape(t, m)

        return ObstacleScenes(
            tick=np.array([msg["tick"] for msg in msgs], dtype=np.int64),
            obstacle_ids=ids,
            centers_m=np.stack([floats("x_m"), floats("y_m")], axis=-1).reshape(t, m, 2),
            radii_m=floats("radius_m"),
            pose_age_s=floats("pose_age_s", none=(None, -1)),  # None: format 2, -1: 3
            stale=np.array([msg["stale"] for msg in msgs], dtype=bool).reshape(t, m),
            velocities_mps=(
                np.stack([floats("vx_mps"), floats("vy_mps")], axis=-1).reshape(t, m, 2)
                if msgs and all("vx_mps" in msg for msg in msgs)
                else None
            ),
        )

    def force_series(self, kind: str) -> np.ndarray:
        """(T, N, 2) array of one force component over the ticks (``kind``: "attractive",
        "repulsive_obstacles", "repulsive_robots", "perturbation" or "total"); nan where not
        recorded. UAVs in each message's ``uav_ids`` order (the mission's)."""
        if kind not in {name for name, _, _ in ch.FORCE_KINDS}:
            raise KeyError(f"no force component {kind!r}")
        rows = []
        for m in self.messages(ch.FORCES):
            n = len(m["uav_ids"])
            x, y = m.get(f"{kind}_x"), m.get(f"{kind}_y")
            if x is None or y is None:
                rows.append(np.full((n, 2), np.nan))
            else:
                rows.append(np.column_stack([x, y]).astype(float).reshape(n, 2))
        if not rows:
            return np.empty((0, 0, 2))
        return np.stack(rows)

    def _topic_id(self, topic: str) -> int | None:
        if topic not in ch.BY_TOPIC and topic not in self._topics:
            raise KeyError(f"no channel {topic!r} in the flight log format")
        return self._topics.get(topic)


def _stack(c: dict[str, np.ndarray], *names: str) -> np.ndarray:
    return np.column_stack([c[n].astype(float) for n in names]).reshape(-1, len(names))


def read_flight_log(path: str | os.PathLike[str]) -> FlightLog:
    """Read a flight log written by :class:`~rrtapf_flight.flightlog.FlightLogWriter`.

    :raises FlightLogError: (one line naming the file) when the file cannot be read, is not
        MCAP, is MCAP but not a flight log, ends before its header (magic, Header and the
        ``rrtapf`` Metadata record) is complete, is from a newer format version, or is corrupt.
    """
    path = Path(path)
    try:
        if not stat.S_ISREG(path.stat().st_mode):  # a FIFO, /dev/zero: would block or never end
            raise FlightLogError(f"{path}: not a regular file, so not a flight log")
        data = path.read_bytes()
    except OSError as exc:
        raise FlightLogError(f"{path}: cannot read flight log: {exc.strerror or exc}") from exc
    try:
        return FlightLog(path, data, scan(path, data))
    except rec.RecordError as exc:
        raise FlightLogError(f"{path}: corrupt flight log: {exc}") from exc


def parse_flight_log(data: bytes, name: str = "<bytes>") -> FlightLog:
    """:func:`read_flight_log` for a log already in memory; ``name`` stands in for the path."""
    try:
        raw = bytes(data)
        return FlightLog(Path(name), raw, scan(Path(name), raw))
    except rec.RecordError as exc:
        raise FlightLogError(f"{name}: corrupt flight log: {exc}") from exc
