"""A link worker process: the cflib links of a group of UAVs, out of the flight loop's way.

cflib runs several threads per link (receive, packet handler, ping, parameters) and parses every
packet in Python; with tens of links in the loop's interpreter they starve the loop. A worker
owns the :class:`~rrtapf_flight.link.crazyflie_link.CrazyflieLink` and the
:class:`~rrtapf_flight.link.sender.LinkSender` of each of its UAVs and exchanges with the flight
process (:mod:`rrtapf_flight.link.workerpool`):

- **shared memory** (:mod:`rrtapf_flight.link.shared`): it writes the latest pose and status of
  each UAV into the telemetry rows the loop reads, every pose into a ring the flight process
  logs from, and link and sender state every ``PUBLISH_PERIOD_S``; it takes each UAV's newest
  setpoint from the setpoint mailbox when the loop wakes it (a byte on the wake pipe) or at its
  poll, and sends it at its release time (``control.setpoint_phase``; NaN: at once);
- **a pipe**, for what is rare: method calls on a link (open, preflight's reads, parameter
  writes, ...) answered in order per UAV, commands (takeoff, land, stop ...) posted to the
  UAV's sender, and, back, status samples, link lost / restored and failed sends.

Order: a command carries the sequence number of the last setpoint the loop wrote before it; that
setpoint is handed to the sender before the command, and no older one after it, so the drone
receives what the loop posted in the order it posted it (a setpoint never follows a landing).

Signals: a worker ignores SIGINT, SIGTERM and SIGHUP (a Ctrl-C or a closed terminal reaches the
whole process group); the flight process handles them and lands through the workers. When the
flight process dies (the pipe closes), the worker lands every UAV it was streaming setpoints to
with a high-level landing where it is, then closes its links.
"""

from __future__ import annotations

import json
import logging
import math
import os
import queue
import select
import signal
import sys
import threading
import time
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from rrtapf_flight.errors import LinkError, RrtapfError
from rrtapf_flight.link import realtime
from rrtapf_flight.link import shared as sh
from rrtapf_flight.link.commands import FullState, Land
from rrtapf_flight.link.crazyflie_link import CrazyflieLink
from rrtapf_flight.link.sender import LinkSender

PUBLISH_PERIOD_S = 0.04
"""Link state, counters and failed sends are published this often."""
PUMP_POLL_S = 0.01
"""The setpoint mailbox is looked at this often even without a wake-up."""
ORPHAN_LAND_S = 2.5
"""Landing duration when the flight process is gone."""
CALLS = frozenset(
    {
        "open",
        "close",
        "start_telemetry",
        "wait_for_pose",
        "wait_for_status",
        "reset_estimator",
        "set_param",
        "get_param",
        "arm",
        "takeoff",
        "land",
        "go_to",
        "send_position_setpoint",
        "send_full_state_setpoint",
        "notify_setpoint_stop",
        "stop_motors",
        "emergency_stop",
        "emergency_keepalive",
        "latest_status",
        "setpoint_send_times_s",
        "sender_stats",
        "pump_scheduling",
    }
)
"""What the flight process may call on a worker's link."""


class _Uav:
    """One UAV of the worker: its link, sender, call queue and the setpoint it sent last."""

    def __init__(self, index: int, link: CrazyflieLink) -> None:
        self.index = index
        self.link = link
        self.sender = LinkSender(link, link.uav_id)
        self.calls: queue.SimpleQueue = queue.SimpleQueue()
        self.lock = threading.Lock()
        self.sent_seq = 0
        """The newest setpoint sequence number handed to the sender (or skipped for good)."""
        self.sender_closed = False
        self.streaming = False
        """Setpoints have been sent since the last high-level command (an orphan lands)."""


