"""One simulated Crazyflie's firmware: CRTP dispatch (link, platform, log, param, memory,
commander, high-level commander, localization, supervisor), the commander priorities, the
setpoint and emergency-stop watchdogs, and the supervisor state (crtp-firmware-side.md).

Replies go through ``reply(data)``; streams (log data) through ``stream(data)``; the server
decides about loss, latency and link drops.  Time is passed in (seconds since boot).
"""

from __future__ import annotations

import math
import struct
from collections import deque
from collections.abc import Callable

from rrtapf_flight.sim.battery import Battery
from rrtapf_flight.sim.dynamics import MODE_ACC, MODE_POS, MODE_VEL, YAW_ABS, YAW_RATE, World
from rrtapf_flight.sim.highlevel import high_level_command
from rrtapf_flight.sim.logblocks import LogBlocks
from rrtapf_flight.sim.memory import MemoryTable
from rrtapf_flight.sim.models import FEEDFORWARD_CONTROLLERS
from rrtapf_flight.sim.params import ParamTable
from rrtapf_flight.sim.planner import Planner
from rrtapf_flight.sim.power import NonVolatile
from rrtapf_flight.sim.setpoints import STOP, Setpoint, decode_generic, decode_rpyt
from rrtapf_flight.sim.toc import (
    LOG_CRC,
    LOG_VARS,
    PARAM_CRC,
    PARAM_IDS,
    PARAMS,
    toc_item,
)

PROTOCOL_VERSION = 12
LINK_SOURCE = b"Bitcraze Crazyflie" + bytes(12)
WATCHDOG_LEVEL_S = 0.5
WATCHDOG_SHUTDOWN_S = 2.0
ESTOP_WATCHDOG_S = 1.0
FLYING_HYSTERESIS_S = 2.0
PREFLIGHT_TIMEOUT_S = 30.0
"""supervisor.c: armed and ready this long without flying, a drone that requires arming is
disarmed again."""
KALMAN_INIT_VAR = 0.1
KALMAN_SETTLED_POS_VAR = 1e-4
KALMAN_SETTLED_VEL_VAR = 2e-4
KALMAN_TAU_S = 0.1
KALMAN_LOST_GROWTH_PER_S = 0.02
SETPOINT_ARRIVALS_KEPT = 15_000
"""Arrival times of low-level setpoints kept per drone (5 minutes at 50 Hz)."""

Schedule = Callable[[float, Callable[[float], None]], None]


