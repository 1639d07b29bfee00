"""Memory the flight process shares with its link workers: latest values, never queues.

Per UAV (index ``i`` in mission order), four fixed-size areas of float64:

- **telemetry** ``(N, board.ROW)``: the latest pose and status (the rows of a
  :class:`~rrtapf_flight.link.board.TelemetryBoard`), written by the worker's cflib callbacks,
  read by the 50 Hz loop;
- **poses** ``(N, RING, 8)`` with a count per UAV: the last ``RING`` poses, so that the flight
  process logs every pose without cflib in its interpreter (a reader that falls more than
  ``RING`` behind loses the oldest, and counts them);
- **link** ``(N, LINK_ROW)``: link state, link and sender counters, published by the worker;
- **setpoints** ``(N, SETPOINT_ROW)``: the latest full-state setpoint per UAV with its sequence
  number and release time, written by the loop, sent by the worker no earlier than its release
  (a mailbox: the newest replaces the older).

Every row has one writer process, and no reader ever blocks on it: rows are *seqlocked*. The
writer makes the row's version odd, writes, and makes it even again; a reader copies the row
between two reads of the version and keeps the copy only if both are the same even number
(else it reads again, and after ``READ_TRIES`` keeps the last good copy). The setpoint rows'
reader, a worker's pump, does not read again: a setpoint being written is not posted yet, and
the loop wakes the worker after its writes. A lock would let a
worker that the scheduler preempts while holding it stall the loop for a whole time slice: on a
two-CPU machine with six workers that made posting thirty setpoints take 5 ms. Stores and loads
are ordered by a memory fence (a lock acquired and released) on both sides. Within a process,
the writers of one area take a thread lock.

The areas live in one memory-mapped file (in ``/dev/shm`` where it exists) that the flight
process creates and removes at once: each worker maps it through the descriptor it inherits,
so no file is left behind however a process ends.
"""

from __future__ import annotations

import math
import mmap
import os
import tempfile
import threading
from typing import Any

import numpy as np

from rrtapf_flight.link import board
from rrtapf_flight.link.samples import LinkStats, PoseSample

RING = 128
"""Poses kept per UAV: 1.28 s at 100 Hz."""
POSE_FIELDS = 8
"""t_receive_s, timestamp_ms, x, y, z, vx, vy, vz."""
READ_TRIES = 200
"""Reads of a row that a writer is changing before the last good copy is used (each after
yielding the CPU)."""

# link row (column 0 of every area is the row's version)
STATE = 1
"""Bit flags: OPEN, CONNECTED (open, cflib connected, not lost), LOST."""
BLOCKED_SINCE_S = 2
"""When the sender's send in progress started (NaN: idle)."""
PACKETS, POSE_SAMPLES, STATUS_SAMPLES, LAST_PACKET_S, LATENCY_MS, QUALITY_PCT = 3, 4, 5, 6, 7, 8
LISTENER_ERRORS, LOSSES = 9, 10
SENT, INLINE, REPLACED, COMMANDS, FAILURES, LONGEST_SEND_S = 11, 12, 13, 14, 15, 16
LINK_ROW = 17
OPEN, CONNECTED, LOST = 1, 2, 4

SETPOINT_SEQ = 1
SETPOINT_ROW = 13
"""version, seq, x, y, z, vx, vy, vz, ax, ay, az, yaw_rad, release_s."""
TAKEN_RELEASE = 10
"""Index of ``release_s`` in the values :meth:`SharedArrays.take_setpoint` returns."""

SIZES = (1 + board.ROW, RING * POSE_FIELDS + 1, LINK_ROW, SETPOINT_ROW)
"""float64 values per UAV in each area, in file order (the ring's last value is its count)."""

HOLD_MAX_S = 1.0
"""A worker holds a setpoint for its release at most this far ahead (a later one is sent at
once): a release is within one period of its tick, and the slowest loop's period is 1 s."""


def hold_s(release_s: float, now_s: float) -> float:
    """How long a worker holds a setpoint released at ``release_s`` (seconds on
    ``time.monotonic``, the same clock in every process) at ``now_s``: until the release if it
    is ahead by at most :data:`HOLD_MAX_S`, else 0 (past, NaN or too far: at once)."""
    wait = release_s - now_s
    return wait if 0.0 < wait <= HOLD_MAX_S else 0.0


