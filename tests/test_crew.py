"""When the runner believes a landing UAV is down."""

import math

import numpy as np
import pytest

from rrtapf_flight.flightlog import FlightLogWriter
from rrtapf_flight.mission.model import Box, Mission, Uav
from rrtapf_flight.runner.crew import Crew, Phase
from rrtapf_flight.runner.guarded_log import GuardedLog

MISSION = Mission(
    name="crew",
    source_path="hand-built",
    zone=Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5),
    goal_m=(1.7, 1.7),
    safe_zone=Box(1.4, 2.0, 1.4, 2.0),
    uavs=(Uav("cf1", "udp://127.0.0.1:1", (0.2, 0.2, 0.5)),),
    obstacles=(),
)


@pytest.fixture
def crew(tmp_path):
    writer = FlightLogWriter(tmp_path / "crew.mcap", run_info={})
    crew = Crew(MISSION, [None], GuardedLog(writer))
    crew.states[0].phase = Phase.LANDING
    crew.states[0].landing_since_s = 100.0
    yield crew
    writer.close()


def test_that_a_uav_seen_on_the_floor_is_landed(crew):
    crew.update_landing(102.0, np.array([[0.2, 0.2, 0.01]]), np.array([0.01]))
    assert crew.states[0].phase is Phase.LANDED


def test_that_a_uav_still_seen_in_the_air_stays_landing_past_the_landing_time(crew):
    crew.update_landing(120.0, np.array([[0.2, 0.2, 0.8]]), np.array([0.01]))
    assert crew.states[0].phase is Phase.LANDING


def test_that_a_uav_without_a_fresh_pose_counts_as_landed_once_its_landing_has_ended(crew):
    duration = MISSION.control.landing_duration_s
    crew.update_landing(100.0 + duration + 1.0, np.array([[0.2, 0.2, 0.8]]), np.array([5.0]))
    assert crew.states[0].phase is Phase.LANDING
    crew.update_landing(100.0 + duration + 3.5, np.array([[0.2, 0.2, 0.8]]), np.array([5.0]))
    assert crew.states[0].phase is Phase.LANDED


def _two_uav_crew(tmp_path):
    mission = Mission(
        name="crew2",
        source_path="hand-built",
        zone=Box(0.0, 2.0, 0.0, 2.0, 0.0, 1.5),
        goal_m=(1.7, 1.7),
        safe_zone=Box(1.4, 2.0, 1.4, 2.0),
        uavs=(
            Uav("cf1", "udp://127.0.0.1:1", (0.2, 0.2, 0.5)),
            Uav("cf2", "udp://127.0.0.1:2", (0.6, 0.2, 0.5)),
        ),
        obstacles=(),
    )
    writer = FlightLogWriter(tmp_path / "crew2.mcap", run_info={})
    return Crew(mission, [None, None], GuardedLog(writer)), writer


def test_that_a_uav_landing_on_top_of_a_downed_one_first_moves_clear(tmp_path):
    crew, writer = _two_uav_crew(tmp_path)
    crew.states[0].phase = Phase.LANDED
    crew.states[1].phase = Phase.FLYING
    crew.observe(np.array([[1.0, 1.0, 0.0], [1.1, 1.0, 0.5]]), np.zeros((2, 3)))
    (x, y), below = crew.landing_spot(1)
    assert below == "cf1"
    assert math.dist((x, y), (1.0, 1.0)) >= 0.25  # safety.landing_clearance
    assert math.dist((x, y), (1.1, 1.0)) <= 0.175  # no further than it must
    writer.close()


def test_that_a_uav_clear_of_the_downed_ones_lands_where_it_is(tmp_path):
    crew, writer = _two_uav_crew(tmp_path)
    crew.states[0].phase = Phase.LANDED
    crew.states[1].phase = Phase.FLYING
    crew.observe(np.array([[1.0, 1.0, 0.0], [1.3, 1.0, 0.5]]), np.zeros((2, 3)))
    assert crew.landing_spot(1) is None
    crew.states[0].phase = Phase.FLYING  # a flying UAV is not on the floor
    crew.observe(np.array([[1.0, 1.0, 0.5], [1.05, 1.0, 0.5]]), np.zeros((2, 3)))
    assert crew.landing_spot(1) is None
    writer.close()