class SimDrone:
    """Firmware state of drone ``index`` of ``world``."""

    def __init__(
        self,
        index: int,
        world: World,
        battery: Battery,
        schedule: Schedule,
        reply: Callable[[bytes], None],
        stream: Callable[[bytes], None],
        require_arming: bool = False,
        nonvolatile: NonVolatile | None = None,
        boot_s: float = 0.0,
    ) -> None:
        self.index = index
        self.nonvolatile = nonvolatile or NonVolatile()
        """What survives a reboot (stored parameters, persisted Lighthouse data)."""
        self.powered = True
        self.world = world
        self.est_pos = world.est_pos[index]
        self.est_vel = world.est_vel[index]
        self.acc = world.acc[index]
        self.battery = battery
        self._schedule = schedule
        self._reply = reply
        self.logs = LogBlocks(self, schedule, stream)
        self.params = ParamTable(reply, self._param_written, self.nonvolatile.params)
        for k, word in enumerate((0x00330025, 0x33375118, 0x3030 + index)):
            self.params.values[PARAM_IDS[("cpu", f"id{k}")]] = word  # the STM32's unique id
        world.feedforward[index] = int(self.param("stabilizer", "controller")) in (
            FEEDFORWARD_CONTROLLERS
        )  # a boot starts with the build's controller
        self.planner = Planner()
        self.memory = MemoryTable(self.nonvolatile)
        self.trajectory_definitions: dict[int, tuple[int, int, int]] = {}
        """Trajectory id -> (type, offset, pieces), from DEFINE_TRAJECTORY."""
        self.setpoint: Setpoint = STOP
        self.priority = 0
        self.setpoint_time_s = 0.0
        self.level_out = False
        self.require_arming = require_arming
        """A build with ``CONFIG_MOTORS_REQUIRE_ARMING`` (Bolt, brushless): no auto-arming, an
        arming request is needed before every flight (landing disarms)."""
        self.armed = not require_arming
        self._armed_s = 0.0
        self._was_flying = False
        self.locked = False
        self.motors_on = False
        self._motors_last_on_s = -math.inf
        self._estop_ping_s: float | None = None
        self._thrust_unlocked = False
        self._kalman_reset_s = -math.inf if boot_s <= 0.0 else boot_s
        self._lighthouse_lost_s: float | None = None
        self.ext_pose = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        self.now_s = 0.0
        self.arrived_s = 0.0
        """When the packet being handled reached the drone (see :meth:`handle`)."""
        self.setpoints_received = 0
        self.setpoint_arrivals: deque[float] = deque(maxlen=SETPOINT_ARRIVALS_KEPT)
        self.events: list[tuple[float, str]] = []
        """(time, what) of notable firmware events: crash, lock, emergency stop, ..."""

    # ---- state read by log variables -------------------------------------------------------
    @property
    def lighthouse_ok(self) -> bool:
        return bool(self.world.lighthouse_ok[self.index])

    @property
    def crashed(self) -> bool:
        return bool(self.world.crashed[self.index])

    def set_lighthouse(self, ok: bool, now_s: float) -> None:
        if ok == self.lighthouse_ok:
            return
        self.world.lighthouse_ok[self.index] = ok
        self._lighthouse_lost_s = None if ok else now_s

    def kalman_variance(self, position: bool) -> float:
        settled = KALMAN_SETTLED_POS_VAR if position else KALMAN_SETTLED_VEL_VAR
        var = settled + (KALMAN_INIT_VAR - settled) * math.exp(
            -(self.now_s - self._kalman_reset_s) / KALMAN_TAU_S
        )
        if self._lighthouse_lost_s is not None:
            var += KALMAN_LOST_GROWTH_PER_S * (self.now_s - self._lighthouse_lost_s)
        return var

    def is_flying(self) -> bool:
        return (
            not self.locked
            and not self.crashed
            and self.now_s - self._motors_last_on_s < FLYING_HYSTERESIS_S
        )

    def can_fly(self) -> bool:
        return self.armed and not self.locked and not self.crashed

    def supervisor_bits(self) -> int:
        bits = 0 if self.require_arming else 0x0004
        if not self.armed and not self.locked and not self.crashed:
            bits |= 0x0001
        if self.armed and not self.locked:
            bits |= 0x0002
        if self.can_fly():
            bits |= 0x0008
        if self.is_flying():
            bits |= 0x0010
        if self.crashed:
            bits |= 0x0020 | 0x0080
        if self.locked:
            bits |= 0x0040
        if self.planner.active():
            bits |= 0x0100
        if self.planner.trajectory_finished:
            bits |= 0x0200
        return bits

    def param(self, group: str, name: str) -> float:
        return self.params.get(group, name)

    # ---- safety ----------------------------------------------------------------------------
    def emergency_stop(self, why: str) -> None:
        if not self.locked:
            self.events.append((self.now_s, f"emergency stop ({why})"))
        self._lock()

    def _lock(self) -> None:
        self.locked = True
        self.planner.stop()

    def power_off(self) -> None:
        """The STM32 loses power: motors stop, log blocks end, nothing more is answered."""
        self.powered = False
        self.logs.reset()
        self.planner.stop()
        self.setpoint = STOP
        self.motors_on = False
        self.world.motors_on[self.index] = False

    def on_crash(self) -> None:
        self.events.append((self.now_s, "crash"))
        self.planner.stop()

    # ---- periodic --------------------------------------------------------------------------
    def tick(self, now_s: float, dt_s: float) -> None:
        """Commander, HL planner, watchdogs and supervisor; writes the world's references."""
        self.now_s = now_s
        if not self.powered:
            self.world.motors_on[self.index] = False
            return
        if self._estop_ping_s is not None and now_s - self._estop_ping_s > ESTOP_WATCHDOG_S:
            self._estop_ping_s = None
            self.emergency_stop("watchdog")
        if self.can_fly():
            if not self.planner.active():
                self.planner.set_from_estimate(
                    self.est_pos, float(self.world.yaw[self.index]), self.est_vel
                )
            out = self.planner.tick(now_s)
            if out is None:
                self._offer(STOP, 1, now_s)
            else:
                pos, vel, acc = out
                self._offer(
                    Setpoint(
                        True,
                        MODE_POS,
                        MODE_POS,
                        tuple(pos[:3]),
                        tuple(vel[:3]),
                        tuple(acc[:3]),
                        YAW_ABS,
                        float(pos[3]),
                        float(vel[3]),
                    ),
                    1,
                    now_s,
                )
        self.level_out = False
        if self.priority >= 2 and self.setpoint.motors and self.is_flying():
            age = now_s - self.setpoint_time_s
            if age > WATCHDOG_SHUTDOWN_S:
                self.events.append((now_s, "setpoint watchdog: motors off, locked"))
                self._lock()
            elif age > WATCHDOG_LEVEL_S:
                self.level_out = True
        self._apply_controls()
        if self.motors_on:
            self._motors_last_on_s = now_s
        self._update_arming(now_s)
        self.battery.update(dt_s, self.motors_on)

    def _update_arming(self, now_s: float) -> None:
        """supervisor.c: Landed -> Reset disarms (an auto-arming build re-arms at once); a drone
        armed by request that does not fly within ``PREFLIGHT_TIMEOUT_S`` is disarmed."""
        flying = self.is_flying()
        if not self.require_arming:
            self._was_flying = flying
            return
        if self._was_flying and not flying and self.armed:
            self.armed = False
            self.events.append((now_s, "landed: disarmed"))
        elif (
            self.armed
            and not flying
            and not self._was_flying
            and now_s - self._armed_s > PREFLIGHT_TIMEOUT_S
        ):
            self.armed = False
            self.events.append((now_s, "preflight timeout: disarmed"))
        self._was_flying = flying

    def _offer(self, sp: Setpoint, priority: int, now_s: float) -> None:
        """commander.c: accept iff priority >= the current one; > 1 stops the HL planner."""
        if priority < self.priority:
            return
        self.setpoint = sp
        self.priority = priority
        self.setpoint_time_s = now_s
        if priority > 1:
            self.planner.stop()

    def _apply_controls(self) -> None:
        w, i, sp = self.world, self.index, self.setpoint
        on = sp.motors and self.can_fly()
        self.motors_on = on
        w.motors_on[i] = on
        if not on:
            return
        yaw = float(w.yaw[i])
        vel, acc = sp.vel, sp.acc
        if sp.body_frame:
            c, s = math.cos(yaw), math.sin(yaw)
            vel = (c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2])
            acc = (c * acc[0] - s * acc[1], s * acc[0] + c * acc[1], acc[2])
        w.mode_xy[i], w.mode_z[i] = sp.mode_xy, sp.mode_z
        w.ref_pos[i] = sp.pos
        w.ref_vel[i] = vel
        w.ref_acc[i] = acc
        w.yaw_mode[i], w.ref_yaw[i], w.ref_yaw_rate[i] = sp.yaw_mode, sp.yaw_rad, sp.yaw_rate_radps
        if sp.mode_xy != MODE_POS:
            w.ref_pos[i, :2] = self.est_pos[:2]
        if sp.mode_z != MODE_POS:
            w.ref_pos[i, 2] = self.est_pos[2]
        if self.level_out:
            w.mode_xy[i] = MODE_ACC
            w.ref_acc[i, :2] = 0.0
            w.ref_vel[i] = 0.0
            if sp.mode_z != MODE_POS:
                w.mode_z[i] = MODE_VEL
            w.yaw_mode[i], w.ref_yaw_rate[i] = YAW_RATE, 0.0

    # ---- CRTP dispatch ---------------------------------------------------------------------
    def handle(self, data: bytes, now_s: float, arrived_s: float | None = None) -> None:
        """Handle one packet from the client (header + payload) at ``now_s``; it reached the
        drone at ``arrived_s`` (None: now), which low-level setpoints record."""
        if not self.powered:
            return
        self.now_s = now_s
        self.arrived_s = now_s if arrived_s is None else arrived_s
        header, payload = data[0], data[1:]
        port, channel = header >> 4, header & 0x03
        handler = _PORTS.get(port)
        if handler is not None:
            handler(self, header, channel, payload, now_s)

    def _link(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if channel == 0:
            delay_ms = self.param("crtpsrv", "echoDelay")
            pkt = bytes((header,)) + payload
            if delay_ms > 0:
                self._schedule(now_s + delay_ms / 1000.0, lambda _t: self._reply(pkt))
            else:
                self._reply(pkt)
        elif channel == 1:
            self._reply(b"\xfd" + LINK_SOURCE)

    def _platform(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if not payload:
            return
        cmd = payload[0]
        h = bytes((header,))
        if channel == 1:
            if cmd == 0:
                self._reply(h + struct.pack("<Bi", 0, PROTOCOL_VERSION))
            elif cmd == 1:
                self._reply(h + b"\x01rrtapf-sim")
            elif cmd == 2:
                self._reply(h + b"\x02CF21")
        elif channel == 0:
            if cmd == 1 and len(payload) >= 2:
                self._reply(h + bytes((1, *self._arm(bool(payload[1])))))
            elif cmd == 2:
                self._reply(h + bytes((2, *self._recover())))
            elif cmd == 3:
                self._reply(h)

    def _arm(self, do_arm: bool) -> tuple[int, int]:
        """supervisorRequestArming: success if already in the requested state; arming only
        while the pre-flight checks pass (not locked, not crashed); disarming always."""
        if not do_arm:
            self.armed = False
            return 1, 0
        if self.armed:
            return 1, 1
        if self.locked or self.crashed:
            return 0, int(self.armed)
        self.armed = True
        self._armed_s = self.now_s
        return 1, 1

    def _recover(self) -> tuple[int, int]:
        """Crash recovery: succeeds once the crashed drone lies on the floor."""
        if not self.crashed:
            return 1, 1
        if float(self.world.pos[self.index, 2]) <= 0.01:
            self.world.crashed[self.index] = False
            self.events.append((self.now_s, "crash recovered"))
            return 1, 1
        return 0, 0

    def _log(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if not payload:
            return
        if channel == 0:
            self._toc(
                0x50,
                payload,
                LOG_CRC,
                [(v.type_code, v.group, v.name) for v in LOG_VARS],
                extra=bytes((16, 128)),
            )
        elif channel == 1:
            self._reply(bytes((header,)) + self.logs.control(payload, now_s))

    def _toc(
        self,
        header: int,
        payload: bytes,
        crc: int,
        items: list[tuple[int, str, str]],
        extra: bytes = b"",
    ) -> None:
        cmd = payload[0]
        if cmd == 0x03:
            self._reply(bytes((header,)) + struct.pack("<BHI", 3, len(items), crc) + extra)
        elif cmd == 0x02 and len(payload) >= 3:
            item_id = struct.unpack_from("<H", payload, 1)[0]
            if item_id < len(items):
                self._reply(bytes((header,)) + toc_item(item_id, *items[item_id]))

    def _param(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if not payload:
            return
        if channel == 0:
            self._toc(0x20, payload, PARAM_CRC, [(p.type_byte, p.group, p.name) for p in PARAMS])
        else:
            self.params.handle(header, channel, payload)

    def _param_written(self, group: str, name: str, value: float) -> None:
        """Effects of parameter writes."""
        if (group, name) == ("kalman", "resetEstimation") and value:
            self._kalman_reset_s = self.now_s
            if self.lighthouse_ok:
                self.world.est_offset[self.index] = 0.0
                self.world.est_offset_vel[self.index] = 0.0
        elif (group, name) == ("stabilizer", "stop") and value:
            self.emergency_stop("stabilizer.stop")
        elif (group, name) == ("memTst", "resetW") and value:
            self.memory.tester.write_errors = 0
        elif (group, name) == ("stabilizer", "controller"):
            self.world.feedforward[self.index] = int(value) in FEEDFORWARD_CONTROLLERS

    def _mem(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        reply = self.memory.handle(channel, payload)
        if reply is not None:
            self._reply(reply)

    def _count_setpoint(self) -> None:
        self.setpoints_received += 1
        self.setpoint_arrivals.append(self.arrived_s)

    def _commander_rpyt(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        sp = decode_rpyt(payload)
        if sp is None:
            return
        self._count_setpoint()
        if not sp.motors:
            self._thrust_unlocked = True
        elif not self._thrust_unlocked:
            sp = STOP
        self._offer(sp, 2, now_s)

    def _commander_generic(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if channel == 0:
            sp = decode_generic(payload)
            if sp is not None:
                self._count_setpoint()
                self._offer(sp, 2, now_s)
        elif channel == 1 and payload and payload[0] == 0:
            self.planner.set_from_estimate(
                self.est_pos, float(self.world.yaw[self.index]), self.est_vel
            )
            self.priority = 1

    def _high_level(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if not payload:
            return
        ret = high_level_command(self, payload, now_s)
        self._reply(bytes((header,)) + bytes((payload[0], *(payload[1:3].ljust(2, b"\x00")), ret)))

    def _localization(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if channel == 0 and len(payload) >= 12:
            self.ext_pose[0:3] = struct.unpack_from("<fff", payload)
        elif channel == 1 and payload:
            cmd = payload[0]
            if cmd == 8 and len(payload) >= 29:
                self.ext_pose[:] = struct.unpack_from("<7f", payload, 1)
            elif cmd == 3:
                self.emergency_stop("localization port")
            elif cmd == 4:
                self._estop_ping_s = now_s
            elif cmd == 11 and len(payload) >= 5:
                geo_mask, calib_mask = struct.unpack_from("<HH", payload, 1)
                self.memory.lighthouse.persist(geo_mask, calib_mask)
                self._reply(bytes((header,)) + b"\x0b\x01")

    def _supervisor(self, header: int, channel: int, payload: bytes, now_s: float) -> None:
        if not payload:
            return
        cmd = payload[0]
        if channel == 0:
            bits = self.supervisor_bits()
            if cmd == 0x0C:
                self._reply(b"\x90" + struct.pack("<BH", 0x8C, bits))
            elif 0x01 <= cmd <= 0x0B:
                self._reply(b"\x90" + bytes((0x80 | cmd, (bits >> (cmd - 1)) & 1)))
        elif channel == 1:
            if cmd == 0x01 and len(payload) >= 2:
                self._reply(b"\x91" + bytes((0x81, *self._arm(bool(payload[1])))))
            elif cmd == 0x02:
                self._reply(b"\x91" + bytes((0x82, *self._recover())))
            elif cmd == 0x03:
                self.emergency_stop("supervisor port")
            elif cmd == 0x04:
                self._estop_ping_s = now_s


_PORTS = {
    15: SimDrone._link,
    13: SimDrone._platform,
    5: SimDrone._log,
    2: SimDrone._param,
    4: SimDrone._mem,
    3: SimDrone._commander_rpyt,
    7: SimDrone._commander_generic,
    8: SimDrone._high_level,
    6: SimDrone._localization,
    9: SimDrone._supervisor,
}
