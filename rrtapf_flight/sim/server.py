"""The simulator server: N simulated Crazyflies on consecutive UDP ports, served by one thread.

One selector waits on every drone's socket; the same thread steps the physics at a fixed rate
and runs a timer heap (log blocks, delayed packets).  Faults are applied here, at the link.
"""

from __future__ import annotations

import heapq
import ipaddress
import logging
import math
import random
import selectors
import socket
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.errors import LinkError, UsageError
from rrtapf_flight.mission.motion import STILL
from rrtapf_flight.sim import arrival
from rrtapf_flight.sim.battery import Battery
from rrtapf_flight.sim.dynamics import World
from rrtapf_flight.sim.faults import (
    Fault,
    Latency,
    LighthouseLoss,
    LinkDrop,
    LowBattery,
    PacketLoss,
    Push,
)
from rrtapf_flight.sim.firmware import SimDrone
from rrtapf_flight.sim.models import ClosedLoop, ObstacleModel
from rrtapf_flight.sim.power import ON, UNPOWERED, nrf_command
from rrtapf_flight.sim.specs import (
    CylinderSpec,
    DroneTruth,
    DynamicsParams,
    EstimateParams,
    SimDroneSpec,
)

LOG = logging.getLogger(__name__)
DEFAULT_BASE_PORT = 19850
PHYSICS_RATE_HZ = 200.0
"""The closed loop's step. Not 100 Hz, the PID position controller's rate (``POSITION_RATE``):
the runner flies the Mellinger controller, which runs whole at ``ATTITUDE_RATE`` (500 Hz), and
at 100 Hz five of 20 dynamic-swarm flights ended with a UAV struck by a moving obstacle, against
none at 200 Hz (docs/architecture.md, section 6)."""
NULL_PROBE = b"\xff"
RADIO_FRAME = 0xA3
"""First byte of a ``simradio://`` uplink frame (rrtapf_flight.link.simradio.FRAME)."""


def mission_world(mission: Any) -> tuple[list[SimDroneSpec], list[CylinderSpec]]:
    """The simulated drones and cylinders of a mission: a drone on the floor below each UAV's
    start, then one carried drone per tracked obstacle (at its centre, at the obstacle's
    height or 1 m, by its ``motion`` script; standing still without one), each carrying its
    cylinder."""
    drones = [SimDroneSpec(start_m=tuple(u.start_m)) for u in mission.uavs]
    obstacles = []
    for o in mission.obstacles:
        carrier = None
        if o.tracked is not None:
            carrier = len(drones)
            z = min(o.height_m, 1.0) if o.height_m is not None else 1.0
            drones.append(
                SimDroneSpec(
                    start_m=(*o.center_m, z), carried=o.motion or STILL, carried_radius_m=o.radius_m
                )
            )
        obstacles.append(
            CylinderSpec(
                center_m=tuple(o.center_m),
                radius_m=o.radius_m,
                height_m=o.height_m,
                carried_by=carrier,
            )
        )
    return drones, obstacles


def _stream_of(data: bytes) -> str | None:
    """Which stream an incoming packet belongs to (None: a command or a request)."""
    port, channel = data[0] >> 4, data[0] & 0x03
    if port == 3 or (port == 7 and channel == 0):
        return "setpoint"
    if port == 6 and (channel in (0, 2) or (channel == 1 and data[1:2] == b"\x08")):
        return "setpoint"
    if port == 15 and channel == 0:
        return "ping"
    return None


ACK_DELAYS_KEPT = 50_000
"""Acknowledgement delays kept per drone (a few minutes of a radio link's frames)."""


def _in_window(windows: list[tuple[float, float]], t_s: float) -> bool:
    return any(start <= t_s < end for start, end in windows)