class Worker:
    def __init__(
        self,
        conn: Any,
        arrays: sh.SharedArrays,
        wake_fd: int,
        assignments: list[tuple[int, str, str]],
        options: dict[str, Any],
        pump_priority: int,
    ) -> None:
        self.conn = conn
        self.pump_priority = pump_priority
        self.pump_scheduling: realtime.Scheduling | None = None
        """How the pump runs (:mod:`rrtapf_flight.link.realtime`), once it has started."""
        self._pump_started = threading.Event()
        self.arrays = arrays
        self.wake_fd = wake_fd
        self.board = arrays.board()
        self.stopping = threading.Event()
        self._send_lock = threading.Lock()
        self.uavs: dict[int, _Uav] = {}
        for index, uav_id, uri in assignments:
            link = CrazyflieLink(uav_id, uri, **options)
            uav = _Uav(index, link)
            link.add_pose_listener(self.board.pose_listener(index))
            link.add_pose_listener(arrays.pose_recorder(index))
            link.add_status_listener(self.board.status_listener(index))
            link.add_status_listener(self._status_forwarder(index))
            link.add_link_lost_listener(self._lost_forwarder(index))
            link.add_link_restored_listener(self._restored_forwarder(index))
            self.uavs[index] = uav

    # ---- messages to the flight process

    def send(self, message: tuple) -> None:
        with self._send_lock:
            try:
                self.conn.send(message)
            except (OSError, ValueError):
                self.stopping.set()  # the flight process is gone

    def _status_forwarder(self, index: int) -> Callable[[Any], None]:
        return lambda sample: self.send(("status", index, sample))

    def _lost_forwarder(self, index: int) -> Callable[[str, str], None]:
        def lost(_uav_id: str, reason: str) -> None:
            self._publish_state(self.uavs[index])
            self.send(("lost", index, reason))

        return lost

    def _restored_forwarder(self, index: int) -> Callable[[str], None]:
        def restored(_uav_id: str) -> None:
            self._publish_state(self.uavs[index])
            self.send(("restored", index))

        return restored

    # ---- threads

    def run(self) -> None:
        threads = [
            threading.Thread(target=self._pump, name="rrtapf-worker-pump", daemon=True),
            threading.Thread(target=self._publisher, name="rrtapf-worker-publish", daemon=True),
        ]
        threads += [
            threading.Thread(
                target=self._serve_calls,
                args=(uav,),
                daemon=True,
                name=f"rrtapf-worker-calls-{uav.link.uav_id}",
            )
            for uav in self.uavs.values()
        ]
        for thread in threads:
            thread.start()
        orphaned = True
        try:
            while not self.stopping.is_set():
                try:
                    message = self.conn.recv()
                except (EOFError, OSError):
                    break
                if message[0] == "shutdown":
                    orphaned = False
                    self._shutdown(message[1])
                    self.send(("bye",))
                    break
                self._dispatch(message)
        finally:
            if orphaned:
                self._land_orphans()
            self.stopping.set()
            for uav in self.uavs.values():
                uav.calls.put(None)

    def _dispatch(self, message: tuple) -> None:
        kind = message[0]
        if kind == "call":
            _, request, index, name, args, kwargs = message
            self.uavs[index].calls.put((request, name, args, kwargs))
        elif kind == "post":
            _, index, command, urgent, after_seq = message
            self._post(self.uavs[index], command, urgent, after_seq)

    def _serve_calls(self, uav: _Uav) -> None:
        while True:
            item = uav.calls.get()
            if item is None:
                return
            request, name, args, kwargs = item
            try:
                value = self._call(uav, name, args, kwargs)
            except Exception as exc:  # noqa: BLE001 - reported to the caller, which raises
                self.send(
                    (
                        "reply",
                        request,
                        False,
                        (type(exc).__name__, str(exc), isinstance(exc, RrtapfError)),
                    )
                )
            else:
                self.send(("reply", request, True, value))

    def _call(self, uav: _Uav, name: str, args: tuple, kwargs: dict[str, Any]) -> Any:
        if name not in CALLS:
            raise LinkError(f"a link worker does not serve {name!r}")
        if name == "setpoint_send_times_s":
            return uav.sender.setpoint_send_times_s()
        if name == "sender_stats":
            return uav.sender.stats()
        if name == "pump_scheduling":
            self._pump_started.wait(5.0)
            return self.pump_scheduling
        if name == "close":
            uav.sender.close(*args, **kwargs)
            uav.sender_closed = True
            uav.link.close()
            self._publish_state(uav)
            return None
        if name == "open" and uav.sender_closed:
            uav.sender = LinkSender(uav.link, uav.link.uav_id)
            uav.sender_closed = False
        if name in ("takeoff", "land", "go_to", "notify_setpoint_stop"):
            uav.streaming = False
        value = getattr(uav.link, name)(*args, **kwargs)
        if name == "open":
            self._publish_state(uav)
        return value

    def _post(self, uav: _Uav, command: Any, urgent: bool, after_seq: int) -> None:
        """A command after the setpoints posted up to ``after_seq``: the newest of them, if
        not sent yet, goes first (before its release); an ``urgent`` command drops it instead,
        so that no setpoint follows an emergency stop."""
        with uav.lock:
            if not urgent and uav.sent_seq < after_seq:
                taken = self.arrays.take_setpoint(uav.index, uav.sent_seq)
                if taken is not None and taken[0] <= after_seq:
                    self._post_setpoint(uav, *taken)
            uav.sent_seq = max(uav.sent_seq, after_seq)
            uav.streaming = False
            uav.sender.post(command, urgent=urgent)

    def _post_setpoint(self, uav: _Uav, seq: int, row: Any) -> None:
        values = row.tolist()
        uav.sent_seq = seq
        uav.streaming = True
        uav.sender.post_setpoint(
            FullState(tuple(values[0:3]), tuple(values[3:6]), tuple(values[6:9]), values[9])
        )

    def _pump(self) -> None:
        """Send each UAV's newest setpoint whenever the loop has written some (woken by the
        wake pipe, or at the latest after ``PUMP_POLL_S``), at its release; under
        ``SCHED_FIFO`` where permitted, so that it runs as soon as a release comes."""
        try:
            self.pump_scheduling = realtime.raise_to_realtime(self.pump_priority)
        finally:
            self._pump_started.set()
        while not self.stopping.is_set():
            try:
                ready, _, _ = select.select([self.wake_fd], [], [], PUMP_POLL_S)
                if ready and not os.read(self.wake_fd, 4096):
                    return  # the flight process closed its end
            except OSError:
                return
            self._send_released()

    def _send_released(self) -> None:
        """Send every newest setpoint whose release has come (``shared.hold_s``: NaN, past or
        too far ahead: at once); sleep until the soonest of the others, and again. Each
        setpoint's release is read under its UAV's lock, so one written meanwhile (the next
        tick's) waits for its own."""
        while not self.stopping.is_set():
            soonest_s = math.inf
            for uav in self.uavs.values():
                with uav.lock:
                    taken = self.arrays.take_setpoint(uav.index, uav.sent_seq)
                    if taken is None:
                        continue
                    hold_s = sh.hold_s(float(taken[1][sh.TAKEN_RELEASE]), time.monotonic())
                    if hold_s > 0.0:
                        soonest_s = min(soonest_s, hold_s)
                        continue
                    self._post_setpoint(uav, *taken)
            if soonest_s == math.inf:
                return
            time.sleep(soonest_s)

    def _publish_state(self, uav: _Uav) -> None:
        link = uav.link
        state = (
            (sh.OPEN if link.is_open else 0)
            | (sh.CONNECTED if link.is_connected else 0)
            | (sh.LOST if link.link_lost.is_set() else 0)
        )
        self.arrays.publish(uav.index, {sh.STATE: state})

    def _publisher(self) -> None:
        while not self.stopping.wait(PUBLISH_PERIOD_S):
            now = time.monotonic()
            for uav in self.uavs.values():
                self._publish_state(uav)
                stats = uav.link.stats()
                sender = uav.sender.stats()
                blocked = uav.sender.blocked_for_s()
                age = stats.last_packet_age_s
                self.arrays.publish(
                    uav.index,
                    {
                        sh.BLOCKED_SINCE_S: now - blocked if blocked > 0.0 else math.nan,
                        sh.PACKETS: stats.packets_received,
                        sh.POSE_SAMPLES: stats.pose_samples,
                        sh.STATUS_SAMPLES: stats.status_samples,
                        sh.LAST_PACKET_S: math.nan if age is None else now - age,
                        sh.LATENCY_MS: _or_nan(stats.latency_p95_ms),
                        sh.QUALITY_PCT: _or_nan(stats.link_quality_pct),
                        sh.LISTENER_ERRORS: stats.listener_errors,
                        sh.LOSSES: stats.losses,
                        sh.SENT: sender.setpoints_sent,
                        sh.INLINE: sender.setpoints_inline,
                        sh.REPLACED: sender.setpoints_replaced,
                        sh.COMMANDS: sender.commands_sent,
                        sh.FAILURES: sender.failures,
                        sh.LONGEST_SEND_S: sender.longest_send_s,
                    },
                )
                for failure in uav.sender.take_failures():
                    self.send(("failure", uav.index, failure))

    # ---- the end

    def _shutdown(self, drain_s: float) -> None:
        """Send what the senders hold (at most ``drain_s``), then close every link."""
        deadline = time.monotonic() + drain_s
        for uav in self.uavs.values():
            uav.sender.stop()
        for uav in self.uavs.values():
            uav.sender.join(max(0.0, deadline - time.monotonic()))
        closers = [
            threading.Thread(target=uav.link.close, daemon=True) for uav in self.uavs.values()
        ]
        for thread in closers:
            thread.start()
        for thread in closers:
            thread.join(5.0)

    def _land_orphans(self) -> None:
        """The flight process died: land what was streaming setpoints, where it is."""
        landing = [uav for uav in self.uavs.values() if uav.streaming and uav.link.is_connected]
        for uav in landing:
            with uav.lock:  # a setpoint the pump holds for its release must not follow the land
                taken = self.arrays.take_setpoint(uav.index, uav.sent_seq)
                if taken is not None:
                    uav.sent_seq = taken[0]
                uav.sender.post(Land(ORPHAN_LAND_S), urgent=False)
        if landing:
            time.sleep(ORPHAN_LAND_S + 0.5)
        self._shutdown(1.0)


def _or_nan(value: float | None) -> float:
    return math.nan if value is None else float(value)


def main(argv: list[str]) -> int:
    """``python -m rrtapf_flight.link.worker FD CONFIG``: FD the connection's descriptor,
    CONFIG a JSON object (shared file descriptor and size, wake descriptor, UAVs, link options)."""
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_IGN)
    logging.getLogger("cflib").addHandler(logging.NullHandler())
    logging.getLogger("rrtapf_flight").addHandler(logging.NullHandler())
    conn = Connection(int(argv[0]))
    config = json.loads(argv[1])
    arrays = sh.SharedArrays.attach(config["fd"], config["count"])
    assignments = [tuple(a) for a in config["uavs"]]
    Worker(
        conn,
        arrays,
        config["wake_fd"],
        assignments,
        config["options"],
        config["pump_priority"],
    ).run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
