"""The navigator: deterministic ticks that bring the Table III UAVs to the goal inside the zone."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.mission import load_mission
from rrtapf_flight.planning.plan import plan_mission

TABLE3 = str(Path(__file__).resolve().parents[1] / "missions" / "table3.yaml")


@pytest.fixture(scope="module")
def mission_and_paths():
    mission = load_mission(TABLE3)
    return mission, [plan.smooth_path_m for plan in plan_mission(mission)]


def fly_perfectly(navigator, mission, ticks):
    measured = mission.starts_m()[:, :2].copy()
    outputs = []
    for _ in range(ticks):
        out = navigator.tick(measured)
        outputs.append(out)
        measured = out.references.position_m.copy()
        if out.at_goal.all():
            break
    return outputs


def test_that_perfectly_tracked_uavs_reach_equilibrium_at_the_goal(mission_and_paths):
    mission, paths = mission_and_paths
    outputs = fly_perfectly(Navigator(mission, paths, mission.seed), mission, 50 * 60)
    final = outputs[-1]
    assert final.at_goal.all()
    assert np.all(np.hypot(*(final.references.position_m - mission.goal_m).T) < 0.25)
    low = np.array([mission.zone.x_min_m, mission.zone.y_min_m, mission.zone.z_min_m])
    high = np.array([mission.zone.x_max_m, mission.zone.y_max_m, mission.zone.z_max_m])
    margin = mission.control.zone_margin_m
    for out in outputs:
        assert np.all(out.setpoints_m >= low + margin - 1e-12)
        assert np.all(out.setpoints_m <= high - margin + 1e-12)
        assert out.setpoints_m[:, 2] == pytest.approx(mission.starts_m()[:, 2])


def test_that_the_same_inputs_and_seed_give_the_same_outputs(mission_and_paths):
    mission, paths = mission_and_paths
    noisy = replace(mission, apf=replace(mission.apf, perturbation="every_step"))
    first = fly_perfectly(Navigator(noisy, paths, 7), noisy, 300)
    second = fly_perfectly(Navigator(noisy, paths, 7), noisy, 300)
    other_seed = fly_perfectly(Navigator(noisy, paths, 8), noisy, 300)
    assert len(first) == len(second) == 300
    assert all(
        np.array_equal(a.setpoints_m, b.setpoints_m) for a, b in zip(first, second, strict=True)
    )
    assert not np.array_equal(first[-1].setpoints_m, other_seed[-1].setpoints_m)


def test_that_references_never_move_faster_than_the_speed_limit(mission_and_paths):
    mission, paths = mission_and_paths
    outputs = fly_perfectly(Navigator(mission, paths, mission.seed), mission, 500)
    steps = np.diff([o.references.position_m for o in outputs], axis=0)
    speeds = np.hypot(steps[..., 0], steps[..., 1]) * mission.control.rate_hz
    assert speeds.max() <= mission.control.max_speed_mps + 1e-9


@pytest.mark.parametrize(
    ("source", "seen_at"), [("reference", 0.0), ("measured", 1.0), ("blend", 0.5)]
)
def test_that_others_repel_from_the_chosen_position(mission_and_paths, source, seen_at):
    """cf2 measured 10 cm off its reference towards cf1: with ``measured`` cf1 is repelled from
    the measured pose, with ``reference`` from the reference, with ``blend`` from between."""
    mission, paths = mission_and_paths
    starts = mission.starts_m()[:, :2]
    pushed = starts.copy()
    towards = (starts[0] - starts[1]) / np.hypot(*(starts[0] - starts[1]))
    pushed[1] = starts[1] + 0.10 * towards
    forces = {}
    for name, measured in (("still", starts), ("pushed", pushed)):
        m = replace(
            mission, apf=replace(mission.apf, robot_repulsion_from=source, perturbation="never")
        )
        forces[name] = Navigator(m, paths, m.seed).tick(measured).forces.repulsive_robots[0]
    # reference: no change; otherwise cf1 is pushed harder, away from cf2
    stronger = np.hypot(*forces["pushed"]) - np.hypot(*forces["still"])
    if seen_at == 0.0:
        assert stronger == pytest.approx(0.0, abs=1e-12)
    else:
        assert stronger > 0.0
    m = replace(
        mission, apf=replace(mission.apf, robot_repulsion_from=source, perturbation="never")
    )
    out = Navigator(m, paths, m.seed).tick(np.full_like(starts, np.nan))
    still = Navigator(
        replace(mission, apf=replace(mission.apf, perturbation="never")), paths, mission.seed
    ).tick(np.full_like(starts, np.nan))
    np.testing.assert_allclose(out.forces.total, still.forces.total, err_msg="no pose: reference")


def test_that_a_uav_leaving_the_navigation_does_not_reset_the_others_feed_forward(
    mission_and_paths,
):
    """The acceleration feed-forward is low-passed (``control.accel_feedforward_smoothing``):
    its state must survive the ticks on which another UAV is idle (landing, landed, lost). The
    review found it dropped on each: with cf3 idle, cf1 accelerating from rest at ``max_accel``
    had a feed-forward of 0.17 m/s^2 (1/6 of one tick's change) where it builds up to 0.93."""
    mission, paths = mission_and_paths
    navigator = Navigator(mission, paths, mission.seed)
    measured = mission.starts_m()[:, :2].copy()
    for _ in range(15):  # 0.3 s at max_accel from rest: three time constants
        out = navigator.tick(measured, active=np.array([True, True, False]))
    feed_forward = out.references.acceleration_mps2
    assert np.hypot(*feed_forward[0]) > 0.8 * mission.control.max_accel_mps2
