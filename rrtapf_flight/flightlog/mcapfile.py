"""The flight log's MCAP file, written by ``foxglove-sdk``'s MCAP writer, in log-time order.

Why this writer (``python -m rrtapf_flight.bench.logwriter``, docs/flightlog.md): of our own
hand-written writer, the ``mcap`` package's ``Writer`` and ``foxglove-sdk``'s, the last one,
unchunked, appends a 10-UAV tick in the least time and loses the least to ``kill -9``; the same
channels also feed the live view's WebSocket server (:mod:`rrtapf_flight.flightlog.live`).

Opening writes magic, Header and the ``rrtapf`` Metadata record, and flushes them; each
channel's Schema and Channel records come before its first message. ``close()`` adds DataEnd
(with the data section's CRC), the summary (schemas, channels, statistics, metadata index), the
summary offsets and the Footer (with the summary CRC), then fsyncs.

**Log-time order.** Records arrive from several threads, each stamped with the time it is about
(a pose with its receive time, a tick's records with the tick's start), so they do not arrive in
time order. Messages wait in a heap for ``reorder_window_ns`` of log time and leave it oldest
first (sorted every 20 ms of log time: the records mostly arrive in order, so the sort is
cheap); one that arrives later than that (never seen in a flight) is written at the newest time
already written and counted in :attr:`late_messages`.

**Durability.** The file buffer goes to the OS whenever the log time has advanced
``flush_period_ns`` since the last flush and after every record asked to flush (mission, plan,
events...), so ``kill -9`` loses at most the reorder window plus the flush period of log time.

Thread safety: every method may be called from any thread.
"""

from __future__ import annotations

import bisect
import math
import os
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rrtapf_flight.errors import FlightLogError

DEFAULT_REORDER_WINDOW_NS = 100_000_000
RELEASE_PERIOD_NS = 20_000_000


def _foxglove() -> Any:
    import foxglove

    return foxglove


class McapFile:
    """:param channels: (topic, schema name, JSON-schema bytes) per JSON channel.
    :param typed_channels: topic -> a ``foxglove.channels`` class (a Foxglove well-known schema,
        written as protobuf) for each typed channel.
    :param flush_period_ns: flush whenever the log time is this far past the last flush.
    :param reorder_window_ns: how long a message waits (in log time) for earlier ones.
    """

    def __init__(
        self,
        path: Path,
        *,
        metadata_name: str,
        metadata_items: Mapping[str, str],
        channels: Sequence[tuple[str, str, bytes]],
        typed_channels: Mapping[str, Any] | None = None,
        flush_period_ns: int,
        reorder_window_ns: int = DEFAULT_REORDER_WINDOW_NS,
    ) -> None:
        fg = _foxglove()
        from foxglove.mcap import MCAPWriteOptions

        self.path = path
        self._flush_period_ns = int(flush_period_ns)
        self._window_ns = int(reorder_window_ns)
        self._lock = threading.Lock()
        self._closed = False
        self._pending: list[tuple[int, int, Any, Any]] = []
        self._last_release_ns = 0
        self._arrivals = 0
        self._newest_ns = 0
        self._last_flush_ns = 0
        self.last_time_ns = 0
        """The latest log time written to the file so far (0 before any message)."""
        self.late_messages = 0
        """Messages that arrived after the reorder window and were written at a later time."""
        self.context = fg.Context()
        """The foxglove-sdk context every channel logs to: the file, and a live server if one
        is started on it."""
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            options = MCAPWriteOptions(use_chunks=False, compression=None, profile="")
            self._writer = fg.open_mcap(
                path, allow_overwrite=True, context=self.context, writer_options=options
            )
            self._writer.write_metadata(metadata_name, dict(metadata_items))
            self._writer.flush()
        except (OSError, RuntimeError) as exc:
            reason = getattr(exc, "strerror", None) or exc
            raise FlightLogError(f"{path}: cannot create flight log: {reason}") from exc
        self._channels: dict[str, Any] = {}
        """topic -> its foxglove-sdk channel (kept: a channel closes when collected)."""
        self._log_fns: dict[str, Any] = {}
        """topic -> the channel's log(payload, log_time): a JSON channel's Rust-side ``base.log``
        called directly (its Python wrapper costs half the append)."""
        for topic, name, schema in channels:
            channel = fg.Channel(
                topic,
                message_encoding="json",
                context=self.context,
                schema=fg.Schema(name=name, encoding="jsonschema", data=schema),
            )
            self._channels[topic] = channel
            self._log_fns[topic] = channel.base.log
        for topic, channel_class in (typed_channels or {}).items():
            channel = channel_class(topic, context=self.context)
            self._channels[topic] = channel
            self._log_fns[topic] = channel.log

    @property
    def closed(self) -> bool:
        return self._closed

    def append(self, topic: str, t_ns: int | None, payload: Any, flush: bool = False) -> None:
        """Queue one message: JSON bytes for a JSON channel, a ``foxglove.messages`` object for
        a typed one. ``t_ns`` None means the newest log time seen so far."""
        with self._lock:
            if self._closed:
                raise FlightLogError(f"{self.path}: write after close")
            log_fn = self._log_fns.get(topic)
            if log_fn is None:
                raise FlightLogError(f"{self.path}: no channel {topic!r} in the flight log")
            time_ns = self._newest_ns if t_ns is None else int(t_ns)
            if time_ns < 0:
                raise FlightLogError(f"{self.path}: negative log time {time_ns}")
            self._arrivals += 1
            self._pending.append((time_ns, self._arrivals, log_fn, payload))
            if time_ns > self._newest_ns:
                self._newest_ns = time_ns
            if self._newest_ns - self._last_release_ns >= RELEASE_PERIOD_NS:
                self._last_release_ns = self._newest_ns
                self._release_locked(self._newest_ns - self._window_ns)
            if flush or self._newest_ns - self._last_flush_ns >= self._flush_period_ns:
                self._flush_locked()

    def flush(self) -> None:
        """Hand everything older than the reorder window to the OS."""
        with self._lock:
            if not self._closed:
                self._last_release_ns = self._newest_ns  # the next append need not sort again
                self._release_locked(self._newest_ns - self._window_ns)
                self._flush_locked()

    def close(self) -> None:
        """Write what waits, the summary and footer; fsync; close. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._release_locked(None)
                self._writer.close()
                fd = os.open(self.path, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
            except (OSError, RuntimeError) as exc:  # foxglove-sdk's I/O errors are RuntimeError
                raise FlightLogError(f"{self.path}: cannot finish flight log: {exc}") from exc

    def _release_locked(self, up_to_ns: int | None) -> None:
        """Write the waiting messages up to ``up_to_ns`` (all: None), oldest first."""
        pending = self._pending
        pending.sort()  # by time, then arrival (the arrival numbers are unique)
        count = (
            len(pending) if up_to_ns is None else bisect.bisect_right(pending, (up_to_ns, math.inf))
        )
        last = self.last_time_ns
        for time_ns, _, log_fn, payload in pending[:count]:
            if time_ns < last:
                self.late_messages += 1
                time_ns = last
            last = time_ns
            log_fn(payload, log_time=time_ns)
        del pending[:count]
        self.last_time_ns = last

    def _flush_locked(self) -> None:
        self._last_flush_ns = self._newest_ns
        try:
            self._writer.flush()
        except (OSError, RuntimeError) as exc:  # foxglove-sdk's I/O errors are RuntimeError
            raise FlightLogError(f"{self.path}: cannot write flight log: {exc}") from exc
