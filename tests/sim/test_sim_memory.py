"""The memory subsystem through cflib: the listed memories, trajectory upload and flight with
the high-level commander, and the Lighthouse memory (read and write), by ground truth."""

from __future__ import annotations

import math
import threading
import time

import pytest
from cflib.crazyflie.mem import CompressedSegment, CompressedStart, MemoryElement, Poly4D
from cflib.crazyflie.mem.lighthouse_memory import LighthouseBsGeometry, LighthouseMemHelper
from sim_helpers import start_log, wait_until

pytestmark = pytest.mark.realtime


def _truth(server, i: int = 0):
    return server.ground_truth()[i].position_m


def _square_pieces(side_m: float, seconds_per_side: float) -> list[Poly4D]:
    """A square flown side by side, each side a minimum-jerk (degree 5) polynomial in x or y,
    yaw turning a quarter each side: (0,0) -> (s,0) -> (s,s) -> (0,s) -> (0,0)."""
    corners = [(0, 0), (side_m, 0), (side_m, side_m), (0, side_m), (0, 0)]
    t = seconds_per_side
    pieces = []
    for k in range(4):
        (x0, y0), (x1, y1) = corners[k], corners[k + 1]

        def axis(a: float, b: float) -> Poly4D.Poly:
            h = b - a
            return Poly4D.Poly([a, 0, 0, 10 * h / t**3, -15 * h / t**4, 6 * h / t**5, 0, 0])

        yaw = axis(k * math.pi / 2, (k + 1) * math.pi / 2)
        pieces.append(Poly4D(t, axis(x0, x1), axis(y0, y1), Poly4D.Poly([0.0] * 8), yaw))
    return pieces


def _upload(scf, elements: list, start_addr: int = 0) -> int:
    (trajectory_mem,) = scf.cf.mem.get_mems(MemoryElement.TYPE_TRAJ)
    trajectory_mem.trajectory = elements
    assert trajectory_mem.write_data_sync(start_addr=start_addr)
    return sum(len(e.pack()) for e in elements)


def test_that_the_drone_lists_a_trajectory_and_a_lighthouse_memory(make_server, connect):
    scf = connect(make_server(1).uris[0])
    mems = scf.cf.mem
    (traj,) = mems.get_mems(MemoryElement.TYPE_TRAJ)
    (lighthouse,) = mems.get_mems(MemoryElement.TYPE_LH)
    assert traj.size == 4096
    assert lighthouse.size > 0x1000


def test_that_an_uploaded_trajectory_is_flown_relative_to_where_the_drone_is(make_server, connect):
    server = make_server(1, starts=[(1.0, 2.0, 0.0)])
    scf = connect(server.uris[0])
    _upload(scf, _square_pieces(0.6, 1.5))
    hl = scf.cf.high_level_commander
    hl.define_trajectory(3, 0, 4)
    hl.takeoff(0.8, 1.5)
    assert wait_until(lambda: abs(_truth(server)[2] - 0.8) < 0.03, 4.0)
    hl.start_trajectory(3, time_scale=1.0, relative_position=True)
    samples = []
    end = server.time_s() + 7.0
    while server.time_s() < end:
        samples.append(_truth(server))
        time.sleep(0.02)
    xs = [p[0] for p in samples]
    ys = [p[1] for p in samples]
    assert max(xs) == pytest.approx(1.6, abs=0.06)
    assert max(ys) == pytest.approx(2.6, abs=0.06)
    assert min(xs) == pytest.approx(1.0, abs=0.06) and min(ys) == pytest.approx(2.0, abs=0.06)
    assert samples[-1] == pytest.approx([1.0, 2.0, 0.8], abs=0.05), "the end point is held"
    assert math.cos(server.ground_truth()[0].yaw_rad) == pytest.approx(1.0, abs=0.01), (
        "a full turn of yaw"
    )
    assert scf.cf.supervisor.is_flying


