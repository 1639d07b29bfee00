"""One sender thread per link: every command to a drone leaves from its own thread, in order.

On a Crazyradio, cflib's ``send_packet`` blocks while the radio has not delivered the previous
packet (the radio driver's out-queue holds one packet; ``put`` waits up to 2 s, holding the
``Crazyflie``'s send lock). Called from the 50 Hz loop, one link that stops acknowledging would
stall every other UAV's setpoint. So the loop never calls cflib to command a drone: it posts.

- **Setpoints** leave at once, on the poster's thread, when the link can take them without
  blocking and nothing else is pending (:meth:`CrazyflieLink.try_send_full_state_setpoint`: a
  UDP driver, or a radio driver whose one-packet queue has room), so their period is the loop's
  (a thread hand-off per setpoint made them up to 7 ms late with ten UAVs). Otherwise they go to
  a mailbox that holds only the latest one: a link that was blocked resumes with the freshest
  setpoint, never with a backlog (a mailbox, not a queue).
- **Commands** (takeoff, land, stop, ...) are kept in order; a command and the setpoints around
  it leave in the order they were posted, so "last setpoint, then notify-stop and land" is what
  the drone receives. An urgent command (emergency stop) goes before everything pending.

A command that raises is recorded as a :class:`SendFailure`; the runner drains them each tick
and reacts (the exception never reaches the loop). :meth:`LinkSender.blocked_for_s` says how long
the send in progress has been waiting, so a stalled link can be reported.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rrtapf_flight.link.commands import Command, FullState, Pause

SEND_TIMES_KEPT = 15_000
"""Send times a sender keeps (5 minutes of a 50 Hz stream)."""


@dataclass(frozen=True)
class SendFailure:
    t_s: float
    """When the command failed (the sender's clock)."""
    command: str
    error: str
    """``ExceptionType: message``."""


@dataclass(frozen=True)
class SenderStats:
    setpoints_posted: int
    setpoints_sent: int
    setpoints_inline: int
    """Sent on the poster's thread (the link could take them without blocking)."""
    setpoints_replaced: int
    """Setpoints overwritten in the mailbox before they could leave (a slow or blocked link)."""
    commands_sent: int
    failures: int
    longest_send_s: float
    """The longest single send so far (a blocked radio shows here)."""


class LinkSender:
    """Sends the commands posted for one link from a thread of its own."""

    def __init__(
        self, link: Any, name: str = "", clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.link = link
        self._clock = clock
        self._cond = threading.Condition()
        self._setpoint: tuple[int, FullState] | None = None
        self._commands: deque[tuple[int, Command]] = deque()
        self._seq = 0
        self._failures: list[SendFailure] = []
        self._busy_since: float | None = None
        self._stopping = False
        self._sent_s: deque[float] = deque(maxlen=SEND_TIMES_KEPT)
        self._counts = {
            "posted": 0,
            "sent": 0,
            "inline": 0,
            "replaced": 0,
            "commands": 0,
            "failures": 0,
        }
        self._longest_s = 0.0
        self._thread = threading.Thread(target=self._run, name=f"rrtapf-send-{name}", daemon=True)
        self._thread.start()

    # ---- the caller's side (the 50 Hz loop): never blocks on the link

    def post_setpoint(self, setpoint: FullState, release_s: float = math.nan) -> None:
        """Send ``setpoint`` now if the link can take it without blocking and nothing else is
        pending (the caller's thread, so the period stays the loop's); otherwise replace the
        pending setpoint with it (the sender's thread sends it). ``release_s`` is not kept
        here (a link worker holds the setpoint until then)."""
        with self._cond:
            self._counts["posted"] += 1
            if self._setpoint is None and not self._commands and self._busy_since is None:
                if self._send_inline(setpoint):
                    return
            self._seq += 1
            if self._setpoint is not None:
                self._counts["replaced"] += 1
            self._setpoint = (self._seq, setpoint)
            self._cond.notify()

    def _send_inline(self, setpoint: FullState) -> bool:
        """The link's non-blocking send, where it has one (``try_send_full_state_setpoint``)."""
        try_send = getattr(self.link, "try_send_full_state_setpoint", None)
        if try_send is None:
            return False
        try:
            sent = try_send(
                setpoint.position_m,
                setpoint.velocity_mps,
                setpoint.acceleration_mps2,
                setpoint.yaw_rad,
            )
        except Exception as exc:  # noqa: BLE001 - reported like a failed send
            self._failures.append(
                SendFailure(self._clock(), setpoint.name, f"{type(exc).__name__}: {exc}")
            )
            self._counts["failures"] += 1
            return True
        if sent:
            self._counts["sent"] += 1
            self._counts["inline"] += 1
            self._sent_s.append(self._clock())
        return sent

    def flush(self) -> None:
        """Setpoints posted so far are on their way (here at once: nothing to do; a link
        worker's sender wakes its worker)."""

    def leaves_at(self, release_s: float) -> float:
        """When a setpoint posted now leaves: now (``release_s`` is not kept here)."""
        return self._clock()

    def post(self, command: Command, *, urgent: bool = False) -> None:
        """Queue ``command`` after everything posted so far (``urgent``: before all of it, and
        the setpoint waiting to be sent is dropped: none follows an emergency stop)."""
        with self._cond:
            if urgent:
                self._commands.appendleft((-1, command))
                self._setpoint = None
            else:
                self._seq += 1
                self._commands.append((self._seq, command))
            self._cond.notify()

    def take_failures(self) -> list[SendFailure]:
        """The failures since the last call."""
        with self._cond:
            failures, self._failures = self._failures, []
            return failures

    def blocked_for_s(self) -> float:
        """How long the send in progress has been running (0 when idle)."""
        since = self._busy_since
        return 0.0 if since is None else max(0.0, self._clock() - since)

    def setpoint_send_times_s(self) -> list[float]:
        """When each of the last setpoints was handed to the link (the sender's clock; the
        latest ``SEND_TIMES_KEPT``): their periods show a link that stalled."""
        return list(self._sent_s)

    def pending(self) -> int:
        with self._cond:
            return len(self._commands) + (self._setpoint is not None)

    def stats(self) -> SenderStats:
        c = self._counts
        return SenderStats(
            c["posted"],
            c["sent"],
            c["inline"],
            c["replaced"],
            c["commands"],
            c["failures"],
            self._longest_s,
        )

    def stop(self) -> None:
        """Finish what is pending, then end the thread (see :meth:`join`)."""
        with self._cond:
            self._stopping = True
            self._cond.notify()

    def join(self, timeout_s: float) -> bool:
        """Wait for the thread to end; False when a send was still blocked at the deadline
        (the thread is a daemon: it ends with the process, or when the link's close wakes it)."""
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def close(self, drain_timeout_s: float = 1.0) -> bool:
        """:meth:`stop`, then :meth:`join` for at most ``drain_timeout_s``."""
        self.stop()
        return self.join(drain_timeout_s)

    # ---- the sender's thread

    def _next(self) -> Command | None:
        """The next thing to send, in posting order; None when stopping with nothing left."""
        with self._cond:
            while self._setpoint is None and not self._commands:
                if self._stopping:
                    return None
                self._cond.wait()
            setpoint = self._setpoint
            if self._commands and (setpoint is None or self._commands[0][0] < setpoint[0]):
                return self._commands.popleft()[1]
            assert setpoint is not None
            self._setpoint = None
            return setpoint[1]

    def _pause(self, duration_s: float) -> None:
        """Wait ``duration_s``, or until an urgent command (or the stop) comes."""
        with self._cond:
            self._cond.wait_for(
                lambda: self._stopping or (bool(self._commands) and self._commands[0][0] < 0),
                duration_s,
            )

    def _run(self) -> None:
        while True:
            item = self._next()
            if item is None:
                return
            if isinstance(item, Pause):
                self._pause(item.duration_s)
                continue
            started = self._clock()
            self._busy_since = started
            try:
                item.apply(self.link)
            except Exception as exc:  # noqa: BLE001 - reported to the runner, which reacts
                with self._cond:
                    self._failures.append(
                        SendFailure(self._clock(), item.name, f"{type(exc).__name__}: {exc}")
                    )
                    self._counts["failures"] += 1
            else:
                if isinstance(item, FullState):
                    self._counts["sent"] += 1
                    self._sent_s.append(self._clock())
                else:
                    self._counts["commands"] += 1
            finally:
                self._busy_since = None
                self._longest_s = max(self._longest_s, self._clock() - started)
