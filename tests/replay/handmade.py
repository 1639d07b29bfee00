"""Hand-built flight logs whose report has known answers (written with FlightLogWriter).

``write_known_flight``: two UAVs at 50 Hz over 101 ticks (tick k at 1 s + k * 20 ms):

- cf1 flies straight along y = 0.5 from x = 0.2 to x = 1.2 (0.01 m per tick) at 0.2 m; its
  reference leads the pose by (0.03, 0.04) m; tick 10 has no horizontal pose (held);
- cf2 flies along y = 0.8 from x = 0.2 to 0.7 (ticks 0-50), turns 90 degrees and flies along
  x = 0.7 to y = 1.3, at 0.6 m; it is commanded until tick 89 (landed from tick 90);
- one obstacle at (1.0, 1.0), radius 0.1; the safe zone is x in [0.995, 1.5];
- cf1's force is at equilibrium at tick 20 and from tick 70 on; cf2's never, but the navigator
  logged cf2 at the goal (settled) from tick 60 to 80; "in the safe zone" is logged as the
  navigator computes it: the reference before the tick inside the safe zone;
- tick 40 took 30 ms (period), computed for 25 ms and overran; every other tick 20 ms / 1 ms;
- two events, written in time order, at ticks 20 and 30; link statistics of cf1 at ticks 50
  and 100 (rx 10 k, tx 5 k packets); cf2's battery at 4.1, 3.7, 3.8 V; the outcome is "completed".

``write_navigator_flight``: a flight whose outputs a real Navigator computed from synthetic
poses (each UAV exactly at its previous reference), optionally with one setpoint moved.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.flightlog import FlightLogWriter
from rrtapf_flight.mission.model import Box, Mission, Obstacle, Uav

T0_NS = 1_000_000_000
TICK_NS = 20_000_000
TICKS = 101
IDS = ["cf1", "cf2"]
LEAD_M = (0.03, 0.04)


def known_mission() -> Mission:
    return Mission(
        name="known",
        source_path="hand-built",
        zone=Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5),
        goal_m=(1.7, 1.7),
        safe_zone=Box(0.995, 1.5, 0.0, 2.0),
        uavs=(
            Uav("cf1", "udp://127.0.0.1:1", (0.2, 0.5, 0.2)),
            Uav("cf2", "udp://127.0.0.1:2", (0.2, 0.8, 0.6)),
        ),
        obstacles=(Obstacle((1.0, 1.0), 0.1, 1.5),),
        seed=3,
    )


def known_positions() -> np.ndarray:
    """(TICKS, 2, 3) true positions of both UAVs."""
    k = np.arange(TICKS)
    cf1 = np.column_stack([0.2 + 0.01 * k, np.full(TICKS, 0.5), np.full(TICKS, 0.2)])
    cf2 = np.column_stack(
        [
            np.where(k <= 50, 0.2 + 0.01 * k, 0.7),
            np.where(k <= 50, 0.8, 0.8 + 0.01 * (k - 50)),
            np.full(TICKS, 0.6),
        ]
    )
    return np.stack([cf1, cf2], axis=1)


def write_known_flight(path: Path) -> None:
    mission = known_mission()
    positions = known_positions()
    with FlightLogWriter(path, run_info={"command": "fly", "sim": True}) as log:
        log.mission(mission, seed=3, t_ns=1)
        for i, uav in enumerate(IDS):
            line = np.stack([positions[0, i, :2], positions[-1, i, :2]])
            log.plan(uav, line, line, t_ns=2)
        log.phase("navigate", t_ns=T0_NS)
        for k in range(TICKS):
            t_ns = T0_NS + k * TICK_NS
            used = positions[k].copy()
            if k == 10:
                used[0, :2] = np.nan
            active = np.array([True, k < 90])
            for i, uav in enumerate(IDS):
                log.pose(t_ns - 1, uav, *positions[k, i], 0.0, 0.0, 0.0, 0.0, k)
            log.tick_input(
                t_ns,
                k,
                IDS,
                used,
                np.zeros((2, 3)),
                np.zeros(2),
                [t_ns - 1, t_ns - 1],
                [k, k],
                active,
                np.array([True, True]),
            )
            reference = positions[k].copy()
            reference[:, :2] += LEAD_M
            equilibrium = [k == 20 or k >= 70, False]
            before = positions[k - 1, :, :2] + LEAD_M if k else positions[0, :, :2]
            safe = [mission.safe_zone.contains_xy(x, y) for x, y in before]
            at_goal = [equilibrium[0] and safe[0], 60 <= k <= 80]
            zeros = np.zeros((2, 2))
            log.forces(
                t_ns,
                k,
                IDS,
                zeros,
                zeros,
                zeros,
                zeros,
                equilibrium=equilibrium,
                in_safe_zone=safe,
                at_goal=at_goal,
            )
            log.references(t_ns, k, IDS, reference, np.zeros((2, 3)))
            sent = np.nonzero(active)[0]
            log.setpoints(t_ns, k, [IDS[i] for i in sent], reference[sent])
            slow = k == 40
            log.loop(t_ns, k, 0.03 if slow else 0.02, 0.025 if slow else 0.001, slow)
            if k == 20:
                log.event(t_ns, "separation", None, "first event", "none")
            if k == 30:
                log.event(t_ns, "stale_pose_hold", "cf2", "second event", "hold")
            if k in (0, 40, 100):
                log.battery(t_ns, "cf2", {0: 4.1, 40: 3.7, 100: 3.8}[k])
            if k in (50, 100):
                log.link_stats(
                    t_ns,
                    "cf1",
                    pose_rate_hz=50.0,
                    rx_packets=10 * k,
                    tx_packets=5 * k,
                    link_quality=99.0,
                    latency_ms=1.1604428291320799,
                )
        log.outcome(
            "completed",
            "force equilibrium at the goal",
            duration_s=2.0,
            uavs={u: {"landed": True, "reached_goal": True, "message": ""} for u in IDS},
        )


def navigator_mission() -> Mission:
    return Mission(
        name="navigated",
        source_path="hand-built",
        zone=Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5),
        goal_m=(1.7, 1.7),
        safe_zone=Box(1.45, 1.95, 1.45, 1.95),
        uavs=(
            Uav("cf1", "udp://127.0.0.1:1", (0.2, 0.4, 0.3)),
            Uav("cf2", "udp://127.0.0.1:2", (0.4, 0.2, 0.6)),
        ),
        obstacles=(Obstacle((1.0, 1.0), 0.1, 1.5),),
        seed=11,
    )


def write_navigator_flight(
    path: Path, ticks: int = 60, moved_setpoint: tuple | None = None
) -> None:
    """``moved_setpoint``: (tick, uav index, dx_m) shifts that one recorded setpoint's x."""
    mission = navigator_mission()
    starts = mission.starts_m()
    paths = [np.linspace(s[:2], mission.goal_m, 200) for s in starts]
    navigator = Navigator(mission, paths, mission.seed)
    log = FlightLogWriter(path, run_info={"command": "fly", "sim": True})
    log.mission(mission, seed=mission.seed, t_ns=1)
    for uav, p in zip(IDS, paths, strict=True):
        log.plan(uav, p[[0, -1]], p, t_ns=2)
    pose = starts.copy()
    active = np.array([True, True])
    for k in range(ticks):
        t_ns = T0_NS + k * TICK_NS
        out = navigator.tick(pose[:, :2], active, active)
        log.tick_input(
            t_ns, k, IDS, pose, np.zeros((2, 3)), np.zeros(2), [t_ns, t_ns], [k, k], active, active
        )
        log.apf_forces(t_ns, k, IDS, out.forces, in_safe_zone=out.in_safe_zone, at_goal=out.at_goal)
        refs = out.references
        log.references(
            t_ns,
            k,
            IDS,
            np.column_stack([refs.position_m, navigator.altitudes_m]),
            np.column_stack([refs.velocity_mps, np.zeros(2)]),
            waiting=refs.waiting,
        )
        sent = out.setpoints_m.copy()
        if moved_setpoint is not None and moved_setpoint[0] == k:
            sent[moved_setpoint[1], 0] += moved_setpoint[2]
        log.setpoints(t_ns, k, IDS, sent)
        log.loop(t_ns, k, 0.02, 0.001, False)
        pose = out.setpoints_m.copy()
    log.outcome("completed", "hand-built", duration_s=ticks * 0.02)
    log.close()


def write_aborted_flight(path: Path) -> None:
    """A flight that failed its preflight: mission, plans, one event, the outcome; no tick."""
    mission = known_mission()
    with FlightLogWriter(path, run_info={"command": "fly", "sim": False}) as log:
        log.mission(mission, seed=3, t_ns=5)
        for uav in IDS:
            log.plan(uav, np.zeros((2, 2)), np.zeros((2, 2)), t_ns=6)
        log.preflight("cf1", "battery", False, 3.4, "battery 3.4 V < 3.7 V", t_ns=7)
        log.event(5 + 500_000_000, "preflight_failed", "cf1", "battery 3.4 V", "abort")
        log.outcome("aborted", "cf1: battery 3.4 V < 3.7 V")
