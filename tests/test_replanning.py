"""Re-planning in flight: when (a moved obstacle on the path ahead, no progress), how (off the
loop, from the reference, around the obstacles where they are now), and what the log keeps."""

from __future__ import annotations

import queue
from pathlib import Path

import numpy as np
import pytest

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.controller.obstacles import ObstacleTracks
from rrtapf_flight.mission import load_mission
from rrtapf_flight.params.planning import RrtParams, SmoothingParams
from rrtapf_flight.planning.plan import plan_mission
from rrtapf_flight.planning.replan import (
    ReplanRequest,
    blocking_obstacle,
    replan,
    room_to_leave,
)
from rrtapf_flight.planning.world import World2D
from rrtapf_flight.runner.replanning import CHECK_EVERY, ReplanControl

REPO = Path(__file__).resolve().parents[1]
CROSSING = REPO / "missions" / "dynamic-crossing.yaml"
LINE = np.column_stack([np.linspace(0.0, 2.0, 101), np.zeros(101)])  # 2 cm apart along x


def test_that_an_obstacle_on_the_path_ahead_blocks_it_within_the_horizon_only():
    centers = np.array([[0.5, 0.07], [1.8, 0.0], [0.1, 0.0]])
    radii = np.array([0.05, 0.05, 0.05])
    every = np.arange(3)
    # 0.5 m ahead, 7 cm from the line: 2 cm from its surface, inside a 5 cm clearance
    assert blocking_obstacle(LINE, 20, 1.0, centers, radii, 0.05, every) == 0
    assert blocking_obstacle(LINE, 20, 1.0, centers, radii, 0.01, every) is None
    # on the line but 1.4 m ahead of point 20 (x = 0.4): beyond a 1 m horizon
    assert blocking_obstacle(LINE, 20, 1.0, centers[1:], radii[1:], 0.05, np.arange(2)) is None
    assert blocking_obstacle(LINE, 20, 1.5, centers[1:2], radii[1:2], 0.05, np.arange(1)) == 0
    # behind the UAV (x = 0.1 < 0.4) and not a candidate
    assert blocking_obstacle(LINE, 20, 2.0, centers[2:], radii[2:], 0.05, np.arange(1)) is None
    assert blocking_obstacle(LINE, 0, 1.0, centers, radii, 0.05, np.array([1])) is None
    assert blocking_obstacle(LINE[-1:], 0, 1.0, centers, radii, 0.05, every) is None


def test_that_an_obstacle_inside_the_clearance_ring_of_the_start_is_shrunk_to_let_it_out():
    radii = room_to_leave(
        (0.0, 0.0), np.array([[0.2, 0.0], [1.0, 0.0]]), np.array([0.15, 0.15]), 0.1
    )
    assert radii[0] == pytest.approx(0.1, abs=1e-5) and radii[1] == 0.15
    # a centre 5 cm away, inside the 10 cm clearance itself: its ring shrinks to 5 cm
    close = room_to_leave((0.0, 0.0), np.array([[0.05, 0.0]]), np.array([0.15]), 0.1)[0]
    assert close == pytest.approx(-0.05, abs=1e-5)
    assert room_to_leave((0.0, 0.0), np.array([[0.0, 0.0]]), np.array([0.15]), 0.1)[0] == -0.1


def test_that_a_uav_in_a_moving_obstacles_predicted_way_is_re_planned_out_of_it():
    """Seed 1 of the dynamic swarm: cf3 between a pole and a cart coming at it; the cart's
    sweep over replan.predict ran through cf3's reference, so every re-plan failed at its
    start ("within the clearance") and the UAV flew on into the cart."""
    rrt = RrtParams(step_m=0.05, max_iterations=3000, clearance_m=0.15)
    start = (1.85, 2.12)
    cart, pole = np.array([2.13, 2.34]), np.array([1.6, 2.2])
    sweep = cart + np.outer(np.arange(1, 5) / 4 * 1.5, [-0.2, -0.12])  # to (1.83, 2.16)
    centers = np.vstack([pole, cart, sweep])
    radii = np.array([0.1] + [0.25] * 5)  # the cart grown by replan.obstacle_margin
    ask = ReplanRequest(
        2, "cf3", 5, 1066, "blocked", start, (3.3, 3.3), (0.0, 4.0, 0.0, 4.0), centers, radii, 1
    )
    result = replan(ask, rrt, SmoothingParams())
    assert result.message == "planned"
    assert result.path_m[0] == pytest.approx(start)
    assert result.path_m[-1] == pytest.approx((3.3, 3.3))
    # the new path never goes deeper into the cart's way than the UAV already is
    gaps = np.hypot(*(result.path_m[:, None, :] - sweep[None]).transpose(2, 0, 1)) - 0.25
    start_gaps = np.hypot(*(sweep - start).T) - 0.25
    assert np.all(gaps.min(axis=0) >= start_gaps - 0.15 - 1e-6)


