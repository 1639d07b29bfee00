"""read_flight_log: a flight log back as decoded messages and numpy arrays.

The reader walks the records from the start (it never needs the summary), so a log whose writer
was killed reads up to its last complete record, with ``truncated`` set. Messages are indexed in
one pass and decoded per channel on first use.
"""

from __future__ import annotations

import os
import struct
import zlib
from array import array
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import channels as ch
from rrtapf_flight.flightlog import records as rec
from rrtapf_flight.flightlog.codec import dataclass_from_dict, decode

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")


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


class _Index:
    """Where each message of one channel lies: data start, data end, log time."""

    __slots__ = ("starts", "ends", "times")

    def __init__(self) -> None:
        self.starts = array("Q")
        self.ends = array("Q")
        self.times = array("Q")


class FlightLog:
    """A flight log as read by :func:`read_flight_log`.

    :ivar path: the file.
    :ivar format_version: the format version the writer used (<= FORMAT_VERSION).
    :ivar run_info: the writer's ``run_info`` dict.
    :ivar truncated: the file ends before its Footer (the writer did not close it).
    :ivar library: the MCAP Header's library string.
    """

    def __init__(
        self,
        path: Path,
        data: bytes,
        *,
        format_version: int,
        run_info: dict[str, Any],
        library: str,
        truncated: bool,
        topics: dict[str, int],
        index: dict[int, _Index],
    ) -> None:
        self.path = path
        self.format_version = format_version
        self.run_info = run_info
        self.library = library
        self.truncated = truncated
        self._data = data
        self._topics = topics
        self._index = index
        self._decoded: dict[str, list[dict[str, Any]]] = {}

    def channels(self) -> list[str]:
        """Topics declared in the file, in file order."""
        return list(self._topics)

    def message_count(self, topic: str) -> int:
        channel_id = self._topic_id(topic)
        return 0 if channel_id is None else len(self._index[channel_id].starts)

    def messages(self, topic: str) -> list[dict[str, Any]]:
        """Decoded messages of one channel in file order, each with ``log_time_ns`` added.

        The list is cached: treat it as read-only.
        """
        cached = self._decoded.get(topic)
        if cached is not None:
            return cached
        channel_id = self._topic_id(topic)
        out: list[dict[str, Any]] = []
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
        """The mission as recorded (a dict of the Mission dataclass), or None."""
        msgs = self.messages(ch.MISSION)
        return msgs[0]["mission"] if msgs else None

    @property
    def seed(self) -> int | None:
        msgs = self.messages(ch.MISSION)
        return msgs[0]["seed"] if msgs else None

    def mission(self) -> Any:
        """The recorded mission rebuilt as a :class:`~rrtapf_flight.mission.model.Mission`."""
        from rrtapf_flight.mission.model import Mission

        as_dict = self.mission_dict
        if as_dict is None:
            raise FlightLogError(f"{self.path}: the log holds no mission")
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
        data = path.read_bytes()
    except OSError as exc:
        raise FlightLogError(f"{path}: cannot read flight log: {exc.strerror or exc}") from exc
    try:
        return _parse(path, data)
    except rec.RecordError as exc:
        raise FlightLogError(f"{path}: corrupt flight log: {exc}") from exc


def parse_flight_log(data: bytes, name: str = "<bytes>") -> FlightLog:
    """:func:`read_flight_log` for a log already in memory; ``name`` stands in for the path."""
    try:
        return _parse(Path(name), bytes(data))
    except rec.RecordError as exc:
        raise FlightLogError(f"{name}: corrupt flight log: {exc}") from exc


