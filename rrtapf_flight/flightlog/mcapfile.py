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
first; one that arrives later than that (never seen in a flight) is written at the newest time
already written and counted in :attr:`late_messages`.

**Durability.** The file buffer goes to the OS whenever the log time has advanced
``flush_period_ns`` since the last flush and after every record asked to flush (mission, plan,
events...), so ``kill -9`` loses at most the reorder window plus the flush period of log time.

Thread safety: every method may be called from any thread.
"""

from __future__ import annotations

import heapq
import os
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rrtapf_flight.errors import FlightLogError

DEFAULT_REORDER_WINDOW_NS = 100_000_000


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
        self._heap: list[tuple[int, int, Any, Any]] = []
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
            self._writer = fg.open_mcap(path, allow_overwrite=True, context=self.context,
                                        writer_options=options)
            self._writer.write_metadata(metadata_name, dict(metadata_items))
            self._writer.flush()
        except (OSError, RuntimeError) as exc:
            reason = getattr(exc, "strerror", None) or exc
            raise FlightLogError(f"{path}: cannot create flight log: {reason}") from exc
        self._channels: dict[str, Any] = {}
        for topic, name, schema in channels:
            self._channels[topic] = fg.Channel(
                topic, message_encoding="json", context=self.context,
                schema=fg.Schema(name=name, encoding="jsonschema", data=schema),
            )
        for topic, channel_class in (typed_channels or {}).items():
            self._channels[topic] = channel_class(topic, context=self.context)

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def topics(self) -> list[str]:
        return list(self._channels)

    def append(self, topic: str, t_ns: int | None, payload: Any, flush: bool = False) -> None:
        """Queue one message: JSON bytes for a JSON channel, a ``foxglove.messages`` object for
        a typed one. ``t_ns`` None means the newest log time seen so far."""
        with self._lock:
            if self._closed:
                raise FlightLogError(f"{self.path}: write after close")
            channel = self._channels.get(topic)
            if channel is None:
                raise FlightLogError(f"{self.path}: no channel {topic!r} in the flight log")
            time_ns = self._newest_ns if t_ns is None else int(t_ns)
            if time_ns < 0:
                raise FlightLogError(f"{self.path}: negative log time {time_ns}")
            self._arrivals += 1
            heapq.heappush(self._heap, (time_ns, self._arrivals, channel, payload))
            if time_ns > self._newest_ns:
                self._newest_ns = time_ns
            self._release_locked(self._newest_ns - self._window_ns)
            if flush or self._newest_ns - self._last_flush_ns >= self._flush_period_ns:
                self._flush_locked()

    def flush(self) -> None:
        """Hand everything older than the reorder window to the OS."""
        with self._lock:
            if not self._closed:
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
        heap = self._heap
        while heap and (up_to_ns is None or heap[0][0] <= up_to_ns):
            time_ns, _, channel, payload = heapq.heappop(heap)
            if time_ns < self.last_time_ns:
                self.late_messages += 1
                time_ns = self.last_time_ns
            self.last_time_ns = time_ns
            channel.log(payload, log_time=time_ns)

    def _flush_locked(self) -> None:
        self._last_flush_ns = self._newest_ns
        try:
            self._writer.flush()
        except (OSError, RuntimeError) as exc:  # foxglove-sdk's I/O errors are RuntimeError
            raise FlightLogError(f"{self.path}: cannot write flight log: {exc}") from exc