_FENCE = threading.Lock()


def fence() -> None:
    """A memory barrier from a lock's acquire and release (orders the stores, or loads,
    before it with those after it on x86's total store order; on weaker architectures an
    acquire-release pair is not formally a full fence, and the thousands of interpreted
    instructions round it are what keep a reordering unobserved)."""
    _FENCE.acquire()
    _FENCE.release()


class SeqRows:
    """Rows with a version in column 0: one writer process, readers that never wait."""

    def __init__(self, rows: np.ndarray) -> None:
        self.rows = rows
        self.data = rows[:, 1:]
        """The rows without their version: what writers and readers see."""
        self._write_lock = threading.Lock()
        self._good = self.data.copy()

    def write(self, index: int, items: Any) -> None:
        """``data[index][key] = value`` for each ``(key, value)`` in ``items``, as one change."""
        row = self.rows[index]
        with self._write_lock:
            row[0] += 1.0
            fence()
            data = self.data[index]
            for key, value in items:
                data[key] = value
            fence()
            row[0] += 1.0

    def read(self) -> np.ndarray:
        """A consistent copy of every row's data (shape ``(N, width)``)."""
        versions = self.rows[:, 0].copy()
        fence()
        data = self.data.copy()
        fence()
        changed = (self.rows[:, 0] != versions) | (versions % 2.0 == 1.0)
        for index in np.flatnonzero(changed):
            data[index] = self.read_row(int(index))
        self._good = data
        return data

    def read_row(self, index: int) -> np.ndarray:
        """A consistent copy of row ``index``'s data; while a write is in progress it yields
        the CPU and reads again (``READ_TRIES`` times, then the copy :meth:`read` last made:
        the initial row where this process never called it)."""
        for _ in range(READ_TRIES):
            copy = self.try_read_row(index)
            if copy is not None:
                return copy
            os.sched_yield()
        return self._good[index].copy()

    def try_read_row(self, index: int) -> np.ndarray | None:
        """A consistent copy of row ``index``'s data, or None at once if a write to it is in
        progress or was made during the copy. Never waits: a ``SCHED_FIFO`` reader that
        yields, or sleeps, keeps the CPU from the writer it preempted or its own next work."""
        row = self.rows[index]
        version = row[0]
        if version % 2.0 == 1.0:
            return None
        fence()
        copy = self.data[index].copy()
        fence()
        return copy if row[0] == version else None


def _nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


