"""``rrtapf replay LOG --export csv DIR``: one CSV file per channel, for pandas and MATLAB.

Each file (``pose.csv`` for ``/rrtapf/pose``, ...) has a header row and one row per message:
``log_time_ns``, ``t_s`` (seconds since the report's time origin, the start of navigation), then
the message's fields flattened to scalar columns:

- an array of a per-tick message that has one value per UAV gets one column per UAV,
  ``x_m.cf1``, ``x_m.cf2`` (the ``uav_ids`` column itself is dropped);
- any other array gets one column per element, ``local_goal_m.0``; an object, one per key;
  an array of per-UAV objects (the outcome's ``uavs``), ``uavs.cf1.landed``;
- booleans are written 1 / 0, null as an empty cell, floats with Python's shortest round-trip
  form (``nan``, ``inf`` for the non-finite ones), so the numbers are the log's own.

Two channels are shaped differently: ``plan.csv`` has one row per path point (``uav_id``,
``path`` = raw or smooth, ``index``, ``x_m``, ``y_m`` and the plan's scalar fields) and
``mission.csv`` two columns, ``field`` and ``value`` (``apf.k_att``, ``uavs.0.start_m.2``, ...).
Channels without messages get no file.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any

from rrtapf_flight.errors import UsageError
from rrtapf_flight.flightlog import FlightLog
from rrtapf_flight.flightlog import channels as ch


def cell(value: Any) -> str:
    """One CSV cell: see the module docstring."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def flatten(value: Any, prefix: str, out: dict[str, Any], uav_ids: list[str] | None) -> None:
    """Flatten one field value into ``out`` as scalar columns named from ``prefix``."""
    if isinstance(value, dict):
        for key, item in value.items():
            flatten(item, f"{prefix}.{key}", out, None)
    elif isinstance(value, list | tuple):
        if value and all(isinstance(v, dict) and "uav_id" in v for v in value):
            for item in value:
                rest = {k: v for k, v in item.items() if k != "uav_id"}
                flatten(rest, f"{prefix}.{item['uav_id']}", out, None)
        elif uav_ids is not None and len(value) == len(uav_ids):
            for uav, item in zip(uav_ids, value, strict=True):
                flatten(item, f"{prefix}.{uav}", out, None)
        else:
            for k, item in enumerate(value):
                flatten(item, f"{prefix}.{k}", out, None)
    else:
        out[prefix] = value


def message_row(message: dict[str, Any], origin_ns: int) -> dict[str, Any]:
    """One CSV row (column -> value) of a message."""
    t_ns = message[ch.TIME_KEY]
    row: dict[str, Any] = {ch.TIME_KEY: t_ns, "t_s": (t_ns - origin_ns) / 1e9}
    uav_ids = message.get("uav_ids")
    for key, value in message.items():
        if key in (ch.TIME_KEY, "uav_ids"):
            continue
        flatten(value, key, row, list(uav_ids) if isinstance(uav_ids, list) else None)
    return row


def plan_rows(message: dict[str, Any], origin_ns: int) -> list[dict[str, Any]]:
    """``plan.csv`` rows: one per point of the raw and of the smoothed path."""
    scalars = {
        k: v
        for k, v in message.items()
        if k not in (ch.TIME_KEY, "uav_id") and not isinstance(v, list)
    }
    rows = []
    for path in ("raw", "smooth"):
        xs, ys = message.get(f"{path}_x_m") or [], message.get(f"{path}_y_m") or []
        for k, (x, y) in enumerate(zip(xs, ys, strict=True)):
            rows.append(
                {
                    ch.TIME_KEY: message[ch.TIME_KEY],
                    "t_s": (message[ch.TIME_KEY] - origin_ns) / 1e9,
                    "uav_id": message["uav_id"],
                    "path": path,
                    "index": k,
                    "x_m": x,
                    "y_m": y,
                    **scalars,
                }
            )
    return rows


def mission_rows(message: dict[str, Any]) -> list[dict[str, Any]]:
    """``mission.csv`` rows: one (field, value) per scalar of the mission, and the seed."""
    flat: dict[str, Any] = {}
    flatten(message.get("mission") or {}, "mission", flat, None)
    rows = [{"field": key.removeprefix("mission."), "value": value} for key, value in flat.items()]
    rows.append({"field": "seed", "value": message.get("seed")})
    return rows


def _write(path: Path, rows: list[dict[str, Any]]) -> None:
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(list(columns))
        for row in rows:
            writer.writerow([cell(row.get(c)) for c in columns])


def export_csv(log: FlightLog, directory: str | os.PathLike[str], origin_ns: int = 0) -> list[str]:
    """Write one CSV per non-empty channel of ``log`` into ``directory`` (created); returns the
    paths written. :class:`UsageError` if the directory cannot be written."""
    out_dir = Path(directory)
    written = []
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        for topic in log.channels():
            messages = log.messages(topic)
            if not messages:
                continue
            if topic == ch.PLAN:
                rows = [r for m in messages for r in plan_rows(m, origin_ns)]
            elif topic == ch.MISSION:
                rows = mission_rows(messages[0])
            else:
                rows = [message_row(m, origin_ns) for m in messages]
            path = out_dir / f"{topic.rsplit('/', 1)[-1]}.csv"
            _write(path, rows)
            written.append(str(path))
    except OSError as exc:
        raise UsageError(f"--export: cannot write {out_dir}: {exc.strerror or exc}") from exc
    return written
