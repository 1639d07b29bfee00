"""The flight process's side of the link workers: processes, one post office, pose drain.

:class:`LinkWorkerPool` spawns ``workers`` processes (:mod:`rrtapf_flight.link.worker`) and
gives each a contiguous group of the UAVs; it hands out one :class:`WorkerLink` (the
:class:`~rrtapf_flight.link.protocol.Link` seam, every call answered by the worker's
``CrazyflieLink``) and one :class:`WorkerSender` (the
:class:`~rrtapf_flight.link.sender.LinkSender` interface) per UAV. The 50 Hz loop touches only
shared memory: it reads the telemetry rows, writes setpoints (with their release times) into the
mailbox and wakes the worker with a byte on its wake pipe. One thread here (the post office)
reads every worker's pipe (answers, status samples, link lost / restored, failed sends) and,
every ``DRAIN_PERIOD_S``, hands the poses the workers recorded to the links' pose listeners
(the flight log's). A second thread per worker writes to its pipe, so nothing the loop calls
can block on a full pipe.

A worker that dies (killed, crashed) takes its links with it: each is declared lost
("link worker exited"), which the runner's link-loss reaction handles like any lost link.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import queue
import subprocess
import threading
import time
from collections.abc import Sequence
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from multiprocessing.connection import wait as wait_for_pipes
from typing import Any

from rrtapf_flight.child import start_child
from rrtapf_flight.errors import LinkError
from rrtapf_flight.link import board as bd
from rrtapf_flight.link import realtime
from rrtapf_flight.link import shared as sh
from rrtapf_flight.link.budget import dongle
from rrtapf_flight.link.listeners import Listeners
from rrtapf_flight.link.protocol import (
    LostListener,
    PoseListener,
    RestoredListener,
    StatusListener,
)
from rrtapf_flight.link.samples import EstimatorReset, LinkStats, PoseSample, StatusSample
from rrtapf_flight.link.sender import SenderStats, SendFailure

DRAIN_PERIOD_S = 0.05
"""Recorded poses reach the pose listeners at most this late."""
CALL_MARGIN_S = 5.0
"""A call waits for its answer this much longer than its own timeout."""
SHUTDOWN_S = 8.0
LINKS_PER_WORKER = 5
"""The default share of links per worker process."""


def default_workers(count: int) -> int:
    """Worker processes for ``count`` links by default: one per ``LINKS_PER_WORKER``."""
    return max(1, -(-count // LINKS_PER_WORKER))


class _WorkerHandle:
    """One worker process, its connection, its wake pipe and what is to be written to it."""

    def __init__(
        self,
        arrays: sh.SharedArrays,
        assignments: list[tuple[int, str, str]],
        options: dict[str, Any],
        pump_priority: int,
    ) -> None:
        self.indices = [index for index, _, _ in assignments]
        wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_w, False)
        config = {
            "fd": arrays.fd,
            "count": arrays.count,
            "wake_fd": wake_r,
            "uavs": assignments,
            "options": options,
            "pump_priority": pump_priority,
        }
        try:
            self.process, self.conn = start_child(
                "rrtapf_flight.link.worker",
                [json.dumps(config)],
                pass_fds=[wake_r, arrays.fd],
                new_session=True,
            )
        finally:
            os.close(wake_r)
        self.outbox: queue.SimpleQueue = queue.SimpleQueue()
        self.alive = True
        self.pending = False
        """Setpoints were written since the last wake-up."""
        self.writer = threading.Thread(
            target=self._write, daemon=True, name=f"rrtapf-worker-writer-{self.indices[0]}"
        )
        self.writer.start()

    def wake(self) -> None:
        """Tell the worker that setpoints are waiting (never blocks: a full pipe already
        holds a wake-up)."""
        self.pending = False
        try:
            os.write(self._wake_w, b"\0")
        except (BlockingIOError, OSError):
            pass

    def post(self, message: tuple) -> None:
        self.outbox.put(message)

    def _write(self) -> None:
        while True:
            message = self.outbox.get()
            if message is None:
                return
            try:
                self.conn.send(message)
            except (OSError, ValueError):
                return  # the worker is gone; the post office reports it

    def close(self) -> None:
        self.alive = False
        self.outbox.put(None)
        self.conn.close()
        try:
            os.close(self._wake_w)
        except OSError:
            pass


def worker_groups(uris: Sequence[str], workers: int) -> list[list[int]]:
    """UAV indices per worker: at most ``workers`` groups of similar size, and every UAV of
    one Crazyradio (``radio://N/...``) in the same group (one process opens one dongle)."""
    units: dict[str, list[int]] = {}
    for index, uri in enumerate(uris):
        units.setdefault(dongle(uri) or f"uav{index}", []).append(index)
    groups: list[list[int]] = [[] for _ in range(max(1, min(workers, len(units))))]
    for members in sorted(units.values(), key=lambda m: (-len(m), m[0])):
        min(groups, key=len).extend(members)
    return [sorted(group) for group in groups if group]


class LinkWorkerPool:
    """Worker processes owning the cflib links of ``uavs`` (``(uav_id, uri)``, mission order)."""

    def __init__(
        self,
        uavs: Sequence[tuple[str, str]],
        workers: int,
        *,
        silence_timeout_s: float = 1.0,
        toc_cache_dir: str | None = None,
        open_timeout_s: float = 10.0,
        pump_priority: int = realtime.DEFAULT_PRIORITY,
    ) -> None:
        """``pump_priority``: the ``SCHED_FIFO`` priority each worker asks for the thread that
        releases its setpoints (0: normal scheduling; :mod:`rrtapf_flight.link.realtime`)."""
        pairs = list(uavs)
        if not pairs:
            raise LinkError("a link worker pool needs at least one UAV")
        self.arrays = sh.SharedArrays.create(len(pairs))
        self._requests = itertools.count(1)
        self._futures: dict[int, tuple[_WorkerHandle, Future]] = {}
        self._futures_lock = threading.Lock()
        self._closed = False
        options = {
            "open_timeout_s": open_timeout_s,
            "silence_timeout_s": silence_timeout_s,
            "toc_cache_dir": toc_cache_dir,
        }
        self._handles: list[_WorkerHandle] = []
        self.links: list[WorkerLink] = [None] * len(pairs)  # type: ignore[list-item]
        self.senders: list[WorkerSender] = [None] * len(pairs)  # type: ignore[list-item]
        for group in worker_groups([uri for _, uri in pairs], workers):
            handle = _WorkerHandle(
                self.arrays, [(i, *pairs[i]) for i in group], options, pump_priority
            )
            self._handles.append(handle)
            for i in group:
                self.links[i] = WorkerLink(self, handle, i, *pairs[i])
                self.senders[i] = WorkerSender(self, handle, i, pairs[i][0])
        self._office = threading.Thread(
            target=self._post_office, daemon=True, name="rrtapf-post-office"
        )
        self._office.start()

    @property
    def workers(self) -> int:
        return len(self._handles)

    def board(self, start: int = 0, stop: int | None = None) -> bd.TelemetryBoard:
        """The telemetry rows the workers write (no listener needed): links ``start`` to
        ``stop`` (default: all)."""
        return self.arrays.board(start, stop)

    def pids(self) -> list[int]:
        return [h.process.pid for h in self._handles]

    def pump_scheduling(self, wait_s: float = 5.0) -> list[tuple[list[str], realtime.Scheduling]]:
        """Per worker: the ids of its links, and how its setpoint pump is scheduled (a worker
        that does not say: normal scheduling, with the reason; its links answer for
        themselves in preflight)."""
        answers = []
        for handle in self._handles:
            first = handle.indices[0]
            who = self.links[first]._who()
            try:
                scheduling = self.call(handle, first, "pump_scheduling", (), {}, wait_s, who)
            except LinkError as err:
                scheduling = realtime.Scheduling(False, 0, f"unknown scheduling ({err})")
            if scheduling is None:
                scheduling = realtime.Scheduling(
                    False, 0, "unknown scheduling (its pump did not start)"
                )
            answers.append(([self.links[i].uav_id for i in handle.indices], scheduling))
        return answers

    # ---- calls

    def call(
        self,
        handle: _WorkerHandle,
        index: int,
        name: str,
        args: tuple,
        kwargs: dict[str, Any],
        wait_s: float,
        who: str,
    ) -> Any:
        if not handle.alive:
            raise LinkError(f"{who}: link worker exited")
        request = next(self._requests)
        future: Future = Future()
        with self._futures_lock:
            self._futures[request] = (handle, future)
        handle.post(("call", request, index, name, args, kwargs))
        try:
            ok, value = future.result(timeout=wait_s)
        except FutureTimeout:
            raise LinkError(
                f"{who}: link worker did not answer {name} within {wait_s:g} s"
            ) from None
        finally:
            with self._futures_lock:
                self._futures.pop(request, None)
        if not ok:
            kind, message, ours = value
            raise LinkError(message if ours else f"{who}: {name}: {kind}: {message}")
        return value

    # ---- the post office

    def _post_office(self) -> None:
        seen = [0] * len(self.links)
        next_drain = time.monotonic()
        while not self._closed:
            live = {h.conn: h for h in self._handles if h.alive}
            if not live:
                self._drain_poses(seen)
                return
            timeout = max(0.0, next_drain - time.monotonic())
            for conn in wait_for_pipes(list(live), timeout):
                handle = live[conn]
                try:
                    while conn.poll():
                        self._deliver(conn.recv())
                except (EOFError, OSError):
                    self._worker_died(handle)
            if time.monotonic() >= next_drain:
                self._drain_poses(seen)
                next_drain = time.monotonic() + DRAIN_PERIOD_S

    def _deliver(self, message: tuple) -> None:
        kind = message[0]
        if kind == "reply":
            _, request, ok, value = message
            with self._futures_lock:
                _, future = self._futures.get(request, (None, None))
            if future is not None and not future.done():
                future.set_result((ok, value))
        elif kind == "status":
            self.links[message[1]]._on_status(message[2])
        elif kind == "lost":
            self.links[message[1]]._on_lost(message[2])
        elif kind == "restored":
            self.links[message[1]]._on_restored()
        elif kind == "failure":
            self.senders[message[1]]._on_failure(message[2])

    def _drain_poses(self, seen: list[int]) -> None:
        for link in self.links:
            if link._pose_listeners.empty:
                seen[link.index] = int(self.arrays.poses_written[link.index])
                continue
            written, records, overwritten = self.arrays.poses_since(link.index, seen[link.index])
            seen[link.index] = written
            link.poses_missed += overwritten
            for record in records:
                link._pose_listeners(sh.pose_from_record(record))
            if len(records):
                time.sleep(0)  # the GIL to the loop between links, if it is waiting

    def _worker_died(self, handle: _WorkerHandle) -> None:
        if not handle.alive:
            return
        handle.alive = False
        try:
            code = handle.process.wait(0.5)
        except subprocess.TimeoutExpired:
            code = None
        reason = f"link worker exited (exit code {code})"
        for index in handle.indices:
            self.links[index]._on_lost(reason, final=True)
        with self._futures_lock:
            for owner, future in self._futures.values():
                if owner is handle and not future.done():
                    future.set_result((False, ("LinkError", reason, False)))

    # ---- the end

    def close(self) -> None:
        """Ask every worker to drain its senders and close its links, then end it (bounded;
        a worker that does not end is killed)."""
        if self._closed:
            return
        for handle in self._handles:
            if handle.alive:
                handle.post(("shutdown", 1.0))
        deadline = time.monotonic() + SHUTDOWN_S
        for handle in self._handles:
            try:
                handle.process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                handle.process.kill()
                handle.process.wait(2.0)
        self._closed = True
        for handle in self._handles:
            handle.close()
        self._office.join(1.0)
        self.arrays.close()

    def __enter__(self) -> LinkWorkerPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class WorkerLink:
    """A :class:`~rrtapf_flight.link.protocol.Link` whose ``CrazyflieLink`` lives in a worker.

    Telemetry (latest pose, status, link state, counters) is read locally from shared memory
    or from what the worker sent; every other call is answered by the worker's link, so the
    errors are its errors (a ``LinkError`` naming the UAV)."""

    def __init__(
        self, pool: LinkWorkerPool, handle: _WorkerHandle, index: int, uav_id: str, uri: str
    ) -> None:
        self._pool, self._handle, self.index = pool, handle, index
        self.uav_id, self.uri = uav_id, uri
        self.link_lost = threading.Event()
        self.link_lost_reason: str | None = None
        self._open = False
        self._dead = False
        self._status: StatusSample | None = None
        self._pose_listeners = Listeners(f"UAV {uav_id}: pose")
        self._status_listeners = Listeners(f"UAV {uav_id}: status")
        self._lost_listeners = Listeners(f"UAV {uav_id}: link lost")
        self._restored_listeners = Listeners(f"UAV {uav_id}: link restored")
        self.poses_missed = 0
        """Poses overwritten in the ring before the post office drained them."""

    def __repr__(self) -> str:
        return f"WorkerLink({self.uav_id!r}, {self.uri!r})"

    def _who(self) -> str:
        return f"UAV {self.uav_id} ({self.uri})"

    def _call(self, name: str, *args: Any, wait_s: float = 0.0, **kwargs: Any) -> Any:
        return self._pool.call(
            self._handle, self.index, name, args, kwargs, wait_s + CALL_MARGIN_S, self._who()
        )

    # ---- state

    @property
    def is_open(self) -> bool:
        return self._open

    @property
    def is_connected(self) -> bool:
        if not self._open or self._dead or self.link_lost.is_set():
            return False
        return bool(int(self._pool.arrays.link_value(self.index, sh.STATE)) & sh.CONNECTED)

    def now(self) -> float:
        return time.monotonic()

    def open(self, timeout_s: float | None = None) -> None:
        self._call("open", timeout_s, wait_s=timeout_s or 10.0)
        self.link_lost.clear()
        self.link_lost_reason = None
        self._open = True

    def close(self) -> None:
        if not self._open:
            return
        self._open = False
        if self._dead:
            return
        try:
            self._call("close", 1.0, wait_s=2.0)
        except LinkError:
            pass  # the worker is gone or stuck: its shutdown (or kill) closes the link

    # ---- telemetry

    def start_telemetry(
        self,
        pose_period_ms: int = 10,
        status_period_ms: int = 100,
        timeout_s: float = 2.0,
    ) -> None:
        self._call(
            "start_telemetry", pose_period_ms, status_period_ms, timeout_s, wait_s=2 * timeout_s
        )

    def add_pose_listener(self, listener: PoseListener) -> None:
        """``listener(sample)`` for every pose, on the post office's thread, within about
        ``DRAIN_PERIOD_S`` of its arrival."""
        self._pose_listeners.add(listener)

    def remove_pose_listener(self, listener: PoseListener) -> None:
        self._pose_listeners.remove(listener)

    def add_status_listener(self, listener: StatusListener) -> None:
        self._status_listeners.add(listener)

    def remove_status_listener(self, listener: StatusListener) -> None:
        self._status_listeners.remove(listener)

    def add_link_lost_listener(self, listener: LostListener) -> None:
        self._lost_listeners.add(listener)
        if self.link_lost.is_set():
            listener(self.uav_id, self.link_lost_reason or "link lost")

    def add_link_restored_listener(self, listener: RestoredListener) -> None:
        self._restored_listeners.add(listener)

    def latest_pose(self) -> PoseSample | None:
        row = self._pool.arrays.telemetry.read_row(self.index)
        if math.isnan(row[bd.RECEIVE_S]):
            return None
        r = row.tolist()
        return PoseSample(
            r[bd.RECEIVE_S], int(r[bd.TIMESTAMP_MS]), (r[0], r[1], r[2]), (r[3], r[4], r[5])
        )

    def latest_status(self) -> StatusSample | None:
        return self._status

    def wait_for_pose(self, timeout_s: float, after_s: float | None = None) -> PoseSample:
        return self._call("wait_for_pose", timeout_s, after_s, wait_s=timeout_s)

    def wait_for_status(self, timeout_s: float, after_s: float | None = None) -> StatusSample:
        return self._call("wait_for_status", timeout_s, after_s, wait_s=timeout_s)

    def stats(self) -> LinkStats:
        return self._pool.arrays.stats(self.index, time.monotonic())

    # ---- calls answered by the worker's link

    def reset_estimator(
        self,
        timeout_s: float = 10.0,
        *,
        period_ms: int = 100,
        window: int = 10,
        threshold: float = 0.001,
    ) -> EstimatorReset:
        return self._call(
            "reset_estimator",
            timeout_s,
            period_ms=period_ms,
            window=window,
            threshold=threshold,
            wait_s=timeout_s + 4.0,
        )

    def set_param(self, name: str, value: float | int, timeout_s: float = 2.0) -> None:
        self._call("set_param", name, value, timeout_s, wait_s=timeout_s)

    def get_param(self, name: str) -> str:
        return self._call("get_param", name)

    def arm(self, timeout_s: float = 1.0) -> tuple[bool, bool]:
        return self._call("arm", timeout_s, wait_s=timeout_s)

    def takeoff(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None:
        self._call("takeoff", height_m, duration_s, yaw_rad)

    def land(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None:
        self._call("land", height_m, duration_s, yaw_rad)

    def go_to(
        self,
        x_m: float,
        y_m: float,
        z_m: float,
        yaw_rad: float,
        duration_s: float,
        *,
        relative: bool = False,
        linear: bool = False,
    ) -> None:
        self._call("go_to", x_m, y_m, z_m, yaw_rad, duration_s, relative=relative, linear=linear)

    def send_position_setpoint(self, x_m: float, y_m: float, z_m: float, yaw_deg: float) -> None:
        self._call("send_position_setpoint", x_m, y_m, z_m, yaw_deg)

    def send_full_state_setpoint(
        self,
        position_m: tuple[float, float, float],
        velocity_mps: tuple[float, float, float],
        acceleration_mps2: tuple[float, float, float],
        yaw_rad: float,
    ) -> None:
        self._call("send_full_state_setpoint", position_m, velocity_mps, acceleration_mps2, yaw_rad)

    def notify_setpoint_stop(self, remain_valid_ms: int = 0) -> None:
        self._call("notify_setpoint_stop", remain_valid_ms)

    def stop_motors(self) -> None:
        self._call("stop_motors")

    def emergency_stop(self) -> None:
        self._call("emergency_stop")

    def emergency_keepalive(self) -> None:
        self._call("emergency_keepalive")

    # ---- what the post office delivers

    def _on_status(self, sample: StatusSample) -> None:
        self._status = sample
        self._status_listeners(sample)

    def _on_lost(self, reason: str, final: bool = False) -> None:
        if final:
            self._dead = True
        if self.link_lost.is_set():
            return
        self.link_lost_reason = reason
        self.link_lost.set()
        self._lost_listeners(self.uav_id, reason)

    def _on_restored(self) -> None:
        if self._dead or not self.link_lost.is_set():
            return
        self.link_lost_reason = None
        self.link_lost.clear()
        self._restored_listeners(self.uav_id)


class WorkerSender:
    """The :class:`~rrtapf_flight.link.sender.LinkSender` interface for a worker's UAV: a
    setpoint goes into the shared mailbox (the worker sends it at its release), a command through
    the pipe, stamped with the last setpoint before it so that the worker keeps their order."""

    def __init__(self, pool: LinkWorkerPool, handle: _WorkerHandle, index: int, name: str) -> None:
        self._pool, self._handle, self.index, self.name = pool, handle, index, name
        self._seq = 0
        self._posted = 0
        self._failures: list[SendFailure] = []
        self._lock = threading.Lock()

    def post_setpoint(self, setpoint: Any, release_s: float = math.nan) -> None:
        """Into the shared mailbox, for the worker to send at ``release_s`` on
        ``time.monotonic`` (NaN: as soon as it wakes). Not sent before the next
        :meth:`flush` wakes the worker (or its ``PUMP_POLL_S`` poll comes): the worker reads a
        row being written as nothing new, since the wake-up follows the write."""
        self._seq += 1
        self._posted += 1
        self._pool.arrays.put_setpoint(
            self.index,
            self._seq,
            setpoint.position_m,
            setpoint.velocity_mps,
            setpoint.acceleration_mps2,
            setpoint.yaw_rad,
            release_s,
        )
        self._handle.pending = True

    def flush(self) -> None:
        """Wake the worker if setpoints are waiting (once per worker and tick: the loop posts
        every UAV's setpoint, then flushes)."""
        if self._handle.pending:
            self._handle.wake()

    def leaves_at(self, release_s: float) -> float:
        """When a setpoint posted now for ``release_s`` leaves: the worker holds it until
        then (:func:`~rrtapf_flight.link.shared.hold_s`)."""
        now = time.monotonic()
        return now + sh.hold_s(release_s, now)

    def post(self, command: Any, *, urgent: bool = False) -> None:
        self._handle.post(("post", self.index, command, urgent, self._seq))

    def take_failures(self) -> list[SendFailure]:
        with self._lock:
            failures, self._failures = self._failures, []
            return failures

    def _on_failure(self, failure: SendFailure) -> None:
        with self._lock:
            self._failures.append(failure)

    def blocked_for_s(self) -> float:
        since = self._pool.arrays.link_value(self.index, sh.BLOCKED_SINCE_S)
        return 0.0 if math.isnan(since) else max(0.0, time.monotonic() - since)

    def setpoint_send_times_s(self) -> list[float]:
        link = self._pool.links[self.index]
        try:
            return link._call("setpoint_send_times_s")
        except LinkError:
            return []

    def stats(self) -> SenderStats:
        row = self._pool.arrays.link_row(self.index)
        return SenderStats(
            self._posted,
            int(row[sh.SENT]),
            int(row[sh.INLINE]),
            int(row[sh.REPLACED]),
            int(row[sh.COMMANDS]),
            int(row[sh.FAILURES]),
            float(row[sh.LONGEST_SEND_S]),
        )

    def stop(self) -> None:
        """Nothing here: the worker drains its sender when the link closes."""

    def join(self, timeout_s: float) -> bool:
        return True