@pytest.mark.parametrize("phase", [Phase.LANDING, Phase.LOST])
def test_that_a_uav_still_coming_down_counts_where_it_will_lie(tmp_path, phase):
    """A lost UAV falls when its watchdog stops it; a landing one lands below itself: a UAV
    landing next to either must move clear (a swarm10 rehearsal had cf2 land 9 cm from cf1,
    lost and falling)."""
    crew, writer = _two_uav_crew(tmp_path)
    crew.states[0].phase = Phase.FLYING
    crew.states[1].phase = Phase.FLYING
    crew.observe(np.array([[1.0, 1.0, 0.4], [1.05, 1.0, 0.5]]), np.zeros((2, 3)))
    if phase is Phase.LOST:
        crew.lose(0, "link lost")
    else:
        crew.states[0].phase = phase
    spot = crew.landing_spot(1)
    assert spot is not None and spot[1] == "cf1"
    writer.close()


def test_that_a_lost_uav_counts_along_the_way_it_coasts(tmp_path):
    """Lost at (1, 1) flying +x at 0.2 m/s: it may come down anywhere up to 0.5 m further on
    (swarm10: cf6 coasted 0.3 m under cf7, then fell through it as cf7 landed)."""
    crew, writer = _two_uav_crew(tmp_path)
    crew.states[0].phase = Phase.FLYING
    crew.states[1].phase = Phase.FLYING
    crew.observe(
        np.array([[1.0, 1.0, 0.4], [1.4, 1.05, 0.5]]), np.array([[0.2, 0.0, 0.0], [0.0, 0.0, 0.0]])
    )
    crew.lose(0, "link lost")
    (x, y), below = crew.landing_spot(1)
    assert below == "cf1" and y > 1.05 + 0.15  # pushed off the coasting path, sideways
    assert crew.predicted_xy(0, crew.states[0].lost_since_s + 1.25) == pytest.approx((1.25, 1.0))
    writer.close()


def test_that_a_lost_uavs_way_is_spread_by_the_room_a_drift_needs(tmp_path):
    """A tests/missions/table3-short.yaml flight (``on_link_loss: continue``, cf1's link
    dropped 2 s into the navigation): cf1 was last seen at (0.73, 0.426) flying +x at 0.3 m/s,
    but it came down at (1.007, 0.552), 0.13 m off that line: its firmware held its last
    setpoint, on the path's turn, for 0.5 s before it levelled out. cf2, sent 0.25 m clear of
    the line, landed 0.118 m from cf1: touching it. The way a lost UAV may go is spread by
    ``safety.blind_room``, the room a UAV without position control may drift."""
    crew, writer = _two_uav_crew(tmp_path)
    crew.states[0].phase = Phase.FLYING
    crew.states[1].phase = Phase.FLYING
    crew.observe(  # the last poses before the drop, and cf2's where it was sent to land
        np.array([[0.730, 0.426, 0.2], [1.082, 0.391, 0.5]]),
        np.array([[0.290, -0.034, 0.0], [0.0, 0.0, 0.0]]),
    )
    crew.lose(0, "link lost")
    (x, y), below = crew.landing_spot(1)
    assert below == "cf1"
    assert math.dist((x, y), (1.007, 0.552)) >= MISSION.safety.landing_clearance_m
    writer.close()


class _OpenLink:
    """All a crew asks of a link itself is whether it is open (commands go through senders)."""

    is_open = True


@pytest.mark.parametrize(("height_m", "touchdown_s"), [(0.5, 1.0), (0.75, 1.5), (1.3, 1.5)])
def test_that_a_blind_descent_from_high_up_comes_down_faster(tmp_path, height_m, touchdown_s):
    """Rehearsal swarm10 ``9:lighthouse-loss@6``: cf10 went blind at 1.3 m, moved to 0.22 m
    from a pole's surface, and drifted on its estimate 16 cm into the pole during a 2.6 s
    descent at 0.5 m/s. An estimate without positioning drifts as t^1.5 (an accelerometer's
    bias, integrated twice): a blind descent takes at most ``safety.blind_descent_max``
    (1.5 s), faster than ``safety.blind_descent_speed`` from higher than 0.75 m."""
    from rrtapf_flight.runner.crew import BLIND_SETTLE_S

    writer = FlightLogWriter(tmp_path / "blind.mcap", run_info={})
    crew = Crew(MISSION, [_OpenLink()], GuardedLog(writer))
    crew.states[0].phase = Phase.FLYING
    crew.land_blind(0, "positioning_lost", (1.0, 1.0, height_m))
    t0 = crew.states[0].landing_since_s
    here = np.array([[1.0, 1.0, height_m]])
    landed_after_s = None
    for k in range(1, 300):
        crew.tick_landings(t0 + 0.02 * k, here, np.array([0.0]))
        if crew.states[0].phase is Phase.LANDED:
            landed_after_s = 0.02 * k
            break
    writer.close()
    assert landed_after_s == pytest.approx(touchdown_s + BLIND_SETTLE_S, abs=0.021)