class _Endpoint:
    """One drone's socket, its client's address and its link faults."""

    def __init__(self, index: int, sock: socket.socket, seed: int) -> None:
        self.index = index
        self.sock = sock
        self.port = sock.getsockname()[1]
        self.client: Any = None
        self.loss: PacketLoss | None = None
        self.latency_s = 0.0
        self.drops: list[tuple[float, float]] = []
        self.lighthouse_losses: list[tuple[float, float]] = []
        self.link_up = True
        self.rng = random.Random(seed)
        self.radio_seq: int | None = None
        """Sequence bit of the last ``simradio://`` frame handled (None: none yet)."""
        self.ack_delays_s: deque[tuple[float, float]] = deque(maxlen=ACK_DELAYS_KEPT)
        """(arrival, delay to its acknowledgement) of each acknowledged ``simradio://`` frame
        with a kernel receive time (this thread's wake-up delay: a Crazyflie's radio
        acknowledges in hardware)."""
        self.stamped = arrival.enable(sock)
        """The kernel stamps this socket's datagrams with their receive time."""
        self.packets_in = 0
        self.packets_out = 0
        self.dropped = 0
        self.power = ON
        """ON, or STM_POWERED_OFF / UNPOWERED after an nRF power command (power.py)."""

    def lose(self, stream: str | None) -> bool:
        if stream is None or self.loss is None or stream not in self.loss.streams:
            return False
        if self.rng.random() < self.loss.probability:
            self.dropped += 1
            return True
        return False


