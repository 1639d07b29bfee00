"""One UAV over cflib: connect with a deadline, telemetry by callback, commands, a safe close.

Every wait is bounded. cflib's own blocking helpers have none (``SyncCrazyflie.open_link`` hangs
forever on a UDP port that is bound but silent; ``reset_estimator`` loops until the variances
settle; ``param.set_value`` waits 60 s), so this class drives the asynchronous ``Crazyflie`` API
(``open_link`` plus its ``connected`` / ``fully_connected`` / ``connection_failed`` callbacks)
and waits on its own events with timeouts.

Threads: cflib delivers every packet on its receive thread; the log callbacks here only build a
frozen sample and store it under a lock, then call the registered listeners (which must be cheap
and thread-safe). One small watchdog thread per link declares the link lost when nothing at all
has arrived for ``silence_timeout_s``, and restored when packets flow again: on UDP cflib never
notices a drone that stops answering (there are no acknowledgements), while it pings every
100 ms once connected, so a live drone is never silent for long.

Units follow cflib's two conventions, spelled out in the names: high-level-commander yaw in
radians (``yaw_rad``), position-setpoint yaw in degrees (``yaw_deg``).
"""

from __future__ import annotations

import functools
import logging
import math
import queue
import struct
import threading
import time
from collections.abc import Callable

from cflib.crazyflie import Crazyflie
from cflib.crazyflie.commander import SET_SETPOINT_CHANNEL, TYPE_FULL_STATE
from cflib.crazyflie.log import LogConfig
from cflib.crtp.crtpstack import CRTPPacket, CRTPPort
from cflib.crtp.radiodriver import RadioDriver
from cflib.crtp.udpdriver import UdpDriver
from cflib.utils.encoding import compress_quaternion

from rrtapf_flight.closing import ClosedOnExit
from rrtapf_flight.errors import LinkError
from rrtapf_flight.link.connection import first_paragraph, register_driver, stop_crazyflie
from rrtapf_flight.link.estimator import wait_for_variance_convergence
from rrtapf_flight.link.listeners import Listeners
from rrtapf_flight.link.protocol import (
    LostListener,
    PoseListener,
    RestoredListener,
    StatusListener,
)
from rrtapf_flight.link.samples import EstimatorReset, LinkStats, PoseSample, StatusSample
from rrtapf_flight.link.simradio import SimRadioDriver
from rrtapf_flight.link.telemetry import Telemetry, check_period_ms, start_log_block
from rrtapf_flight.link.uri import parse_uri

logger = logging.getLogger(__name__)