def _parse(path: Path, data: bytes) -> FlightLog:
    size = len(data)
    if size == 0:
        raise FlightLogError(f"{path}: empty file, not a flight log")
    if not data.startswith(rec.MAGIC):
        if rec.MAGIC.startswith(data):
            raise FlightLogError(f"{path}: flight log truncated inside its header")
        raise FlightLogError(f"{path}: not an MCAP file, so not a flight log")
    library = _read_header(path, data)
    pos, format_version, run_info = _read_preamble(path, data, library)

    topics: dict[str, int] = {}
    index: dict[int, _Index] = {}
    truncated = True
    data_end_at: int | None = None
    data_end_crc = 0
    prefix = rec.RECORD_PREFIX
    op_message = rec.OP_MESSAGE
    message_fixed = rec.MESSAGE_FIXED_LEN
    while pos + prefix.size <= size:
        opcode, length = prefix.unpack_from(data, pos)
        body = pos + prefix.size
        end = body + length
        if end > size:
            break
        if opcode == rec.OP_FOOTER:
            truncated = _check_trailing_magic(path, data, end)
            break
        if data_end_at is not None:
            pass  # summary section: nothing in it that the data section did not hold
        elif opcode == op_message:
            if length < message_fixed:
                raise FlightLogError(f"{path}: corrupt message record at byte {pos}")
            (channel_id,) = _U16.unpack_from(data, body)
            (t_ns,) = _U64.unpack_from(data, body + 6)
            idx = index.get(channel_id)
            if idx is None:
                raise FlightLogError(
                    f"{path}: corrupt record at byte {pos}: message on undeclared channel "
                    f"{channel_id}"
                )
            idx.starts.append(body + message_fixed)
            idx.ends.append(end)
            idx.times.append(t_ns)
        elif opcode == rec.OP_CHANNEL:
            channel_id, _, topic, encoding, _ = rec.parse_channel(data, body, end)
            if encoding == ch.MESSAGE_ENCODING:
                topics[topic] = channel_id
                index[channel_id] = _Index()
        elif opcode == rec.OP_DATA_END:
            if length < 4:
                raise FlightLogError(f"{path}: corrupt DataEnd record at byte {pos}")
            data_end_at = pos
            (data_end_crc,) = _U32.unpack_from(data, body)
        pos = end
    if not truncated and data_end_at is not None and data_end_crc != 0:
        if zlib.crc32(memoryview(data)[:data_end_at]) != data_end_crc:
            raise FlightLogError(f"{path}: corrupt flight log: data section CRC mismatch")
    return FlightLog(
        path,
        data,
        format_version=format_version,
        run_info=run_info,
        library=library,
        truncated=truncated,
        topics=topics,
        index=index,
    )


def _read_header(path: Path, data: bytes) -> str:
    pos = len(rec.MAGIC)
    if pos + rec.RECORD_PREFIX.size > len(data):
        raise FlightLogError(f"{path}: flight log truncated inside its header")
    opcode, length = rec.RECORD_PREFIX.unpack_from(data, pos)
    if opcode != rec.OP_HEADER:
        raise FlightLogError(f"{path}: not a valid MCAP file (no Header record)")
    body = pos + rec.RECORD_PREFIX.size
    if body + length > len(data):
        raise FlightLogError(f"{path}: flight log truncated inside its header")
    _, after = rec.read_string(data, body, body + length)
    library, _ = rec.read_string(data, after, body + length)
    return library


def _read_preamble(path: Path, data: bytes, library: str) -> tuple[int, int, dict[str, Any]]:
    """The ``rrtapf`` Metadata record right after the Header: (end, format_version, run_info)."""
    (header_len,) = _U64.unpack_from(data, len(rec.MAGIC) + 1)
    pos = len(rec.MAGIC) + rec.RECORD_PREFIX.size + header_len
    not_ours = f"{path}: an MCAP file but not an rrtapf flight log (library {library!r})"
    if pos + rec.RECORD_PREFIX.size > len(data):
        if library.startswith("rrtapf"):
            raise FlightLogError(f"{path}: flight log truncated inside its header")
        raise FlightLogError(not_ours)
    opcode, length = rec.RECORD_PREFIX.unpack_from(data, pos)
    body = pos + rec.RECORD_PREFIX.size
    if opcode != rec.OP_METADATA:
        raise FlightLogError(not_ours)
    if body + length > len(data):
        raise FlightLogError(f"{path}: flight log truncated inside its header")
    name, items = rec.parse_metadata(data, body, body + length)
    if name != ch.METADATA_NAME:
        raise FlightLogError(not_ours)
    try:
        version = int(items["format_version"])
        run_info = decode(items["run_info"].encode("utf-8"))
    except (KeyError, ValueError) as exc:
        raise FlightLogError(f"{path}: corrupt rrtapf metadata record: {exc}") from exc
    if version > ch.FORMAT_VERSION:
        raise FlightLogError(
            f"{path}: flight log format version {version} is newer than this program reads "
            f"(up to {ch.FORMAT_VERSION}); upgrade rrtapf-flight"
        )
    if version < 1:
        raise FlightLogError(f"{path}: corrupt rrtapf metadata record: format_version {version}")
    return body + length, version, run_info


def _check_trailing_magic(path: Path, data: bytes, footer_end: int) -> bool:
    """True (truncated) if the file stops inside the trailing magic; error if it is wrong."""
    rest = data[footer_end:]
    if rest == rec.MAGIC:
        return False
    if len(rest) < len(rec.MAGIC) and rec.MAGIC.startswith(rest):
        return True
    raise FlightLogError(f"{path}: corrupt flight log: bad bytes after the Footer")
