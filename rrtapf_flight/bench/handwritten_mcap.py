"""The hand-written MCAP writer the flight log used up to format 2, kept as the baseline of
``python -m rrtapf_flight.bench.logwriter`` (which measured foxglove-sdk's writer against it and
the ``mcap`` package's; docs/flightlog.md). Not used by the flight log any more.

Opening writes magic, Header, one Metadata record and every Schema and Channel, and flushes
them. Messages follow, unchunked and uncompressed. ``close()`` adds DataEnd (with the CRC of the
data section), the summary (schemas, channels, statistics, metadata index), the summary
offsets, the Footer (with the summary CRC) and the closing magic.

Thread safety: ``append_message`` and ``flush`` may be called from any thread.
"""

from __future__ import annotations

import os
import threading
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path

from rrtapf_flight.errors import FlightLogError
from rrtapf_flight.flightlog import records as rec


class JsonMcapFile:
    """:param channels: (topic, schema name, JSON-schema bytes) per channel; ids are 1, 2, ...
    :param flush_period_ns: flush whenever a message's log time is this far past the last flush.
    """

    def __init__(
        self,
        path: Path,
        *,
        library: str,
        metadata_name: str,
        metadata_items: Mapping[str, str],
        channels: Sequence[tuple[str, str, bytes]],
        flush_period_ns: int,
        buffer_bytes: int,
    ) -> None:
        self.path = path
        self._flush_period_ns = int(flush_period_ns)
        self._lock = threading.Lock()
        self._closed = False
        self._pos = 0
        self._crc = 0
        self._last_flush_ns = 0
        self.last_time_ns = 0
        """The latest log time appended so far (0 before any message)."""
        self._start_ns: int | None = None
        self.ids = {topic: i for i, (topic, _, _) in enumerate(channels, start=1)}
        self._seq = dict.fromkeys(self.ids.values(), 0)
        self._metadata_name = metadata_name
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(path, "wb", buffering=buffer_bytes)  # noqa: SIM115
        except OSError as exc:
            raise FlightLogError(f"{path}: cannot create flight log: {exc.strerror}") from exc
        self._append(rec.MAGIC + rec.header("", library))
        self._metadata_offset = self._pos
        meta = rec.metadata(metadata_name, metadata_items)
        self._metadata_length = len(meta)
        self._append(meta)
        self._schema_records = b"".join(
            rec.schema(i, name, "jsonschema", schema)
            for i, (_, name, schema) in enumerate(channels, start=1)
        )
        self._channel_records = b"".join(
            rec.channel(i, i, topic, "json", {})
            for i, (topic, _, _) in enumerate(channels, start=1)
        )
        self._append(self._schema_records + self._channel_records)
        self.flush()

    @property
    def closed(self) -> bool:
        return self._closed

    def append_message(self, channel_id: int, t_ns: int | None, data: bytes, flush: bool) -> None:
        """Append one Message record; ``t_ns`` None means :attr:`last_time_ns`."""
        with self._lock:
            if self._closed:
                raise FlightLogError(f"{self.path}: write after close")
            time_ns = self.last_time_ns if t_ns is None else int(t_ns)
            if time_ns < 0:
                raise FlightLogError(f"{self.path}: negative log time {time_ns}")
            seq = self._seq[channel_id]
            self._seq[channel_id] = seq + 1
            self._append(rec.message(channel_id, seq & 0xFFFFFFFF, time_ns, data))
            if self._start_ns is None or time_ns < self._start_ns:
                self._start_ns = time_ns
            if time_ns > self.last_time_ns:
                self.last_time_ns = time_ns
            if flush or time_ns - self._last_flush_ns >= self._flush_period_ns:
                self._last_flush_ns = time_ns
                self._flush_locked()

    def flush(self) -> None:
        with self._lock:
            if not self._closed:
                self._flush_locked()

    def close(self) -> None:
        """Write the summary and footer, fsync, close. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._write_summary()
                self._file.flush()
                os.fsync(self._file.fileno())
            except OSError as exc:
                raise FlightLogError(f"{self.path}: cannot finish flight log: {exc}") from exc
            finally:
                try:
                    self._file.close()
                except OSError:
                    pass  # the error that matters was raised above

    def _append(self, data: bytes) -> None:
        try:
            self._file.write(data)
        except (OSError, ValueError) as exc:
            raise FlightLogError(f"{self.path}: cannot write flight log: {exc}") from exc
        self._pos += len(data)
        self._crc = zlib.crc32(data, self._crc)

    def _flush_locked(self) -> None:
        try:
            self._file.flush()
        except (OSError, ValueError) as exc:
            raise FlightLogError(f"{self.path}: cannot write flight log: {exc}") from exc

    def _write_summary(self) -> None:
        self._append(rec.data_end(self._crc))
        summary_start = self._pos
        counts = {cid: n for cid, n in self._seq.items() if n}
        statistics = rec.statistics(
            message_count=sum(counts.values()),
            schema_count=len(self.ids),
            channel_count=len(self.ids),
            metadata_count=1,
            message_start_time_ns=self._start_ns or 0,
            message_end_time_ns=self.last_time_ns,
            channel_message_counts=counts,
        )
        meta_index = rec.metadata_index(
            self._metadata_offset, self._metadata_length, self._metadata_name
        )
        groups = [
            (rec.OP_SCHEMA, self._schema_records),
            (rec.OP_CHANNEL, self._channel_records),
            (rec.OP_STATISTICS, statistics),
            (rec.OP_METADATA_INDEX, meta_index),
        ]
        offsets = []
        start = summary_start
        for opcode, group in groups:
            offsets.append(rec.summary_offset(opcode, start, len(group)))
            start += len(group)
        summary = b"".join(g for _, g in groups) + b"".join(offsets)
        footer_head = rec.footer_fields(summary_start, start)
        summary_crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._append(summary + footer_head + summary_crc.to_bytes(4, "little") + rec.MAGIC)