class SimServer:
    """N simulated Crazyflies; see the package docstring for the API and the fault model."""

    def __init__(
        self,
        drones: Iterable[SimDroneSpec],
        obstacles: Iterable[CylinderSpec] = (),
        host: str = "127.0.0.1",
        base_port: int | None = None,
        *,
        allow_remote: bool = False,
        seed: int = 0,
        dynamics: DynamicsParams | None = None,
        estimate: EstimateParams | None = None,
        physics_rate_hz: float = PHYSICS_RATE_HZ,
        closed_loop: ClosedLoop | None = None,
        obstacle_model: ObstacleModel | None = None,
        require_arming: bool = False,
    ) -> None:
        self.specs = list(drones)
        if not self.specs:
            raise UsageError("the simulator needs at least one drone")
        self.obstacles = list(obstacles)
        self.host = host
        self.base_port = base_port
        if not allow_remote and not _is_loopback(host):
            raise UsageError(
                f"refusing to bind {host}: not a loopback address "
                "(pass allow_remote=True / --allow-remote to expose the simulator)"
            )
        self.seed = seed
        self.require_arming = require_arming
        self.dt_s = 1.0 / physics_rate_hz
        self.world = World(
            self.specs,
            self.obstacles,
            dynamics or DynamicsParams(),
            estimate or EstimateParams(),
            self.dt_s,
            np.random.default_rng(seed),
            closed_loop,
            obstacle_model,
        )
        self._lock = threading.RLock()
        self._heap: list[tuple[float, int, Callable[[float], None]]] = []
        self._seq = 0
        self._endpoints: list[_Endpoint] = []
        self.drones: list[SimDrone] = []
        self._thread: threading.Thread | None = None
        self._running = False
        self._t0 = 0.0
        self._sel: selectors.BaseSelector | None = None
        self._wake_r: socket.socket | None = None
        self._wake_w: socket.socket | None = None
        self.physics_steps = 0
        self.internal_errors = 0
        self._motion_t0: float | None = None
        self._next_physics_s = 0.0
        """When the next physics step is due (simulator time)."""

    @classmethod
    def from_mission(cls, mission: Any, base_port: int | None = None, **opts: Any) -> SimServer:
        """:func:`mission_world`: the UAVs, then the tracked obstacles' carried drones."""
        drones, obstacles = mission_world(mission)
        return cls(drones, obstacles, base_port=base_port, **opts)

    # ---- lifetime --------------------------------------------------------------------------
    def start(self) -> SimServer:
        socks = self._bind()
        self._sel = selectors.DefaultSelector()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._sel.register(self._wake_r, selectors.EVENT_READ, None)
        self._t0 = time.monotonic()
        self._wall_minus_sim_s = arrival.minus_monotonic_s(time.time) + self._t0
        """Converts the kernel's receive times (``time.time``'s clock) to the simulator's."""
        for i, sock in enumerate(socks):
            ep = _Endpoint(i, sock, self.seed * 1000 + i)
            self._endpoints.append(ep)
            self.drones.append(self._firmware(ep, Battery(open_v=self.specs[i].battery_v)))
            self._sel.register(sock, selectors.EVENT_READ, ep)
        self._running = True
        self._thread = threading.Thread(target=self._run, name="rrtapf-sim", daemon=True)
        self._thread.start()
        return self

    def _firmware(
        self, ep: _Endpoint, battery: Battery, old: SimDrone | None = None, now_s: float = 0.0
    ) -> SimDrone:
        """Drone ``ep.index``'s flight firmware, fresh from a boot (keeping ``old``'s
        non-volatile memory, battery and event history)."""
        drone = SimDrone(
            ep.index,
            self.world,
            battery,
            self._schedule,
            reply=lambda d: self._send(ep, d, None),
            stream=lambda d: self._send(ep, d, "log"),
            require_arming=self.require_arming,
            nonvolatile=old.nonvolatile if old is not None else None,
            boot_s=now_s,
        )
        if old is not None:
            drone.events = old.events
            drone.events.append((now_s, "boot"))
            self.world.crashed[ep.index] = False  # the supervisor's state is RAM
            if self.world.return_to_start(ep.index):
                drone.events.append((now_s, "back on its start pad"))
        return drone

    def _power_command(self, ep: _Endpoint, data: bytes, addr: Any) -> bool:
        """An nRF power / reboot command (power.py): answered to its sender; False if the
        datagram is not one."""
        command = nrf_command(data)
        if command is None:
            return False
        _sendto(ep.sock, command.reply, addr)
        drone = self.drones[ep.index]
        if command.action == "power-on" and ep.power == ON:
            return True  # the nRF leaves a running STM32 alone
        if command.action in ("boot", "power-on"):
            drone.power_off()
            self.drones[ep.index] = self._firmware(ep, drone.battery, drone, self.time_s())
            ep.power = ON
        elif command.action is not None:
            drone.power_off()
            drone.events.append((self.time_s(), f"power: {command.action}"))
            ep.power = command.action
        return True

    def stop(self) -> None:
        if self._thread is None:
            return
        self._running = False
        if self._wake_w is not None:
            self._wake_w.send(b"x")
        self._thread.join(timeout=5.0)
        self._thread = None
        if self._sel is not None:
            self._sel.close()
        for ep in self._endpoints:
            ep.sock.close()
        for s in (self._wake_r, self._wake_w):
            if s is not None:
                s.close()

    def __enter__(self) -> SimServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _bind(self) -> list[socket.socket]:
        n = len(self.specs)
        if self.base_port is not None:
            socks = _bind_range(self.host, self.base_port, n)
            if isinstance(socks, OSError):
                raise LinkError(
                    f"cannot bind UDP {self.host}:{self.base_port}.."
                    f"{self.base_port + n - 1}: {socks.strerror or socks}"
                )
            return socks
        rng = random.Random()
        first, last = AUTOMATIC_PORTS
        # outside the clients' range first; then anywhere (no room there, or all of it taken)
        for bases in (automatic_bases(n), range(first, last - n + 2)):
            for _ in range(100 if len(bases) else 0):
                base = bases[rng.randrange(len(bases))]
                socks = _bind_range(self.host, base, n)
                if not isinstance(socks, OSError):
                    self.base_port = base
                    return socks
        low, high = client_port_range()
        raise LinkError(
            f"found no {n} free consecutive UDP ports on {self.host} "
            f"(tried outside the clients' range {low}-{high} first)"
        )

    # ---- public side channel ---------------------------------------------------------------
    @property
    def uris(self) -> list[str]:
        """Drone i's URI (known before ``start()`` only when ``base_port`` was given)."""
        if not self._endpoints and self.base_port is not None:
            return [f"udp://{self.host}:{self.base_port + i}" for i in range(len(self.specs))]
        return [f"udp://{self.host}:{ep.port}" for ep in self._endpoints]

    def time_s(self) -> float:
        return time.monotonic() - self._t0

    def ground_truth(self) -> list[DroneTruth]:
        """True state of every drone (the simulator's side channel; never sent over CRTP)."""
        with self._lock:
            w, t = self.world, self.time_s()
            return [
                DroneTruth(
                    time_s=t,
                    position_m=tuple(map(float, w.pos[i])),
                    velocity_mps=tuple(map(float, w.vel[i])),
                    yaw_rad=float(w.yaw[i]),
                    crashed=bool(w.crashed[i]),
                    flying=bool(d.motors_on or w.pos[i, 2] > 0.005),
                    locked=d.locked,
                    battery_v=d.battery.voltage_v(d.motors_on),
                    estimate_m=tuple(map(float, w.est_pos[i])),
                )
                for i, d in enumerate(self.drones)
            ]

    def start_motion(self) -> None:
        """Start the carry scripts (until now every carried drone waits at its start)."""
        with self._lock:
            if self._motion_t0 is None:
                self._motion_t0 = self.time_s()

    def obstacle_truth(self) -> list[tuple[float, float]]:
        """The centre of every obstacle now (moving ones where their carriers are)."""
        with self._lock:
            centers = getattr(self.world.obstacles, "xy", np.zeros((len(self.obstacles), 2)))
            return [(float(x), float(y)) for x, y in centers]

    def events(self, index: int) -> list[tuple[float, str]]:
        """Firmware events of drone ``index`` (crash, emergency stop, watchdog lock, ...)."""
        with self._lock:
            return list(self.drones[index].events)

    def client_of(self, index: int) -> Any:
        """The address drone ``index`` answers: the last one that sent it a packet (None
        before any)."""
        with self._lock:
            return self._endpoints[index].client

    def stats(self) -> list[dict[str, int]]:
        with self._lock:
            return [
                {
                    "log_packets_sent": d.logs.packets_sent,
                    "setpoints_received": d.setpoints_received,
                    "packets_in": ep.packets_in,
                    "packets_out": ep.packets_out,
                    "packets_dropped": ep.dropped,
                }
                for d, ep in zip(self.drones, self._endpoints, strict=True)
            ]

    def setpoint_arrivals(self, index: int) -> list[float]:
        """When each low-level setpoint drone ``index`` received reached it, on :meth:`time_s`'s
        clock: the kernel's receive time of its datagram where it has one (``arrival``), so
        without the simulator's own wake-up delay; the last ``SETPOINT_ARRIVALS_KEPT``."""
        with self._lock:
            return list(self.drones[index].setpoint_arrivals)

    def radio_ack_delays_s(self, index: int) -> list[tuple[float, float]]:
        """(arrival on :meth:`time_s`'s clock, seconds until its acknowledgement) of each of
        drone ``index``'s last ``ACK_DELAYS_KEPT`` acknowledged ``simradio://`` frames that the
        kernel stamped: the simulator's share of the time a radio client waits before it sends
        that link's next packet."""
        with self._lock:
            return list(self._endpoints[index].ack_delays_s)

    def cpu_time_s(self) -> float:
        """CPU time used so far by the simulator thread."""
        if self._thread is None or self._thread.ident is None:
            return 0.0
        return time.clock_gettime(time.pthread_getcpuclockid(self._thread.ident))

    def inject(self, index: int, fault: Fault) -> None:
        """Inject ``fault`` into drone ``index`` (see :mod:`rrtapf_flight.sim.faults`)."""
        with self._lock:
            ep, drone, now = self._endpoints[index], self.drones[index], self.time_s()
            if isinstance(fault, PacketLoss):
                ep.loss = fault
            elif isinstance(fault, Latency):
                ep.latency_s = fault.delay_s
            elif isinstance(fault, LinkDrop | LighthouseLoss):
                # "now" for the physics steps still to come: a step due before now that has
                # not run yet (the loop was late) would otherwise undo an immediate drop
                start = min(now, self._next_physics_s) if fault.at_s is None else fault.at_s
                end = math.inf if fault.duration_s is None else start + fault.duration_s
                target = ep.drops if isinstance(fault, LinkDrop) else ep.lighthouse_losses
                target.append((start, end))
                if isinstance(fault, LinkDrop) and start <= now < end:
                    ep.link_up = False  # at once, not at the next physics step
            elif isinstance(fault, LowBattery):
                drone.battery.open_v = fault.voltage_v
            elif isinstance(fault, Push):
                self.world.vel[index, :2] += fault.speed_mps * self._push_direction(index)
                drone.events.append((now, f"pushed at {fault.speed_mps:g} m/s"))
            else:
                raise TypeError(f"not a fault: {fault!r}")

    def _push_direction(self, index: int) -> np.ndarray:
        """Unit vector from drone ``index`` towards the nearest other flown drone (+x if alone;
        a tracked obstacle's carried drone does not count)."""
        pos = self.world.pos[:, :2]
        others = np.array(
            [k for k, spec in enumerate(self.specs) if k != index and spec.carried is None],
            dtype=int,
        )
        if not len(others):
            return np.array([1.0, 0.0])
        offsets = pos[others] - pos[index]
        nearest = offsets[np.argmin(np.hypot(offsets[:, 0], offsets[:, 1]))]
        length = float(np.hypot(*nearest))
        return nearest / length if length > 1e-9 else np.array([1.0, 0.0])

    def clear_faults(self, index: int) -> None:
        with self._lock:
            ep = self._endpoints[index]
            ep.loss, ep.latency_s = None, 0.0
            ep.drops.clear()
            ep.lighthouse_losses.clear()

    # ---- the loop --------------------------------------------------------------------------
    def _schedule(self, due_s: float, fn: Callable[[float], None]) -> None:
        self._seq += 1
        heapq.heappush(self._heap, (due_s, self._seq, fn))

    def _run(self) -> None:
        assert self._sel is not None
        next_physics = self.time_s()
        self._next_physics_s = next_physics
        while self._running:
            t_next = min(next_physics, self._heap[0][0]) if self._heap else next_physics
            timeout = max(0.0, t_next - self.time_s())
            ready = self._sel.select(timeout)
            with self._lock:
                for key, _ in ready:
                    if key.data is None:
                        _drain_wake(key.fileobj)
                    else:
                        self._receive(key.data)
                now = self.time_s()
                steps = 0
                while next_physics <= now and steps < 10:
                    self._physics(next_physics)
                    next_physics += self.dt_s
                    steps += 1
                if next_physics <= now:
                    next_physics = now + self.dt_s
                self._next_physics_s = next_physics
                while self._heap and self._heap[0][0] <= now:
                    due, _, fn = heapq.heappop(self._heap)
                    self._guarded(fn, due)

    def _physics(self, t_s: float) -> None:
        self.physics_steps += 1
        for ep, drone in zip(self._endpoints, self.drones, strict=True):
            ep.link_up = not (ep.drops and _in_window(ep.drops, t_s))
            lost = bool(ep.lighthouse_losses) and _in_window(ep.lighthouse_losses, t_s)
            drone.set_lighthouse(not lost, t_s)
            drone.tick(t_s, self.dt_s)
        if self._motion_t0 is not None:
            self.world.carry_time_s = t_s - self._motion_t0
        for k in self.world.step(self.dt_s):
            self.drones[k].on_crash()

    def _receive(self, ep: _Endpoint) -> None:
        while True:
            try:
                if ep.stamped:
                    data, addr, received_wall_s = arrival.receive(ep.sock, 256)
                else:
                    (data, addr), received_wall_s = ep.sock.recvfrom(256), None
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue
            if not data or not ep.link_up or ep.power == UNPOWERED:
                continue
            if data == NULL_PROBE:
                _sendto(ep.sock, NULL_PROBE, addr)
                continue
            if self._power_command(ep, data, addr) or ep.power != ON:
                continue
            ep.client = addr
            now = self.time_s()
            arrived = None if received_wall_s is None else received_wall_s - self._wall_minus_sim_s
            if data[0] == RADIO_FRAME:
                data = self._radio_frame(ep, data, addr, arrived)
                if not data:
                    continue
            elif ep.lose(_stream_of(data)):
                continue
            ep.packets_in += 1
            drone = self.drones[ep.index]
            if ep.latency_s > 0.0:  # the drone hears it later: it arrives then
                due = (now if arrived is None else arrived) + ep.latency_s
                self._schedule(due, lambda t, d=data, dr=drone, a=due: dr.handle(d, t, a))
            else:
                self._guarded(lambda t, d=data, dr=drone, a=arrived: dr.handle(d, t, a), now)

    def _radio_frame(
        self, ep: _Endpoint, frame: bytes, addr: Any, arrived_s: float | None
    ) -> bytes:
        """A ``simradio://`` uplink frame: acknowledged at once (a lost frame is not, and the
        client sends it again), handled once (a repeated sequence bit is a resend whose ACK
        was lost). Returns the CRTP packet to handle, or b"" for none. ``arrived_s``: the
        kernel's receive time on this clock (None: not stamped, no ACK delay recorded)."""
        crtp = frame[2:]
        if len(frame) < 2 or (crtp and ep.lose(_stream_of(crtp))):
            return b""
        _sendto(ep.sock, frame[:2], addr)
        if arrived_s is not None:
            ep.ack_delays_s.append((arrived_s, self.time_s() - arrived_s))
        if frame[1] == ep.radio_seq:
            return b""
        ep.radio_seq = frame[1]
        return crtp

    def _guarded(self, fn: Callable[[float], None], t_s: float) -> None:
        """Run one event; a bug or a malformed packet must not stop the other drones."""
        try:
            fn(t_s)
        except Exception:  # noqa: BLE001 - logged, and the server keeps serving
            self.internal_errors += 1
            LOG.exception("simulator event failed")

    def _send(self, ep: _Endpoint, data: bytes, stream: str | None) -> None:
        if not ep.link_up or ep.client is None or ep.lose(stream):
            return
        if ep.latency_s > 0.0:
            addr = ep.client
            self._schedule(self.time_s() + ep.latency_s, lambda _t: self._send_now(ep, data, addr))
        else:
            self._send_now(ep, data, ep.client)

    def _send_now(self, ep: _Endpoint, data: bytes, addr: Any) -> None:
        if ep.link_up and _sendto(ep.sock, data, addr):
            ep.packets_out += 1