def test_that_a_trajectory_reversed_and_slowed_takes_the_scaled_time(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    side = CompressedSegment(1.0, [0.5], [], [], [])
    _upload(scf, [CompressedStart(0.0, 0.0, 0.6, 0.0), side])
    _upload(scf, _square_pieces(0.5, 1.0)[:1], start_addr=512)
    hl = scf.cf.high_level_commander
    hl.define_trajectory(1, 512, 1)
    hl.define_trajectory(2, 0, 1, type=hl.TRAJECTORY_TYPE_POLY4D_COMPRESSED)
    hl.takeoff(0.6, 1.0)
    assert wait_until(lambda: abs(_truth(server)[2] - 0.6) < 0.03, 3.0)
    hl.go_to(0.5, 0.0, 0.6, 0.0, 1.5)
    assert wait_until(lambda: abs(_truth(server)[0] - 0.5) < 0.02, 3.0)
    t0 = server.time_s()
    hl.start_trajectory(1, time_scale=2.0, reversed=True)
    assert wait_until(lambda: _truth(server)[0] < 0.25, 3.0)
    halfway_s = server.time_s() - t0
    assert 0.7 < halfway_s < 1.6, "half of a 1 s side stretched to 2 s, in reverse"
    assert wait_until(lambda: abs(_truth(server)[0]) < 0.02, 3.0)
    hl.start_trajectory(2)  # compressed, absolute: (0, 0.6) to (0.5, 0.6) in 1 s
    assert wait_until(lambda: _truth(server)[0] > 0.48, 3.0)


def test_that_trajectory_commands_get_the_firmwares_answers(make_server, connect):
    """Ids 0..9; an undefined or out-of-range start does nothing (0); a compressed trajectory
    time-scaled is ENOEXEC; the drone holds through all of them."""
    server = make_server(1)
    scf = connect(server.uris[0])
    replies = []
    scf.cf.add_port_callback(8, lambda pk: replies.append(bytes(pk.data)))
    hl = scf.cf.high_level_commander
    _upload(scf, [CompressedStart(0.0, 0.0, 0.6, 0.0), CompressedSegment(1.0, [0.5], [], [], [])])
    hl.define_trajectory(2, 0, 1, type=hl.TRAJECTORY_TYPE_POLY4D_COMPRESSED)
    hl.define_trajectory(10, 0, 1)
    hl.takeoff(0.6, 1.0)
    assert wait_until(lambda: abs(_truth(server)[2] - 0.6) < 0.03, 3.0)
    hl.start_trajectory(7)
    hl.start_trajectory(12)
    hl.start_trajectory(2, time_scale=2.0)
    assert wait_until(lambda: len([r for r in replies if r[0] in (6, 13)]) >= 5, 2.0)
    answers = [(r[0], r[3]) for r in replies if r[0] in (6, 13)]
    assert answers == [(6, 0), (6, 8), (13, 0), (13, 0), (13, 8)]
    time.sleep(0.5)
    assert _truth(server) == pytest.approx([0.0, 0.0, 0.6], abs=0.03)


def test_that_a_trajectory_defined_past_the_memory_is_flown_as_read_and_noted(make_server, connect):
    """The firmware flies whatever follows the memory; here zeros: the pieces hold (0, 0, 0)
    relative to the start, so a relative start holds where it is."""
    server = make_server(1)
    scf = connect(server.uris[0])
    hl = scf.cf.high_level_commander
    hl.define_trajectory(4, 4000, 3)
    hl.takeoff(0.6, 1.0)
    assert wait_until(lambda: abs(_truth(server)[2] - 0.6) < 0.03, 3.0)
    hl.start_trajectory(4, relative_position=True)
    assert wait_until(
        lambda: any("past the trajectory memory" in e for _, e in server.events(0)), 2.0
    )


def _read_all(reader) -> dict:
    done = threading.Event()
    result: dict = {}
    reader(lambda r: (result.update(r), done.set()))
    assert done.wait(5.0)
    return result


def test_that_the_lighthouse_memory_reads_and_writes_like_the_firmware(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    helper = LighthouseMemHelper(scf.cf)
    geos = _read_all(helper.read_all_geos)
    calibs = _read_all(helper.read_all_calibs)
    assert sorted(geos) == [0, 1, 2, 3], "stations beyond the build's four fail to read"
    assert [g.valid for g in geos.values()] == [True, True, False, False]
    assert [c.valid for c in calibs.values()] == [True, True, False, False]
    assert geos[0].origin != geos[1].origin
    assert calibs[0].uid != calibs[1].uid
    rec = start_log(scf, ["lighthouse.bsGeoVal", "lighthouse.bsCalVal"], period_ms=50)
    assert wait_until(lambda: rec.latest().get("lighthouse.bsGeoVal") == 0x3, 2.0)

    third = LighthouseBsGeometry()
    third.origin = [0.0, 3.0, 2.5]
    third.rotation_matrix = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    third.valid = True
    written = threading.Event()
    outcome: list[bool] = []
    helper.write_geos({2: third, 7: third}, lambda ok: (outcome.append(ok), written.set()))
    assert written.wait(5.0)
    assert outcome == [False], "station 7 does not exist; station 2 was written"
    geos = _read_all(helper.read_all_geos)
    assert geos[2].valid and geos[2].origin == pytest.approx([0.0, 3.0, 2.5])
    assert geos[2].rotation_matrix[1] == pytest.approx([0.0, 0.0, -1.0])
    assert wait_until(lambda: rec.latest().get("lighthouse.bsGeoVal") == 0x7, 2.0)


def test_that_a_spiral_flies_the_firmwares_arc_from_the_current_setpoint(make_server, connect):
    """Forward, counter-clockwise, a quarter turn of radius 0.5 m from (0, 0) at yaw 0: centre
    0.5 m to the left, the drone ends at (0.5, 0.5) heading +y, never far off the circle."""
    server = make_server(1)
    scf = connect(server.uris[0])
    hl = scf.cf.high_level_commander
    hl.takeoff(0.8, 1.5)
    assert wait_until(lambda: abs(_truth(server)[2] - 0.8) < 0.02, 4.0)
    hl.spiral(math.pi / 2, 0.5, 0.5, 0.2, 3.0)
    radii = []
    end = server.time_s() + 4.0
    while server.time_s() < end:
        x, y, _ = _truth(server)
        radii.append(math.hypot(x - 0.0, y - 0.5))
        time.sleep(0.02)
    assert _truth(server) == pytest.approx([0.5, 0.5, 1.0], abs=0.05)
    assert math.sin(server.ground_truth()[0].yaw_rad) == pytest.approx(1.0, abs=0.01)
    assert max(abs(r - 0.5) for r in radii) < 0.08


def test_that_a_non_finite_high_level_argument_is_refused_and_the_drone_holds(make_server, connect):
    server = make_server(1)
    scf = connect(server.uris[0])
    hl = scf.cf.high_level_commander
    hl.takeoff(0.6, 1.0)
    assert wait_until(lambda: abs(_truth(server)[2] - 0.6) < 0.03, 3.0)
    hl.go_to(float("nan"), 0.0, 0.6, 0.0, 1.0)
    hl.spiral(math.pi, float("nan"), 0.5, 0.0, 2.0)
    assert wait_until(lambda: sum("NaN or infinite" in e for _, e in server.events(0)) == 2, 2.0)
    time.sleep(0.3)
    assert _truth(server) == pytest.approx([0.0, 0.0, 0.6], abs=0.03)
