"""The trivial :class:`~rrtapf_flight.link.protocol.Link`: no cflib, no sockets, no firmware.

A point that does what it is told, computed lazily from the link's clock whenever it is asked:
high-level takeoff / land / go_to move it linearly over their duration, position setpoints
pull it towards the target at ``max_speed_mps``, stop and emergency stop put it on the floor at
once. Telemetry samples are produced on the caller's thread at the requested periods of clock
time (listeners run there too); ``t_receive_s`` is the clock time of the query.

What it leaves out, on purpose: estimator dynamics (``reset_estimator`` converges at once),
noise, latency, the firmware's command priorities and watchdogs (except the emergency-stop
keep-alive), battery drain. :meth:`KinematicLink.drop_link` and :meth:`KinematicLink.restore_link`
let a test lose the link; while it is dropped, commands are ignored and no samples arrive.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence

from rrtapf_flight.closing import ClosedOnExit
from rrtapf_flight.errors import LinkError
from rrtapf_flight.link.listeners import Listeners
from rrtapf_flight.link.protocol import (
    LostListener,
    PoseListener,
    RestoredListener,
    StatusListener,
)
from rrtapf_flight.link.samples import EstimatorReset, LinkStats, PoseSample, StatusSample
from rrtapf_flight.link.telemetry import check_period_ms

_READY_BITS = 0x0001 | 0x0002 | 0x0004 | 0x0008 | 0x0200
"""supervisor.info of an idle, auto-armed drone on the floor (can fly, HL trajectory done)."""


class KinematicLink(ClosedOnExit):
    def __init__(
        self,
        uav_id: str,
        uri: str = "kinematic",
        *,
        start_m: Sequence[float] = (0.0, 0.0, 0.0),
        battery_v: float = 4.1,
        max_speed_mps: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        **_link_options: object,
    ) -> None:
        """``start_m``: (x, y) on the floor (a given z is ignored: drones start on the floor).
        Unknown keyword options (``open_timeout_s``, ``toc_cache_dir``, ...) are accepted and
        ignored, so this class can stand in wherever a ``CrazyflieLink`` is constructed."""
        self.uav_id = uav_id
        self.uri = uri
        self.battery_v = battery_v
        self.max_speed_mps = max_speed_mps
        self._clock = clock
        self._lock = threading.RLock()
        self._pos = [float(start_m[0]), float(start_m[1]), 0.0]
        self._yaw_rad = 0.0
        self._motors_on = False
        self._locked = False
        self._motion: tuple | None = None
        self._t_last = clock()
        self._keepalive_s: float | None = None
        self._open = False
        self._dropped = False
        self._pose_period_ms: int | None = None
        self._status_period_ms: int | None = None
        self._t0 = clock()
        self._pose: PoseSample | None = None
        self._status: StatusSample | None = None
        self._pose_count = 0
        self._status_count = 0
        self._pose_listeners = Listeners(f"{uav_id}: pose")
        self._status_listeners = Listeners(f"{uav_id}: status")
        self._lost_listeners = Listeners(f"{uav_id}: link lost")
        self._restored_listeners = Listeners(f"{uav_id}: link restored")
        self._losses = 0
        self.link_lost = threading.Event()
        self.link_lost_reason: str | None = None
        self.params: dict[str, float | int] = {}
        """Parameters written (a point has no firmware: they change nothing)."""

    def __repr__(self) -> str:
        return f"KinematicLink({self.uav_id!r})"

    def _who(self) -> str:
        return f"UAV {self.uav_id} ({self.uri})"

    def now(self) -> float:
        return self._clock()

    # ---- lifetime

    def open(self, timeout_s: float | None = None) -> None:
        if self._open:
            raise LinkError(f"{self._who()}: link is already open")
        self._open = True
        self._t0 = self._clock()

    def close(self) -> None:
        self._open = False
        self._pose_period_ms = self._status_period_ms = None

    def __enter__(self) -> KinematicLink:
        if not self._open:
            self.open()
        return self

    @property
    def is_open(self) -> bool:
        return self._open

    @property
    def is_connected(self) -> bool:
        return self._open and not self.link_lost.is_set()

    def drop_link(self, reason: str = "dropped by the test") -> None:
        """From now on nothing arrives in either direction (the point keeps its motion)."""
        with self._lock:
            self._dropped = True
            if self.link_lost.is_set():
                return
            self.link_lost_reason = reason
            self._losses += 1
            self.link_lost.set()
        self._lost_listeners(self.uav_id, reason)

    def restore_link(self) -> None:
        with self._lock:
            self._dropped = False
            if not self.link_lost.is_set():
                return
            self.link_lost_reason = None
            self.link_lost.clear()
        self._restored_listeners(self.uav_id)

    def add_link_lost_listener(self, listener: LostListener) -> None:
        self._lost_listeners.add(listener)
        if self.link_lost.is_set():
            listener(self.uav_id, self.link_lost_reason or "link lost")

    def add_link_restored_listener(self, listener: RestoredListener) -> None:
        self._restored_listeners.add(listener)

    # ---- motion (lazy: advanced to the clock on every query and command)

    def _advance(self, now: float) -> None:
        dt = max(0.0, now - self._t_last)
        self._t_last = now
        if self._keepalive_s is not None and now - self._keepalive_s > 1.0:
            self._fall(lock=True)
        motion = self._motion
        if motion is None or not self._motors_on:
            return
        if motion[0] == "ramp":
            _, start, end, t0, duration_s, then_off = motion
            f = 1.0 if duration_s <= 0 else min(1.0, (now - t0) / duration_s)
            self._pos = [a + f * (b - a) for a, b in zip(start, end, strict=True)]
            if f >= 1.0:
                self._motion = None
                if then_off:
                    self._motors_on = False
        else:
            target = motion[1]
            delta = [b - a for a, b in zip(self._pos, target, strict=True)]
            distance = math.sqrt(sum(d * d for d in delta))
            step = self.max_speed_mps * dt
            f = 1.0 if distance <= step else step / distance
            self._pos = [a + f * d for a, d in zip(self._pos, delta, strict=True)]

    def _fall(self, lock: bool) -> None:
        self._motors_on = False
        self._motion = None
        self._pos[2] = 0.0
        self._locked = self._locked or lock

    def _command(self) -> bool:
        """Advance to now; False when the command is lost (dropped link)."""
        if not self._open:
            raise LinkError(f"{self._who()}: link is not open")
        self._advance(self._clock())
        return not self._dropped

    def _ramp(self, end: Sequence[float], duration_s: float, then_off: bool) -> None:
        self._motion = ("ramp", tuple(self._pos), tuple(end), self._clock(), duration_s, then_off)

    def takeoff(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None:
        with self._lock:
            if self._command() and not self._locked:
                self._motors_on = True
                self._yaw_rad = self._yaw_rad if yaw_rad is None else yaw_rad
                self._ramp((self._pos[0], self._pos[1], height_m), duration_s, False)

    def land(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None:
        with self._lock:
            if self._command() and self._motors_on:
                self._ramp((self._pos[0], self._pos[1], height_m), duration_s, True)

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
        with self._lock:
            if self._command() and self._motors_on:
                end = (x_m, y_m, z_m)
                if relative:
                    end = tuple(p + d for p, d in zip(self._pos, end, strict=True))
                self._yaw_rad = yaw_rad
                self._ramp(end, duration_s, False)

    def send_position_setpoint(self, x_m: float, y_m: float, z_m: float, yaw_deg: float) -> None:
        with self._lock:
            if self._command() and not self._locked:
                self._motors_on = True
                self._yaw_rad = math.radians(yaw_deg)
                self._motion = ("track", (x_m, y_m, z_m))

    def send_full_state_setpoint(
        self,
        position_m: Sequence[float],
        velocity_mps: Sequence[float],
        acceleration_mps2: Sequence[float],
        yaw_rad: float,
    ) -> None:
        with self._lock:
            if self._command() and not self._locked:
                self._motors_on = True
                self._yaw_rad = yaw_rad
                self._motion = ("track", tuple(position_m))

    def arm(self, timeout_s: float = 1.0) -> tuple[bool, bool]:
        with self._lock:
            self._command()
        return True, True

    def set_param(self, name: str, value: float | int, timeout_s: float = 2.0) -> None:
        with self._lock:
            self._command()
            self.params[name] = value

    def notify_setpoint_stop(self, remain_valid_ms: int = 0) -> None:
        with self._lock:
            self._command()

    def stop_motors(self) -> None:
        with self._lock:
            if self._command():
                self._fall(lock=False)

    def emergency_stop(self) -> None:
        with self._lock:
            if self._command():
                self._fall(lock=True)

    def emergency_keepalive(self) -> None:
        with self._lock:
            if self._command():
                self._keepalive_s = self._clock()

    def reset_estimator(
        self,
        timeout_s: float = 10.0,
        *,
        period_ms: int = 100,
        window: int = 10,
        threshold: float = 0.001,
    ) -> EstimatorReset:
        with self._lock:
            if not self._command():
                raise LinkError(
                    f"{self._who()}: estimator reset: no kalman.varP* samples "
                    f"within {timeout_s:.1f} s"
                )
        return EstimatorReset(duration_s=0.0, samples=window, variance=(1e-4, 1e-4, 1e-4))

    # ---- telemetry (produced on the caller's thread at the requested periods)

    def start_telemetry(
        self,
        pose_period_ms: int = 10,
        status_period_ms: int = 100,
        timeout_s: float = 2.0,
    ) -> None:
        check_period_ms(pose_period_ms, "pose")
        check_period_ms(status_period_ms, "status")
        with self._lock:
            self._command()
            if self._pose_period_ms is not None:
                raise LinkError(f"{self._who()}: telemetry is already running")
            self._pose_period_ms, self._status_period_ms = pose_period_ms, status_period_ms

    def _produce(self) -> None:
        new_pose = new_status = None
        with self._lock:
            now = self._clock()
            self._advance(now)
            if not self._open or self._dropped or self._pose_period_ms is None:
                return
            t_ms = int((now - self._t0) * 1000)
            stamp = t_ms - t_ms % self._pose_period_ms
            if self._pose is None or stamp > self._pose.timestamp_ms:
                velocity = (0.0, 0.0, 0.0)
                if self._pose is not None and stamp > self._pose.timestamp_ms:
                    dt = (stamp - self._pose.timestamp_ms) / 1000
                    velocity = tuple(
                        (a - b) / dt
                        for a, b in zip(self._pos, self._pose.position_m, strict=True)  # type: ignore[assignment]
                    )
                new_pose = self._pose = PoseSample(now, stamp, tuple(self._pos), velocity)
                self._pose_count += 1
            assert self._status_period_ms is not None
            stamp = t_ms - t_ms % self._status_period_ms
            if self._status is None or stamp > self._status.timestamp_ms:
                bits = (
                    _READY_BITS
                    | (0x0010 if self._motors_on else 0)
                    | (0x0040 if self._locked else 0)
                )
                new_status = self._status = StatusSample(
                    now, stamp, self.battery_v, 0, self._yaw_rad, bits, 2, 0x3, 0x3
                )
                self._status_count += 1
        if new_pose is not None:
            self._pose_listeners(new_pose)
        if new_status is not None:
            self._status_listeners(new_status)

    def add_pose_listener(self, listener: PoseListener) -> None:
        self._pose_listeners.add(listener)

    def remove_pose_listener(self, listener: PoseListener) -> None:
        self._pose_listeners.remove(listener)

    def add_status_listener(self, listener: StatusListener) -> None:
        self._status_listeners.add(listener)

    def remove_status_listener(self, listener: StatusListener) -> None:
        self._status_listeners.remove(listener)

    def latest_pose(self) -> PoseSample | None:
        self._produce()
        return self._pose

    def latest_status(self) -> StatusSample | None:
        self._produce()
        return self._status

    def _wait(self, read: Callable[[], object], what: str, timeout_s: float, after_s: float | None):
        polls = max(1, math.ceil(timeout_s / 0.005))  # bounded whatever the clock does
        for _ in range(polls + 1):
            sample = read()
            if sample is not None and (after_s is None or sample.t_receive_s > after_s):
                return sample
            time.sleep(0.005)
        raise LinkError(
            f"{self._who()}: no {what} sample within {timeout_s:g} s "
            "(telemetry not started, or the link is silent)"
        )

    def wait_for_pose(self, timeout_s: float, after_s: float | None = None) -> PoseSample:
        return self._wait(self.latest_pose, "pose", timeout_s, after_s)

    def wait_for_status(self, timeout_s: float, after_s: float | None = None) -> StatusSample:
        return self._wait(self.latest_status, "status", timeout_s, after_s)

    def stats(self) -> LinkStats:
        self._produce()
        return LinkStats(
            packets_received=self._pose_count + self._status_count,
            pose_samples=self._pose_count,
            status_samples=self._status_count,
            last_packet_age_s=None,
            latency_p95_ms=None,
            link_quality_pct=None,
            listener_errors=sum(
                x.errors
                for x in (
                    self._pose_listeners,
                    self._status_listeners,
                    self._lost_listeners,
                    self._restored_listeners,
                )
            ),
            losses=self._losses,
        )

    # ---- for tests: the true state (what a simulator's ground truth would say)

    def true_position_m(self) -> tuple[float, float, float]:
        with self._lock:
            self._advance(self._clock())
            return (self._pos[0], self._pos[1], self._pos[2])

    @property
    def flying(self) -> bool:
        with self._lock:
            self._advance(self._clock())
            return self._motors_on

    @property
    def locked(self) -> bool:
        return self._locked