def request(number=1, centers=((1.0, 1.0),), radii=(0.3,)):
    return ReplanRequest(
        0,
        "cf1",
        number,
        10,
        "blocked",
        (0.2, 0.2),
        (1.8, 1.8),
        (0.0, 2.0, 0.0, 2.0),
        np.array(centers, dtype=float),
        np.array(radii, dtype=float),
        7,
    )


def test_that_a_replan_avoids_the_obstacles_where_they_are_and_is_reproducible():
    rrt = RrtParams(step_m=0.05, max_iterations=3000, clearance_m=0.05)
    smoothing = SmoothingParams()
    first, again = replan(request(), rrt, smoothing), replan(request(), rrt, smoothing)
    assert first.message == "planned"
    assert np.array_equal(first.path_m, again.path_m)  # a function of the logged inputs
    assert first.path_m[0] == pytest.approx((0.2, 0.2)) and first.path_m[-1] == pytest.approx(
        (1.8, 1.8)
    )
    world = World2D(0.0, 2.0, 0.0, 2.0, np.array([[1.0, 1.0]]), np.array([0.3]))
    assert world.path_clearance(first.path_m) >= 0.05 - 1e-9
    other = replan(request(number=2), rrt, smoothing)
    assert not np.array_equal(first.path_m, other.path_m)  # each re-plan its own stream
    blocked_goal = replan(request(centers=((1.8, 1.8),), radii=(0.2,)), rrt, smoothing)
    assert blocked_goal.path_m is None and "goal" in blocked_goal.message


class Worker:
    """A stand-in for the worker process: the control's own seam, not cflib's."""

    def __init__(self):
        self.requests, self.answers, self.alive = [], queue.SimpleQueue(), True

    def submit(self, req):
        self.requests.append(req)

    def close(self):
        pass


class Log:
    def __init__(self):
        self.records, self.events = [], []

    def replan(self, t_ns, tick, uav_id, **fields):
        self.records.append({"tick": tick, "uav_id": uav_id, **fields})

    def event(self, *args):
        self.events.append(args)


@pytest.fixture
def control():
    mission = load_mission(CROSSING)
    navigator = Navigator(mission, [p.smooth_path_m for p in plan_mission(mission)], 1)
    worker, log = Worker(), Log()
    return ReplanControl(mission, navigator, 1, log, worker), mission, navigator, worker, log


def tick(control_, navigator, k, now_s, scene, flying=None):
    flying = np.ones(3, bool) if flying is None else flying
    control_.apply(k, now_s, k)
    out = navigator.tick(navigator.references.position_m.copy(), flying, flying, obstacles=scene)
    control_.check(k, now_s, out, scene, flying)
    return out


