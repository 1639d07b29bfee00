"""A small flight log that uses every channel, and what reading it back must give."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.flightlog import FlightLogWriter
from rrtapf_flight.flightlog.writer import path_length_m
from rrtapf_flight.mission.model import Box, Mission, Obstacle, Uav

RUN_INFO = {"command": "fly", "sim": True, "argv": ["missions/table3.yaml", "--sim"]}


def small_mission() -> Mission:
    """Two UAVs; the flight zone's default z_max_m is inf, which JSON cannot hold."""
    return Mission(
        name="two",
        source_path="missions/two.yaml",
        zone=Box(0.0, 2.0, 0.0, 2.0),
        goal_m=(1.7, 1.7),
        safe_zone=Box(1.45, 1.95, 1.45, 1.95),
        uavs=(
            Uav("cf1", "radio://0/80/2M/E7E7E7E701", (0.18, 0.42, 0.2)),
            Uav("cf2", "radio://0/80/2M/E7E7E7E702", (0.14, 0.10, 0.5)),
        ),
        obstacles=(Obstacle((0.8, 0.8), 0.1, 1.5),),
        seed=4,
    )


def write_sample(path: Path) -> dict[str, list[dict[str, Any]]]:
    """Write one record (or a few) on every channel; returns the expected messages per topic."""
    expected: dict[str, list[dict[str, Any]]] = {}

    def expect(topic: str, t_ns: int, **payload: Any) -> None:
        expected.setdefault(topic, []).append({**payload, "log_time_ns": t_ns})

    mission = small_mission()
    ids = ["cf1", "cf2"]
    with FlightLogWriter(path, run_info=RUN_INFO) as log:
        log.mission(mission, seed=9, t_ns=10)
        expect("/rrtapf/mission", 10, mission=None, seed=9)  # mission checked separately
        raw = np.array([[0.18, 0.42], [1.0, 1.2], [1.7, 1.7]])
        log.plan(
            "cf1",
            raw,
            raw * 0.5,
            iterations=12,
            nodes=11,
            planning_time_s=0.004,
            min_clearance_m=0.09,
            t_ns=20,
        )
        expect(
            "/rrtapf/plan",
            20,
            uav_id="cf1",
            status="exact solution",
            raw_x_m=[0.18, 1.0, 1.7],
            raw_y_m=[0.42, 1.2, 1.7],
            smooth_x_m=[0.09, 0.5, 0.85],
            smooth_y_m=[0.21, 0.6, 0.85],
            iterations=12,
            nodes=11,
            raw_length_m=path_length_m(raw),  # computed when not given
            smooth_length_m=path_length_m(raw * 0.5),
            planning_time_s=0.004,
            min_clearance_m=0.09,
        )
        log.preflight("cf1", "battery", True, 4.05, "4.05 V >= 3.7 V", t_ns=30)
        expect(
            "/rrtapf/preflight",
            30,
            uav_id="cf1",
            check="battery",
            ok=True,
            value=4.05,
            message="4.05 V >= 3.7 V",
        )
        log.preflight("cf2", "lighthouse", False, 1, "base station 1 not seen", t_ns=31)
        expect(
            "/rrtapf/preflight",
            31,
            uav_id="cf2",
            check="lighthouse",
            ok=False,
            value=1.0,
            message="base station 1 not seen",
        )
        log.phase("navigate", t_ns=40)
        expect("/rrtapf/phase", 40, uav_id=None, phase="navigate", message="")
        for k in range(3):
            t = 1_000_000_000 + k * 20_000_000
            for i, uav in enumerate(ids):
                log.pose(t - 5, uav, 0.1 * k + i, 0.2, 0.3, 0.01, -0.02, 0.0, 0.5, 100 + k)
                expect(
                    "/rrtapf/pose",
                    t - 5,
                    uav_id=uav,
                    x_m=0.1 * k + i,
                    y_m=0.2,
                    z_m=0.3,
                    vx_mps=0.01,
                    vy_mps=-0.02,
                    vz_mps=0.0,
                    yaw_rad=0.5,
                    estimator_ts_ms=100 + k,
                )
            pos = np.array([[0.1 * k, 0.2, 0.3], [0.1 * k + 1, 0.2, 0.3]])
            vel = np.zeros((2, 3))
            log.tick_input(
                t,
                k,
                ids,
                pos,
                vel,
                np.array([0.5, 0.5]),
                [t - 5, t - 5],
                [100 + k, 100 + k],
                [True, k < 2],
                [True, k < 1],
            )
            expect(
                "/rrtapf/tick",
                t,
                tick=k,
                uav_ids=ids,
                x_m=pos[:, 0].tolist(),
                y_m=[0.2, 0.2],
                z_m=[0.3, 0.3],
                vx_mps=[0.0, 0.0],
                vy_mps=[0.0, 0.0],
                vz_mps=[0.0, 0.0],
                yaw_rad=[0.5, 0.5],
                pose_receive_ns=[t - 5, t - 5],
                estimator_ts_ms=[100 + k, 100 + k],
                active=[True, k < 2],
                present=[True, k < 1],
            )
            f = np.array([[0.1, -0.2], [0.3, 0.4]])
            log.forces(
                t,
                k,
                ids,
                f,
                -f,
                f * 2,
                f * 0.0,
                equilibrium=np.array([False, True]),
                in_safe_zone=[True, True],
                at_goal=[False, k == 2],
            )
            expect(
                "/rrtapf/forces",
                t,
                tick=k,
                uav_ids=ids,
                attractive_x=[0.1, 0.3],
                attractive_y=[-0.2, 0.4],
                repulsive_obstacles_x=[-0.1, -0.3],
                repulsive_obstacles_y=[0.2, -0.4],
                repulsive_robots_x=[0.2, 0.6],
                repulsive_robots_y=[-0.4, 0.8],
                perturbation_x=None,
                perturbation_y=None,
                total_x=[0.0, 0.0],
                total_y=[-0.0, 0.0],
                unperturbed_norm=None,
                equilibrium=[False, True],
                in_safe_zone=[True, True],
                at_goal=[False, k == 2],
            )
            log.references(t, k, ids, pos, vel, waiting=[False, True])
            for i, uav in enumerate(ids):
                expect(
                    "/rrtapf/reference",
                    t,
                    tick=k,
                    uav_id=uav,
                    x_m=pos[i, 0],
                    y_m=0.2,
                    z_m=0.3,
                    vx_mps=0.0,
                    vy_mps=0.0,
                    vz_mps=0.0,
                    local_goal_m=None,
                    path_index=None,
                    waiting=i == 1,
                )
            log.setpoints(t + 1, k, ids, pos, clamped=[True, False])
            for i, uav in enumerate(ids):
                expect(
                    "/rrtapf/setpoint",
                    t + 1,
                    tick=k,
                    uav_id=uav,
                    kind="full_state",
                    x_m=pos[i, 0],
                    y_m=0.2,
                    z_m=0.3,
                    vx_mps=0.0,
                    vy_mps=0.0,
                    vz_mps=0.0,
                    ax_mps2=0.0,
                    ay_mps2=0.0,
                    az_mps2=0.0,
                    yaw_rad=0.0,
                    clamped=i == 0,
                )
            log.truth(t + 2, "cf1", pos[0], (0.0, 0.0, 0.0), False)
            expect(
                "/rrtapf/truth",
                t + 2,
                uav_id="cf1",
                x_m=pos[0, 0],
                y_m=0.2,
                z_m=0.3,
                vx_mps=0.0,
                vy_mps=0.0,
                vz_mps=0.0,
                crashed=False,
            )
            log.obstacle_pose(t - 4, "walker", (1.0 + k, 2.0, 1.0), (0.5, 0.0, 0.0), 200 + k)
            expect(
                "/rrtapf/obstacle_pose",
                t - 4,
                obstacle_id="walker",
                x_m=1.0 + k,
                y_m=2.0,
                z_m=1.0,
                vx_mps=0.5,
                vy_mps=0.0,
                vz_mps=0.0,
                estimator_ts_ms=200 + k,
            )
            log.obstacles(
                t + 2,
                k,
                ["pole", "walker"],
                [[0.5, 0.5], [1.0 + k, 2.0]],
                [0.1, 0.15 + 0.1 * k],
                [math.nan, 0.01 * k],
                [False, k == 2],
                [[0.0, 0.0], [0.3, -0.1 * k]],
            )
            expect(
                "/rrtapf/obstacles",
                t + 2,
                tick=k,
                obstacle_ids=["pole", "walker"],
                x_m=[0.5, 1.0 + k],
                y_m=[0.5, 2.0],
                radius_m=[0.1, 0.15 + 0.1 * k],
                pose_age_s=[-1.0, 0.01 * k],
                stale=[False, k == 2],
                vx_mps=[0.0, 0.3],
                vy_mps=[0.0, -0.1 * k],
            )
            log.obstacle_truth(t + 2, ["pole", "walker"], [[0.5, 0.5], [1.01 + k, 2.0]])
            expect(
                "/rrtapf/obstacle_truth",
                t + 2,
                obstacle_ids=["pole", "walker"],
                x_m=[0.5, 1.01 + k],
                y_m=[0.5, 2.0],
            )
            log.loop(t + 3, k, 0.02, 0.0004, k == 2, lateness_s=1e-5)
            expect(
                "/rrtapf/loop",
                t + 3,
                tick=k,
                period_s=0.02,
                compute_s=0.0004,
                overrun=k == 2,
                lateness_s=1e-5,
                max_pose_age_s=None,
            )
        log.reference(
            2_000_000_000,
            3,
            "cf2",
            (1.0, 1.1, 0.5),
            (0.1, 0.0, 0.0),
            local_goal_m=[1.05, 1.1],
            path_index=7,
            waiting=False,
        )
        expect(
            "/rrtapf/reference",
            2_000_000_000,
            tick=3,
            uav_id="cf2",
            x_m=1.0,
            y_m=1.1,
            z_m=0.5,
            vx_mps=0.1,
            vy_mps=0.0,
            vz_mps=0.0,
            local_goal_m=[1.05, 1.1],
            path_index=7,
            waiting=False,
        )
        log.event(2_000_000_001, "stale_pose_land", "cf2", "no pose for 0.51 s", "land_uav")
        expect(
            "/rrtapf/event",
            2_000_000_001,
            kind="stale_pose_land",
            uav_id="cf2",
            message="no pose for 0.51 s",
            reaction="land_uav",
        )
        log.battery(2_000_000_002, "cf1", 3.9, pm_state=0)
        expect("/rrtapf/battery", 2_000_000_002, uav_id="cf1", vbat_v=3.9, pm_state=0, low=False)
        log.link_stats(2_000_000_003, "cf1", pose_rate_hz=99.5, rx_packets=1000)
        expect(
            "/rrtapf/link_stats",
            2_000_000_003,
            uav_id="cf1",
            connected=True,
            pose_rate_hz=99.5,
            rx_packets=1000,
            tx_packets=None,
            link_quality=None,
            latency_ms=None,
        )
        log.replan(
            2_000_000_003,
            3,
            "cf2",
            number=1,
            trigger="blocked",
            status="applied",
            requested_tick=2,
            start_m=(1.0, 1.1),
            latency_s=0.012,
            planning_time_s=0.004,
            iterations=57,
            path_m=[[1.0, 1.1], [1.5, 1.5]],
        )
        expect(
            "/rrtapf/replan",
            2_000_000_003,
            tick=3,
            uav_id="cf2",
            number=1,
            trigger="blocked",
            status="applied",
            requested_tick=2,
            start_x_m=1.0,
            start_y_m=1.1,
            latency_s=0.012,
            planning_time_s=0.004,
            iterations=57,
            x_m=[1.0, 1.5],
            y_m=[1.1, 1.5],
            message="",
        )
        log.outcome(
            "success",
            "all UAVs landed",
            duration_s=1.5,
            uavs={"cf1": {"landed": True}, "cf2": {"landed": True}},
        )
        expect(
            "/rrtapf/outcome",
            2_000_000_003,
            status="success",
            message="all UAVs landed",
            duration_s=1.5,
            uavs=[{"uav_id": "cf1", "landed": True}, {"uav_id": "cf2", "landed": True}],
        )
    return expected
