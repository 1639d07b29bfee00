"""The one place that talks to Crazyflies (through cflib): links, telemetry, preflight, swarms.

Nothing above this package knows a simulated drone from a real one: a URI's scheme selects the
transport from one table (:mod:`rrtapf_flight.link.uri`: ``radio``, ``udp``, ``usb``, ``tcp``),
and the simulator is reached over ``udp://`` through cflib's own UDP driver.

Typical use (the runner)::

    with SwarmLinks.open([(uav.id, uav.uri) for uav in mission.uavs], timeout_s=10) as swarm:
        results = swarm.preflight({u.id: u.start_m for u in mission.uavs}, mission.zone)
        ...                                   # abort before takeoff if any result is not ok
        link = swarm["cf1"]
        link.takeoff(0.5, 2.0)                # high-level commander, yaw in radians
        pose = link.latest_pose()             # PoseSample: t_receive_s, timestamp_ms, ...
        link.send_position_setpoint(x, y, z, yaw_deg=0.0)   # 50 Hz stream, yaw in degrees
        link.notify_setpoint_stop(); link.land(0.0, 2.5)    # then wait until landed
    # leaving the block closes every link, sending nothing: land first

Support matrix (what was exercised where):

==========================  =====================  ===========================================
feature                     simulator (udp://)     real Crazyflie (radio://)
==========================  =====================  ===========================================
connect, TOC cache          tested                 same cflib code path; not tested here
refused / silent peer       tested (bounded)       radio: cflib reports "no dongle" / timeout
pose + status log blocks    tested (100 / 10 Hz)   same packets
link loss                   silence watchdog and   cflib's connection_lost (radio ACKs) and
                            cflib's connection     the silence watchdog
                            refused, both tested
link_quality_pct            None (no radio)        Crazyradio ACK rate
preflight checks            tested with faults     same variables (Lighthouse deck needed
                                                   unless ``require_lighthouse=False``)
HL takeoff/go_to/land,      tested against ground  same packets (protocol 12 firmware)
setpoints, e-stop           truth
==========================  =====================  ===========================================

Threads: cflib runs a receive thread, a packet handler, a ping thread and a parameter thread per
link; this package adds one silence watchdog per link. Callbacks only store the latest sample
under a lock; listeners run on cflib's handler thread and must be cheap.

Processes: ``SwarmLinks.open(..., link_workers=K)`` (what ``rrtapf fly`` does, K = one per five
UAVs by default) puts the links in K worker processes (:mod:`rrtapf_flight.link.worker`, every
UAV of one Crazyradio in the same one), so that cflib's threads do not share the flight loop's
interpreter. The flight process holds a :class:`~rrtapf_flight.link.workerpool.WorkerLink` per
UAV (the same :class:`Link` seam, tested by the same suite) and exchanges the latest poses,
status and setpoints with the workers through shared memory (:mod:`rrtapf_flight.link.shared`,
seqlocked rows: neither side ever waits on the other); method calls and commands go through a
pipe, in order. A worker that dies is a lost link; a flight process that dies leaves each worker
to land what it was streaming to. Each worker releases its setpoints from one thread under
``SCHED_FIFO`` where the OS grants it (:mod:`rrtapf_flight.link.realtime`).
"""

from rrtapf_flight.link.crazyflie_link import CrazyflieLink
from rrtapf_flight.link.kinematic import KinematicLink
from rrtapf_flight.link.preflight import (
    CHECKS,
    PreflightParams,
    PreflightResult,
    require_ok,
    run_preflight,
)
from rrtapf_flight.link.protocol import Link
from rrtapf_flight.link.samples import EstimatorReset, LinkStats, PoseSample, StatusSample
from rrtapf_flight.link.swarm import SwarmLinks
from rrtapf_flight.link.uri import SCHEMES, LinkUri, parse_uri

__all__ = [
    "CHECKS",
    "SCHEMES",
    "CrazyflieLink",
    "EstimatorReset",
    "KinematicLink",
    "Link",
    "LinkStats",
    "LinkUri",
    "PoseSample",
    "PreflightParams",
    "PreflightResult",
    "StatusSample",
    "SwarmLinks",
    "parse_uri",
    "require_ok",
    "run_preflight",
]