def test_that_an_obstacle_walking_onto_a_path_asks_for_one_replan_and_the_answer_is_swapped_in(
    control,
):
    ctl, mission, navigator, worker, log = control
    tracks = ObstacleTracks(mission)
    walker = mission.tracked_indices()[0]
    path = navigator.paths_m[0]
    on_path = path[len(path) // 4]
    scene = tracks.scene(np.array([[*on_path, 1.0]]), np.zeros((1, 3)), np.array([0.01]))
    for k in range(3 * CHECK_EVERY):
        tick(ctl, navigator, k, 0.02 * k, scene)
    asked = [r for r in worker.requests if r.uav_index == 0]
    assert len(asked) == 1 and asked[0].trigger == "blocked" and asked[0].tick == 0
    assert asked[0].radii_m[walker] == pytest.approx(mission.obstacles[walker].radius_m + 0.1)
    assert asked[0].centers_m[walker] == pytest.approx(on_path)
    result = replan(asked[0], mission.planner, mission.smoothing)
    worker.answers.put((result, 0.004))
    tick(ctl, navigator, 15, 0.3, scene)
    assert navigator.paths_m[0] is not path and navigator.follower.indices[0] <= 5  # from its start
    assert np.array_equal(navigator.paths_m[0], result.path_m)
    applied = [r for r in log.records if r["status"] == "applied"]
    assert applied[0]["tick"] == 15 and applied[0]["requested_tick"] == 0
    assert applied[0]["latency_s"] == pytest.approx(0.3)


def test_that_an_unanswered_replan_is_late_and_asked_again_after_the_interval(control):
    ctl, mission, navigator, worker, log = control
    tracks = ObstacleTracks(mission)
    path = navigator.paths_m[1]
    scene = tracks.scene(
        np.array([[*path[len(path) // 4], 1.0]]), np.zeros((1, 3)), np.array([0.0])
    )
    for k in range(0, 80):
        tick(ctl, navigator, k, 0.02 * k, scene)
    late = [r for r in log.records if r["status"] == "late" and r["uav_id"] == "cf2"]
    assert late and late[0]["tick"] == 26  # 0.52 s > the 0.5 s deadline
    again = [r for r in worker.requests if r.uav_index == 1]
    assert [r.tick for r in again] == [0, 50]  # min_interval 1 s


def test_that_a_uav_without_progress_for_the_stall_time_is_replanned(control):
    ctl, mission, navigator, worker, log = control
    scene = ObstacleTracks(mission).fixed_scene()
    held = navigator.references.position_m.copy()
    for k in range(200):  # 4 s without moving the references: no progress
        ctl.apply(k, 0.02 * k, k)
        navigator.references = type(navigator.references)(
            held.copy(), np.zeros_like(held), navigator.references.waiting
        )
        out = navigator.tick(held, np.ones(3, bool), np.ones(3, bool), obstacles=scene)
        ctl.check(k, 0.02 * k, out, scene, np.ones(3, bool))
    stalled = [r for r in worker.requests if r.trigger == "stalled"]
    assert sorted(r.uav_index for r in stalled) == [0, 1, 2]
    assert all(3.0 < r.tick * 0.02 < 3.2 for r in stalled)


def test_that_a_dead_worker_ends_replanning_with_one_event(control):
    ctl, mission, navigator, worker, log = control
    worker.alive = False
    scene = ObstacleTracks(mission).fixed_scene()
    tick(ctl, navigator, 0, 0.0, scene)
    tick(ctl, navigator, 1, 0.02, scene)
    assert [e[1] for e in log.events] == ["replan_lost"]


def test_that_a_reference_held_on_purpose_is_not_a_stall(control):
    ctl, mission, navigator, worker, log = control
    scene = ObstacleTracks(mission).fixed_scene()
    blind = np.full((3, 2), np.nan)  # no pose: every reference waits
    for k in range(250):
        ctl.apply(k, 0.02 * k, k)
        out = navigator.tick(blind, np.ones(3, bool), np.ones(3, bool), obstacles=scene)
        assert out.references.waiting.all()
        ctl.check(k, 0.02 * k, out, scene, np.ones(3, bool))
    assert [r for r in worker.requests if r.trigger == "stalled"] == []


def test_that_a_mission_without_tracked_obstacles_starts_its_worker_at_the_first_stall():
    import time

    mission = load_mission(REPO / "missions" / "table3.yaml")
    navigator = Navigator(mission, [p.smooth_path_m for p in plan_mission(mission)], 1)
    log = Log()
    ctl = ReplanControl.start(mission, navigator, 1, log)
    try:
        assert ctl.worker is None  # no process for a flight that may never need one
        scene = ObstacleTracks(mission).fixed_scene()
        held = navigator.references.position_m.copy()
        k, now = 0, 0.0
        while not [r for r in log.records if r["status"] == "applied"] and now < 20.0:
            ctl.apply(k, now, k)
            navigator.references = type(navigator.references)(
                held.copy(), np.zeros_like(held), navigator.references.waiting
            )
            out = navigator.tick(held, np.ones(3, bool), np.ones(3, bool), obstacles=scene)
            ctl.check(k, now, out, scene, np.ones(3, bool))
            if ctl.worker is not None:
                time.sleep(0.02)  # the real worker answers in real time
            k, now = k + 1, now + 0.02
        applied = [r for r in log.records if r["status"] == "applied"]
        assert applied and applied[0]["trigger"] == "stalled"
        assert [r for r in log.records if r["status"] == "late"] == []  # its start allowed for
    finally:
        ctl.close()