class SharedArrays:
    """The shared areas of ``count`` UAVs (see the module docstring): :meth:`create` in the
    flight process, :meth:`attach` in a worker."""

    def __init__(self, fd: int, count: int) -> None:
        self.fd, self.count = fd, count
        self._map = mmap.mmap(fd, 8 * count * sum(SIZES))
        flat = np.frombuffer(self._map, dtype=np.float64)
        areas, start = [], 0
        for size in SIZES:
            areas.append(flat[start : start + count * size].reshape(count, size))
            start += count * size
        self.telemetry = SeqRows(areas[0])
        self.poses = areas[1][:, :-1].reshape(count, RING, POSE_FIELDS)
        self.poses_written = areas[1][:, -1]
        self.link = SeqRows(areas[2])
        self.setpoints = SeqRows(areas[3])

    @classmethod
    def create(cls, count: int) -> SharedArrays:
        folder = "/dev/shm" if os.path.isdir("/dev/shm") else None
        fd, path = tempfile.mkstemp(prefix="rrtapf-links-", dir=folder)
        os.unlink(path)  # the descriptors (ours, the workers') keep it; nothing outlives them
        os.ftruncate(fd, 8 * count * sum(SIZES))
        arrays = cls(fd, count)
        board.empty_rows(count, out=arrays.telemetry.data)
        arrays.link.data[
            :, [c - 1 for c in (BLOCKED_SINCE_S, LAST_PACKET_S, LATENCY_MS, QUALITY_PCT)]
        ] = math.nan
        return arrays

    @classmethod
    def attach(cls, fd: int, count: int) -> SharedArrays:
        """The areas of a descriptor inherited from the process that created them."""
        return cls(fd, count)

    def close(self) -> None:
        """Unmap and close the descriptor. The arrays must not be used after."""
        try:
            self._map.close()
        except BufferError:
            pass  # a view is still referenced somewhere: the mapping goes with the process
        os.close(self.fd)

    def board(self, start: int = 0, stop: int | None = None) -> board.TelemetryBoard:
        """A board over the telemetry rows of UAVs ``start`` to ``stop`` (default: all)."""
        stop = self.count if stop is None else stop
        if (start, stop) == (0, self.count):
            return board.TelemetryBoard(self.count, rows=self.telemetry)
        return board.TelemetryBoard(stop - start, rows=SeqRows(self.telemetry.rows[start:stop]))

    # ---- the worker's side

    def pose_recorder(self, index: int):
        """A pose listener that appends each pose to UAV ``index``'s ring (one thread, cflib's
        receive thread of that link, calls it)."""
        ring, written = self.poses[index], self.poses_written

        def record(sample: PoseSample) -> None:
            n = int(written[index])
            ring[n % RING] = (
                sample.t_receive_s,
                sample.timestamp_ms,
                *sample.position_m,
                *sample.velocity_mps,
            )
            fence()
            written[index] = n + 1

        return record

    def take_setpoint(self, index: int, after_seq: int) -> tuple[int, np.ndarray] | None:
        """UAV ``index``'s setpoint if its sequence number is above ``after_seq``: (seq,
        [x, y, z, vx, vy, vz, ax, ay, az, yaw_rad, release_s]). None also while the loop is
        writing a newer one: it is not posted yet, and the loop wakes the worker after it."""
        row = self.setpoints.try_read_row(index)
        if row is None:
            return None
        seq = int(row[0])
        return (seq, row[1:]) if seq > after_seq else None

    def publish(self, index: int, values: dict[int, float]) -> None:
        self.link.write(index, [(column - 1, value) for column, value in values.items()])

    # ---- the flight process's side

    def put_setpoint(
        self,
        index: int,
        seq: int,
        position_m: Any,
        velocity_mps: Any,
        acceleration_mps2: Any,
        yaw_rad: float,
        release_s: float = math.nan,
    ) -> None:
        """UAV ``index``'s newest setpoint, to be sent at ``release_s`` (NaN: at once)."""
        self.setpoints.write(
            index,
            (
                (slice(1, 4), position_m),
                (slice(4, 7), velocity_mps),
                (slice(7, 10), acceleration_mps2),
                (10, yaw_rad),
                (11, release_s),
                (0, seq),
            ),
        )

    def poses_since(self, index: int, seen: int) -> tuple[int, np.ndarray, int]:
        """(poses written so far, the records after the first ``seen``, how many records were
        overwritten before they could be read)."""
        written = int(self.poses_written[index])
        fence()
        first = max(seen, written - RING)
        records = self.poses[index, np.arange(first, written) % RING].copy()
        fence()
        safe_from = int(self.poses_written[index]) - RING  # slots below may have been rewritten
        drop = max(0, safe_from - first)
        return written, records[drop:], (first - seen) + drop

    def link_value(self, index: int, column: int) -> float:
        """One value of a link row (an aligned 8-byte load: never torn)."""
        return float(self.link.data[index, column - 1])

    def link_row(self, index: int) -> np.ndarray:
        """A consistent copy of a link row, indexed by the column constants above."""
        return np.concatenate(([0.0], self.link.read_row(index)))

    def stats(self, index: int, now_s: float) -> LinkStats:
        row = self.link_row(index)
        last = float(row[LAST_PACKET_S])
        return LinkStats(
            packets_received=int(row[PACKETS]),
            pose_samples=int(row[POSE_SAMPLES]),
            status_samples=int(row[STATUS_SAMPLES]),
            last_packet_age_s=None if math.isnan(last) else max(0.0, now_s - last),
            latency_p95_ms=_nan_to_none(row[LATENCY_MS]),
            link_quality_pct=_nan_to_none(row[QUALITY_PCT]),
            listener_errors=int(row[LISTENER_ERRORS]),
            losses=int(row[LOSSES]),
        )


def pose_from_record(record: np.ndarray) -> PoseSample:
    r = record.tolist()
    return PoseSample(r[0], int(r[1]), (r[2], r[3], r[4]), (r[5], r[6], r[7]))
