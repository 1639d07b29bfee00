"""Simulated Crazyflies that speak real CRTP over UDP (one datagram per packet).

Unmodified cflib 0.1.34 connects to ``udp://127.0.0.1:PORT`` as to a real drone (firmware
protocol version 12): TOCs with CRCs (cache-friendly), parameters with their effects, log
blocks with the firmware's error codes, the generic and high-level commanders with the
firmware's priority rule, the setpoint and emergency-stop watchdogs and the supervisor (with
arming for builds that require it: ``require_arming=True``).  The byte-level reference is
``shared/docs/crtp-firmware-side.md``.

Controllers (``stabilizer.controller``): the PID position controller (1, and 0 "auto", the
default) replaces an absolute-position setpoint's velocity by its own position loop and ignores
its acceleration (firmware ``position_controller_pid.c``), so it trails a moving reference; the
Mellinger controller (2; Brescianini 4 and Lee 5 alike) tracks position, velocity and
acceleration (``controller_mellinger.c``) and levels out for any other setpoint mode. A
full-state setpoint's orientation quaternion sets the yaw reference.

The same port also answers ``simradio://`` clients (:mod:`rrtapf_flight.link.simradio`): each
uplink frame is acknowledged, a resent one handled once; while a drone is dropped or stalled it
acknowledges nothing, so such a client's sends block as over a Crazyradio.

API (used by the flight runner and the tests)::

    from rrtapf_flight.sim import SimServer, SimDroneSpec, CylinderSpec
    server = SimServer(drones=[SimDroneSpec(start_m=(x, y, z)), ...],
                       obstacles=[CylinderSpec(center_m=(x, y), radius_m=r, height_m=None)],
                       host="127.0.0.1", base_port=None)   # None: free consecutive ports, not
                                      # where the kernel puts client sockets (if room)
    with server:                      # or server.start() ... server.stop()
        server.uris                   # ["udp://127.0.0.1:PORT", ...], drone i on base_port+i
        server.ground_truth()         # [DroneTruth(time_s, position_m, velocity_mps, ...)]
        server.inject(0, PacketLoss(0.2))
    SimServer.from_mission(mission, base_port=None, **opts)
    SimProcess.from_mission(mission, **opts)   # the same API, the drones in a child process

Other keyword options: ``allow_remote`` (bind a non-loopback host), ``seed``, ``dynamics``
(:class:`DynamicsParams`), ``estimate`` (:class:`EstimateParams`: pose noise and latency),
``physics_rate_hz`` (200), ``closed_loop`` (a
:class:`ClosedLoop`: ``CascadedPid`` default, ``Kinematic``) and ``obstacle_model`` (an
:class:`ObstacleModel`: the ``obstacles`` as a ``CylinderField`` by default, or
``NoObstacles``). ``server.stats()``, ``server.events(i)`` and ``server.cpu_time_s()`` are for
tests and benchmarks.

Drones start at rest on the floor below ``start_m`` (its z is the mission's cruise altitude).

Moving obstacles: a drone whose spec is ``carried`` by a motion script
(:mod:`rrtapf_flight.mission.motion`) is a tracked obstacle's Crazyflie: it is never flown, it
is where the script puts it (at ``start_m``'s height) and the cylinder whose ``carried_by``
names it goes with it; it answers CRTP like any drone (poses, status), so the flight stack
reads it through cflib. ``server.start_motion()`` starts the scripts (until then each waits at
its start); ``server.obstacle_truth()`` is every cylinder's centre now. A UAV touching a moving
cylinder crashes, as with a fixed one. ``SimServer.from_mission`` puts the carried drones after
the UAVs.

Faults (``server.inject(index, fault)``; ``server.clear_faults(index)`` removes them):

- ``PacketLoss(probability, streams={"log", "setpoint", "ping"})``: drops log data packets,
  incoming setpoints/external poses and link pings; never a request/reply pair (cflib does not
  resend on UDP and would hang).
- ``Latency(delay_s)``: every packet in both directions is delayed by ``delay_s``.
- ``LinkDrop(at_s=None, duration_s=None)``: the drone stops answering (and hearing) from
  simulator time ``at_s`` (None: now); it keeps flying on its last setpoint, so the firmware
  watchdogs act (level out after 0.5 s, motors off and locked after 2 s on a setpoint stream).
  Log blocks survive the drop, as in the SITL firmware. A short one is a *stall* (``rrtapf fly
  --sim-fault I:stall=S``): over ``simradio://`` the client's sends block meanwhile.
- ``LighthouseLoss(at_s=None, duration_s=None)``: ``lighthouse.status`` 0, ``bsReceive`` and
  ``bsActive`` 0, the estimate drifts as a random walk (the true drone follows the drifting
  estimate) and the Kalman variances grow, so ``reset_estimator`` never converges.
- ``LowBattery(voltage_v)``: the battery's open-circuit voltage is set now; below 3.2 V (under
  load) ``pm.state`` reads 3 (low power).
- ``Push(speed_mps)``: a gust or a bump, now: the true horizontal velocity jumps by
  ``speed_mps`` towards the nearest other flown drone; the closed loop brings it back.

Memories (:mod:`~rrtapf_flight.sim.memory`): the trajectory memory (4096 bytes), the memory
tester and the Lighthouse memory (four base stations: geometry and calibration, read, written
and persisted as by the Crazyflie client; :mod:`~rrtapf_flight.sim.lighthouse_memory`).  The
high-level commander flies uploaded trajectories (:mod:`~rrtapf_flight.sim.trajectory`):
poly4d and compressed, relative position and yaw, reversed, time-scaled, the end point held,
with the firmware's own behaviour where it is surprising (ids 0..9; an undefined id does
nothing; offsets unchecked; a compressed trajectory ends at its first zero-duration segment
and its yaw is ten times the stored value, in radians).

Reboot and power (:mod:`~rrtapf_flight.sim.power`): cflib's ``PowerSwitch`` (power cycle,
reboot to firmware or bootloader, power off) reaches the simulated nRF51; a boot starts the
flight firmware afresh (commander priority released, log blocks, trajectories and parameter
values gone) and keeps what the EEPROM keeps (stored persistent parameters, persisted
Lighthouse data).

The TOC holds what a flight stack needs and the stock groups cflib's examples and the Crazyflie
client read (``stabilizer``, ``controller``, ``posCtl``, ``motor``, PID gains, ``cpu``, ``ring``,
``motorPowerSet``, battery thresholds; :mod:`~rrtapf_flight.sim.toc_stock`), checked against a
documented firmware list (:mod:`~rrtapf_flight.sim.firmware_toc`, which names what is left
out and why).  PID gains, LED-ring and motor-override parameters are stored and read back but
do not change the simulated closed loop.

Not emulated: the I2C EEPROM, deck and 1-wire memories; CPPM setpoints;
Lighthouse angle streams; PowerSwitch over ``simradio://``; obstacles that move without a
carried drone.
"""

from rrtapf_flight.sim.faults import (
    STREAMS,
    Fault,
    Latency,
    LighthouseLoss,
    LinkDrop,
    LowBattery,
    PacketLoss,
    Push,
)
from rrtapf_flight.sim.models import (
    CascadedPid,
    ClosedLoop,
    CylinderField,
    Kinematic,
    NoObstacles,
    ObstacleModel,
)
from rrtapf_flight.sim.process import SimProcess
from rrtapf_flight.sim.server import DEFAULT_BASE_PORT, SimServer
from rrtapf_flight.sim.specs import (
    CylinderSpec,
    DroneTruth,
    DynamicsParams,
    EstimateParams,
    SimDroneSpec,
)

__all__ = [
    "CascadedPid",
    "ClosedLoop",
    "CylinderField",
    "Kinematic",
    "NoObstacles",
    "ObstacleModel",
    "DEFAULT_BASE_PORT",
    "STREAMS",
    "CylinderSpec",
    "DroneTruth",
    "DynamicsParams",
    "EstimateParams",
    "Fault",
    "Latency",
    "LighthouseLoss",
    "LinkDrop",
    "LowBattery",
    "PacketLoss",
    "Push",
    "SimDroneSpec",
    "SimProcess",
    "SimServer",
]