def _sendto(sock: socket.socket, data: bytes, addr: Any) -> bool:
    try:
        sock.sendto(data, addr)
        return True
    except OSError:
        return False


def _drain_wake(sock: Any) -> None:
    try:
        sock.recv(64)
    except OSError:
        pass


RECEIVE_BUFFER_BYTES = 1 << 20
"""Receive buffer of each drone's socket."""


CLIENT_PORTS_FILE = "/proc/sys/net/ipv4/ip_local_port_range"
CLIENT_PORTS_ELSEWHERE = (32768, 65535)
"""Where the kernel's range cannot be read: Linux's default start to the top (Windows and
macOS hand out 49152-65535)."""
AUTOMATIC_PORTS = (20000, 65535)
"""The ports a simulator without ``base_port`` picks its drones' from (outside the clients'
range where it can, :func:`automatic_bases`): above cflib's UDP scan (19850-19859)."""


def client_port_range() -> tuple[int, int]:
    """The ports the kernel hands to client sockets (cflib's UDP driver gets one when it
    connects, ``udpdriver.py``: ``socket.connect``)."""
    try:
        low, high = (int(v) for v in Path(CLIENT_PORTS_FILE).read_text().split())
    except (OSError, ValueError):
        return CLIENT_PORTS_ELSEWHERE
    return low, high