class CrazyflieLink(ClosedOnExit):
    """The link to one Crazyflie, identified by ``uav_id`` in every message.

    Lifetime: ``open`` → ``start_telemetry`` → commands → ``close`` (or use ``with``, which opens
    with ``open_timeout_s`` and closes on exit). ``close`` never lands and never cuts the motors:
    the runner lands first; see :meth:`close`.
    """

    def __init__(
        self,
        uav_id: str,
        uri: str,
        *,
        open_timeout_s: float = 10.0,
        silence_timeout_s: float = 1.0,
        toc_cache_dir: str | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.uav_id = uav_id
        self.link_uri = parse_uri(uri, uav_id)
        self.uri = uri
        self.open_timeout_s = open_timeout_s
        self.silence_timeout_s = silence_timeout_s
        self._toc_cache_dir = toc_cache_dir
        self._clock = clock
        self._cf: Crazyflie | None = None
        self._driver: object | None = None
        self._closing = False
        self._lock = threading.Lock()
        self._telemetry = Telemetry(clock, self._who())
        self._packet_count = 0
        self._last_packet_s: float | None = None
        self._link_quality: float | None = None
        self._lost_listeners = Listeners(f"{self._who()}: link lost")
        self._restored_listeners = Listeners(f"{self._who()}: link restored")
        self._losses = 0
        self.link_lost = threading.Event()
        """Set while the link is lost: cflib's ``connection_lost`` (final: cflib closed the
        driver) or ``silence_timeout_s`` without a packet (cleared when packets flow again)."""
        self.link_lost_reason: str | None = None
        self._watch_stop = threading.Event()
        self._watch_thread: threading.Thread | None = None
        self.connect_duration_s: float | None = None
        """From ``open`` to ``fully_connected`` (TOCs and all parameter values)."""

    def __repr__(self) -> str:
        return f"CrazyflieLink({self.uav_id!r}, {self.uri!r})"

    def now(self) -> float:
        """The link's clock (the time base of ``t_receive_s``)."""
        return self._clock()

    def _who(self) -> str:
        return f"UAV {self.uav_id} ({self.uri})"

    # ------------------------------------------------------------------ connect and close

    def open(self, timeout_s: float | None = None) -> None:
        """Connect and wait (at most ``timeout_s``) until cflib is fully connected.

        Fully connected means both TOCs and every parameter value have been read, so parameter
        writes no longer block. Raises :class:`LinkError` naming the UAV, the URI and how far the
        connection got; on any failure everything opened so far is closed again.
        """
        if self._cf is not None:
            raise LinkError(f"{self._who()}: link is already open")
        timeout_s = self.open_timeout_s if timeout_s is None else timeout_s
        register_driver(self.link_uri)
        cf = Crazyflie(ro_cache=self._toc_cache_dir, rw_cache=self._toc_cache_dir)
        settled = threading.Event()
        stage = {"connected": False, "failed": None}

        def on_connected(_uri: str) -> None:
            stage["connected"] = True

        def on_fully_connected(_uri: str) -> None:
            settled.set()

        def on_failed(_uri: str, message: str) -> None:
            stage["failed"] = first_paragraph(message)
            settled.set()

        cf.connected.add_callback(on_connected)
        cf.fully_connected.add_callback(on_fully_connected)
        cf.connection_failed.add_callback(on_failed)
        cf.connection_lost.add_callback(self._on_connection_lost)
        cf.packet_received.add_callback(self._on_packet)
        cf.link_statistics.link_quality_updated.add_callback(self._on_link_quality)
        self._begin_session(cf)

        def capture_driver(_pk: object) -> None:
            # cflib forgets a driver that fails (refused port), possibly before open_link
            # returns; teardown still needs it to wake cflib's handler thread at once.
            if self._driver is None and cf.link is not None:
                self._driver = cf.link

        self._driver = None
        cf.packet_sent.add_callback(capture_driver)
        started_s = self._clock()
        cf.open_link(self.uri)
        capture_driver(None)
        if self._driver is not None:
            cf.packet_sent.remove_callback(capture_driver)
        settled.wait(timeout_s)
        if stage["failed"] is not None or not settled.is_set():
            why = self._why_not_connected(stage["failed"], stage["connected"], timeout_s)
            self._teardown()
            raise LinkError(f"{self._who()}: {why}")
        self.connect_duration_s = self._clock() - started_s
        self._last_packet_s = self._clock()
        self._watch_stop.clear()
        self._watch_thread = threading.Thread(
            target=self._watch_silence, name=f"rrtapf-link-watch-{self.uav_id}", daemon=True
        )
        self._watch_thread.start()

    def _begin_session(self, cf: Crazyflie) -> None:
        """Forget the previous session's packets, telemetry and loss (a link may reopen)."""
        self._cf = cf
        self._closing = False
        self._telemetry.reset()
        self._packet_count = 0
        self._last_packet_s = None
        self.link_lost.clear()
        self.link_lost_reason = None
        self._losses = 0

    def _why_not_connected(self, failed: str | None, connected: bool, timeout_s: float) -> str:
        """How far the connection got: cflib's failure, silence, the TOCs or the parameters."""
        if failed is not None:
            return f"connection failed: {failed}"
        if self._packet_count == 0:
            return f"no answer within {timeout_s:g} s (is the drone on and in range?)"
        if not connected:
            return f"answered but the TOC download did not finish within {timeout_s:g} s"
        return f"parameter values not all read within {timeout_s:g} s"

    def close(self) -> None:
        """Close the link without commanding anything that moves the drone.

        cflib's ``close_link`` first sends a zero-thrust setpoint, which cuts the motors of a
        flying drone; this method does not send it, nor anything else. It stops cflib's threads
        and closes the driver; the drone's log blocks are left running (the firmware drops them
        when its radio link times out; a new connection resets them). A drone that is still
        flying is then left to its firmware: a high-level trajectory finishes (a landing lands),
        a low-level setpoint stream that stops levels out after 0.5 s and cuts the motors after
        2 s. So land first, and close afterwards. Safe to call twice and after a lost link.
        Takes up to about 0.1 s (cflib's ping thread sleeps 100 ms).
        """
        self._teardown()

    def _teardown(self) -> None:
        cf = self._cf
        if cf is None:
            return
        self._closing = True
        self._watch_stop.set()
        if self._watch_thread is not None and self._watch_thread is not threading.current_thread():
            self._watch_thread.join(timeout=1.0)
        self._watch_thread = None
        stop_crazyflie(cf, self._driver)
        self._cf = None
        self._driver = None

    def __enter__(self) -> CrazyflieLink:
        if self._cf is None:
            self.open()
        return self

    @property
    def is_open(self) -> bool:
        """``open`` succeeded and ``close`` has not been called (the link may be lost)."""
        return self._cf is not None

    @property
    def is_connected(self) -> bool:
        """Open, fully connected, and not lost."""
        cf = self._cf
        return (
            cf is not None
            and cf.link is not None
            and cf.is_connected()
            and not self.link_lost.is_set()
        )

    @property
    def protocol_version(self) -> int | None:
        return None if self._cf is None else self._cf.platform.get_protocol_version()

    # ------------------------------------------------------------------ link loss

    def add_link_lost_listener(self, listener: LostListener) -> None:
        """``listener(uav_id, reason)`` is called at each loss, on cflib's or the watchdog's
        thread (at once if the link is lost now)."""
        self._lost_listeners.add(listener)
        if self.link_lost.is_set():
            listener(self.uav_id, self.link_lost_reason or "link lost")

    def add_link_restored_listener(self, listener: RestoredListener) -> None:
        """``listener(uav_id)`` is called when packets flow again after a silence (a loss that
        cflib reported closed the driver, and is final)."""
        self._restored_listeners.add(listener)

    def _declare_lost(self, reason: str) -> None:
        with self._lock:
            if self.link_lost.is_set() or self._closing:
                return
            self.link_lost_reason = reason
            self._losses += 1
            self.link_lost.set()
        logger.warning("%s: link lost: %s", self._who(), reason)
        self._lost_listeners(self.uav_id, reason)

    def _declare_restored(self) -> None:
        with self._lock:
            cf = self._cf
            if not self.link_lost.is_set() or self._closing or cf is None or cf.link is None:
                return
            self.link_lost_reason = None
            self.link_lost.clear()
        logger.warning("%s: link restored", self._who())
        self._restored_listeners(self.uav_id)

    def _on_connection_lost(self, _uri: str, message: str) -> None:
        self._declare_lost(f"cflib: {first_paragraph(message)}")

    def _watch_silence(self) -> None:
        """Declare the link lost after ``silence_timeout_s`` without a packet, and restored
        when packets arrive again (the drone came back into range)."""
        while not self._watch_stop.wait(0.05):
            last = self._last_packet_s
            if last is None:
                continue
            silent = self._clock() - last > self.silence_timeout_s
            if silent and not self.link_lost.is_set():
                self._declare_lost(f"nothing received for more than {self.silence_timeout_s:g} s")
            elif not silent and self.link_lost.is_set():
                self._declare_restored()

    def _on_packet(self, _pk: object) -> None:
        self._last_packet_s = self._clock()
        self._packet_count += 1

    def _on_link_quality(self, quality: float) -> None:
        self._link_quality = float(quality)

    # ------------------------------------------------------------------ parameters

    def _require_cf(self) -> Crazyflie:
        cf = self._cf
        if cf is None or cf.link is None:
            reason = self.link_lost_reason or "link is not open"
            raise LinkError(f"{self._who()}: {reason}")
        return cf

    def set_param(self, name: str, value: float | int, timeout_s: float = 2.0) -> None:
        """Write a parameter and wait (bounded) until the drone echoes the new value."""
        cf = self._require_cf()
        group, _, short = name.partition(".")
        echoed = threading.Event()

        def on_update(_name: str, _value: str) -> None:
            echoed.set()

        cf.param.add_update_callback(group=group, name=short, cb=on_update)
        try:
            try:
                cf.param.set_value(name, value)
            except (KeyError, AttributeError) as err:
                raise LinkError(f"{self._who()}: cannot set {name}: {err}") from err
            if not echoed.wait(timeout_s):
                raise LinkError(
                    f"{self._who()}: {name} = {value} not acknowledged within {timeout_s:g} s"
                )
        finally:
            cf.param.remove_update_callback(group=group, name=short, cb=on_update)

    def get_param(self, name: str) -> str:
        """The value read at connect time or echoed by the last write (cflib keeps strings)."""
        cf = self._require_cf()
        group, _, short = name.partition(".")
        try:
            return cf.param.values[group][short]
        except KeyError as err:
            raise LinkError(f"{self._who()}: no parameter {name}") from err

    # ------------------------------------------------------------------ telemetry

    def start_telemetry(
        self,
        pose_period_ms: int = 10,
        status_period_ms: int = 100,
        timeout_s: float = 2.0,
    ) -> None:
        """Start the pose block (``stateEstimate.x/y/z/vx/vy/vz``, 24 bytes, default 100 Hz) and
        the status block (battery, yaw, supervisor and Lighthouse state; default 10 Hz); wait
        (bounded) until the drone confirms both."""
        self._telemetry.start(self._require_cf(), pose_period_ms, status_period_ms, timeout_s)

    def add_pose_listener(self, listener: PoseListener) -> None:
        """Call ``listener(sample)`` for every pose, on cflib's receive thread: keep it cheap
        (append to a bounded queue, say) and never block or call back into the link."""
        self._telemetry.add_pose_listener(listener)

    def remove_pose_listener(self, listener: PoseListener) -> None:
        self._telemetry.remove_pose_listener(listener)

    def add_status_listener(self, listener: StatusListener) -> None:
        """As :meth:`add_pose_listener`, for status samples."""
        self._telemetry.add_status_listener(listener)

    def remove_status_listener(self, listener: StatusListener) -> None:
        self._telemetry.remove_status_listener(listener)

    def latest_pose(self) -> PoseSample | None:
        return self._telemetry.latest_pose()

    def latest_status(self) -> StatusSample | None:
        return self._telemetry.latest_status()

    def wait_for_pose(self, timeout_s: float, after_s: float | None = None) -> PoseSample:
        """The first pose received after ``after_s`` (link clock; None: any); bounded wait."""
        return self._telemetry.wait_for_pose(timeout_s, after_s)

    def wait_for_status(self, timeout_s: float, after_s: float | None = None) -> StatusSample:
        """As :meth:`wait_for_pose`, for the status block."""
        return self._telemetry.wait_for_status(timeout_s, after_s)

    def stats(self) -> LinkStats:
        cf = self._cf
        latency = None
        if cf is not None and cf.link_statistics.latency.latency:
            latency = float(cf.link_statistics.latency.latency)
        last = self._last_packet_s
        return LinkStats(
            packets_received=self._packet_count,
            pose_samples=self._telemetry.pose_count,
            status_samples=self._telemetry.status_count,
            last_packet_age_s=None if last is None else self._clock() - last,
            latency_p95_ms=latency,
            link_quality_pct=self._link_quality,
            listener_errors=(
                self._lost_listeners.errors
                + self._restored_listeners.errors
                + self._telemetry.listener_errors
            ),
            losses=self._losses,
        )

    # ------------------------------------------------------------------ estimator

    def reset_estimator(
        self,
        timeout_s: float = 10.0,
        *,
        period_ms: int = 100,
        window: int = 10,
        threshold: float = 0.001,
    ) -> EstimatorReset:
        """Reset the Kalman estimator and wait (at most ``timeout_s``) until it has settled.

        The criterion is cflib's ``reset_estimator``: over the last ``window`` samples of
        ``kalman.varPX/PY/PZ`` each spans less than ``threshold``. cflib samples every 500 ms
        (so at least 5 s); the default here samples every 100 ms (a 1 s window); pass
        ``period_ms=500`` for cflib's exact behaviour. Raises :class:`LinkError` on timeout.
        """
        check_period_ms(period_ms, "variance")
        started_s = self._clock()
        self.set_param("kalman.resetEstimation", 1, timeout_s=min(2.0, timeout_s))
        time.sleep(0.1)
        self.set_param("kalman.resetEstimation", 0, timeout_s=min(2.0, timeout_s))
        config = LogConfig(name="rrtapf_kalman_var", period_in_ms=period_ms)
        for axis in ("X", "Y", "Z"):
            config.add_variable(f"kalman.varP{axis}", "float")
        try:
            result = wait_for_variance_convergence(
                start_block=lambda on_data: start_log_block(
                    self._require_cf(), config, on_data, min(2.0, timeout_s), self._who()
                ),
                window=window,
                threshold=threshold,
                deadline_s=started_s + timeout_s,
                timeout_s=timeout_s,
                clock=self._clock,
                who=self._who(),
            )
        finally:
            self._stop_block(config)
        return EstimatorReset(
            duration_s=self._clock() - started_s, samples=result.samples, variance=result.variance
        )

    def _stop_block(self, config: LogConfig) -> None:
        if config.cf is not None and self._cf is not None and self._cf.link is not None:
            config.delete()

    def arm(self, timeout_s: float = 1.0) -> tuple[bool, bool]:
        """Send the supervisor's arming request and wait (bounded) for its answer:
        (success, is_armed). Needed on builds that require arming (Bolt, brushless; cflib's
        swarm examples send it too); an auto-arming Crazyflie answers (True, True)."""
        cf = self._require_cf()
        answered = threading.Event()
        answer: dict[str, bool] = {}

        def on_supervisor(pk: object) -> None:
            data = bytes(getattr(pk, "data", b""))
            if getattr(pk, "channel", None) == 1 and len(data) >= 3 and data[0] == 0x81:
                answer["success"], answer["armed"] = bool(data[1]), bool(data[2])
                answered.set()

        cf.add_port_callback(CRTPPort.SUPERVISOR, on_supervisor)
        try:
            cf.supervisor.send_arming_request(True)
            if not answered.wait(timeout_s):
                raise LinkError(
                    f"{self._who()}: no answer to the arming request within {timeout_s:g} s"
                )
        finally:
            cf.remove_port_callback(CRTPPort.SUPERVISOR, on_supervisor)
        return answer["success"], answer["armed"]

    # ------------------------------------------------------------------ commands

    def takeoff(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None:
        """High-level takeoff to ``height_m`` (absolute); ``yaw_rad`` None keeps the current yaw
        (cflib's own default, 0.0, turns the drone to yaw 0)."""
        self._require_cf().high_level_commander.takeoff(height_m, duration_s, yaw=yaw_rad)

    def land(self, height_m: float, duration_s: float, yaw_rad: float | None = None) -> None:
        """High-level land to ``height_m`` (absolute, usually 0); the motors stop at the end.
        After a low-level stream, call :meth:`notify_setpoint_stop` first."""
        self._require_cf().high_level_commander.land(height_m, duration_s, yaw=yaw_rad)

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
        """High-level go_to (smooth 7th-order polynomial unless ``linear``); yaw in radians."""
        self._require_cf().high_level_commander.go_to(
            x_m, y_m, z_m, yaw_rad, duration_s, relative=relative, linear=linear
        )

    def send_position_setpoint(self, x_m: float, y_m: float, z_m: float, yaw_deg: float) -> None:
        """Low-level absolute position setpoint (world frame); yaw in **degrees**. It pre-empts
        the high-level commander; the firmware levels out after 0.5 s without a new one."""
        self._require_cf().commander.send_position_setpoint(x_m, y_m, z_m, yaw_deg)

    def send_full_state_setpoint(
        self,
        position_m: tuple[float, float, float],
        velocity_mps: tuple[float, float, float],
        acceleration_mps2: tuple[float, float, float],
        yaw_rad: float,
    ) -> None:
        """Low-level full-state setpoint (world frame): position, velocity and acceleration
        feed-forward, level attitude at heading ``yaw_rad`` (sent as the quaternion, zero body
        rates). The firmware's PID controller tracks the position only; the Mellinger (and
        Lee, Brescianini) controllers use the feed-forward terms too."""
        half = 0.5 * yaw_rad
        orientation = (0.0, 0.0, math.sin(half), math.cos(half))
        self._require_cf().commander.send_full_state_setpoint(
            position_m, velocity_mps, acceleration_mps2, orientation, 0.0, 0.0, 0.0
        )

    def try_send_full_state_setpoint(
        self,
        position_m: tuple[float, float, float],
        velocity_mps: tuple[float, float, float],
        acceleration_mps2: tuple[float, float, float],
        yaw_rad: float,
    ) -> bool:
        """:meth:`send_full_state_setpoint`, only if it cannot block; False: nothing was sent.

        cflib's ``send_packet`` may wait up to 2 s (a radio's one-packet queue is full while
        its previous packet has no ACK). This hands the same packet to the driver directly,
        and only where that returns at once: the UDP driver sends at once, a radio driver
        (``radio://``, ``simradio://``) takes it if its queue has room. Other drivers: False."""
        cf = self._cf
        driver = cf.link if cf is not None else None
        if driver is None:
            return False
        pk = full_state_packet(position_m, velocity_mps, acceleration_mps2, yaw_rad)
        if type(driver) is UdpDriver:
            driver.send_packet(pk)
            return True
        if isinstance(driver, RadioDriver | SimRadioDriver):
            try:
                driver.out_queue.put_nowait(pk)
            except queue.Full:
                return False
            return True
        return False

    def notify_setpoint_stop(self, remain_valid_ms: int = 0) -> None:
        """Hand control back to the high-level commander; send a high-level land (or go_to) at
        once, or the firmware's idle high-level commander switches the motors off."""
        self._require_cf().commander.send_notify_setpoint_stop(remain_valid_ms)

    def stop_motors(self) -> None:
        """Motors off now (high-level stop and a generic stop setpoint): the drone falls."""
        cf = self._require_cf()
        cf.high_level_commander.stop()
        cf.commander.send_stop_setpoint()

    def emergency_stop(self) -> None:
        """Supervisor emergency stop (port 9): motors off, drone locked until rebooted."""
        self._require_cf().supervisor.send_emergency_stop()

    def emergency_keepalive(self) -> None:
        """Ping the firmware's emergency-stop watchdog. After the first ping the drone stops its
        motors unless the next one arrives within 1 s: send it at >= 2 Hz, or never."""
        self._require_cf().supervisor.send_emergency_stop_watchdog()


@functools.lru_cache(maxsize=256)
def level_quaternion(yaw_rad: float) -> int:
    """cflib's compressed quaternion of a level attitude at ``yaw_rad``, remembered: the
    runner holds each UAV's yaw, so every setpoint asks for the same few values, and cflib's
    ``compress_quaternion`` (numpy on four numbers) took over a quarter of each send in a link
    worker (``py-spy record --gil`` of a worker during ``rrtapf fly tests/missions/
    table3-short.yaml --sim``, 2026-12-18)."""
    half = 0.5 * yaw_rad
    return compress_quaternion((0.0, 0.0, math.sin(half), math.cos(half)))


def full_state_packet(
    position_m: tuple[float, float, float],
    velocity_mps: tuple[float, float, float],
    acceleration_mps2: tuple[float, float, float],
    yaw_rad: float,
) -> CRTPPacket:
    """The packet cflib's ``Commander.send_full_state_setpoint`` sends (generic commander
    type 6: mm, mm/s, mm/s^2 as int16, the compressed quaternion of a level attitude at
    ``yaw_rad``, zero body rates); tests/link compare the two byte for byte."""

    def mm(vector: tuple[float, float, float]) -> tuple[int, int, int]:
        return int(vector[0] * 1000), int(vector[1] * 1000), int(vector[2] * 1000)

    quaternion = level_quaternion(yaw_rad)
    pk = CRTPPacket()
    pk.port = CRTPPort.COMMANDER_GENERIC
    pk.channel = SET_SETPOINT_CHANNEL
    pk.data = struct.pack(
        "<BhhhhhhhhhIhhh",
        TYPE_FULL_STATE,
        *mm(position_m),
        *mm(velocity_mps),
        *mm(acceleration_mps2),
        quaternion,
        0,
        0,
        0,
    )
    return pk