def automatic_bases(n: int) -> list[int]:
    """First ports for ``n`` drones on consecutive ports in :data:`AUTOMATIC_PORTS` outside
    :func:`client_port_range` (none where the clients' range leaves no room: ``_bind`` then
    takes any).

    A drone should not listen on a port a client socket had: a simulator goes on streaming
    its drone's log blocks to its client's port after the client closed, and each such
    packet made a new drone on that port answer there instead of to its own client (a drone
    replies to the last sender), so its client heard nothing (a preflight's "no status
    sample within 2 s" in the test suite)."""
    low, high = client_port_range()
    first, last = AUTOMATIC_PORTS
    below = range(first, min(low, last + 1) - n + 1)
    above = range(max(high + 1, first), last - n + 2)
    return [*below, *above]


def _bind_range(host: str, base: int, n: int) -> list[socket.socket] | OSError:
    """``n`` UDP sockets on consecutive ports from ``base``, or why not (the first failure:
    a port in use, an address this machine does not have, ...)."""
    socks: list[socket.socket] = []
    for i in range(n):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((host, base + i))
        except (OSError, OverflowError) as exc:
            sock.close()
            for s in socks:
                s.close()
            return exc if isinstance(exc, OSError) else OSError(str(exc))
        sock.setblocking(False)
        # cflib never resends on UDP: a request the kernel drops for a full buffer hangs it,
        # so leave room for bursts (the kernel caps this at net.core.rmem_max)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        socks.append(sock)
    return socks


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
