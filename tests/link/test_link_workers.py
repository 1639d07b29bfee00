"""Link worker processes (issue 13): the grouping, the shared memory they exchange through, the
order of what they send, and what happens when a worker or the flight process dies. Every
flight here is the real cflib in a worker against the simulator over loopback UDP."""

from __future__ import annotations

import contextlib
import math
import os
import select
import signal
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from link_helpers import wait_until

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link import shared as sh
from rrtapf_flight.link.commands import EmergencyStop, FullState, Land
from rrtapf_flight.link.realtime import raise_to_realtime
from rrtapf_flight.link.workerpool import LinkWorkerPool, default_workers, worker_groups
from rrtapf_flight.sim import SimDroneSpec, SimServer

pytestmark = pytest.mark.realtime

STARTS = [(0.5, 0.5, 0.4), (1.0, 0.5, 0.4), (1.5, 0.5, 0.4)]


@pytest.fixture
def sim() -> Iterator[SimServer]:
    with SimServer(drones=[SimDroneSpec(start_m=s) for s in STARTS]) as server:
        yield server


def open_pool(
    sim: SimServer, toc_cache: str, workers: int, count: int = 2, **options
) -> LinkWorkerPool:
    pool = LinkWorkerPool(
        [(f"cf{i}", sim.uris[i]) for i in range(count)],
        workers,
        toc_cache_dir=toc_cache,
        **options,
    )
    try:
        for link in pool.links:
            link.open(5.0)
            link.start_telemetry()
    except BaseException:
        pool.close()
        raise
    return pool


def hover_setpoint(position_m: tuple[float, float, float]) -> FullState:
    return FullState(position_m, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)


# ---- grouping


def test_that_each_crazyradio_stays_in_one_worker_and_groups_are_even():
    uris = (
        [f"radio://0/80/2M/E7E7E7E70{i}" for i in range(3)]
        + [f"radio://1/90/2M/E7E7E7E70{i}" for i in range(2)]
        + [f"udp://127.0.0.1:{19850 + i}" for i in range(3)]
    )

    groups = worker_groups(uris, 3)

    assert sorted(i for g in groups for i in g) == list(range(8))
    assert [0, 1, 2] in groups and any({3, 4} <= set(g) for g in groups)
    assert sorted(len(g) for g in groups) == [2, 3, 3]
    assert worker_groups(uris[:3], 4) == [[0, 1, 2]]  # one dongle: one process
    assert worker_groups(uris[5:], 9) == [[0], [1], [2]]  # a UDP link is its own unit


@pytest.mark.parametrize(("count", "workers"), [(1, 1), (5, 1), (6, 2), (30, 6)])
def test_that_the_default_gives_each_worker_at_most_five_links(count, workers):
    assert default_workers(count) == workers


# ---- shared memory


WRITER = textwrap.dedent("""
    import sys
    from rrtapf_flight.link import shared as sh
    arrays = sh.SharedArrays.attach(int(sys.argv[1]), 1)
    for k in range(1, 20001):
        arrays.put_setpoint(0, k, (k, k, k), (k, k, k), (k, k, k), k, k)
    arrays.close()
""")


STOPPED_WRITER = textwrap.dedent("""
    import os, signal, sys
    from rrtapf_flight.link import shared as sh
    arrays = sh.SharedArrays.attach(int(sys.argv[1]), 1)
    wake = int(sys.argv[2])
    arrays.put_setpoint(0, 1, (1, 1, 1), (1, 1, 1), (1, 1, 1), 1, 1)
    os.write(wake, b"\\0")
    sys.stdin.read(1)  # the reader has taken setpoint 1

    def second_setpoint():  # the real write, stopped half-way (as a preempted loop is)
        yield slice(1, 4), (2, 2, 2)
        os.kill(os.getpid(), signal.SIGSTOP)
        yield slice(4, 12), (2,) * 8
        yield 0, 2

    arrays.setpoints.write(0, second_setpoint())
    os.write(wake, b"\\0")  # as the loop's flush wakes the worker after its writes
    arrays.close()
""")


@contextlib.contextmanager
def _waits_counted() -> Iterator[list[str]]:
    """The sleeps and yields this thread makes inside the block (other threads' pass on)."""
    me, waits = threading.get_ident(), []
    sleep, sched_yield = time.sleep, os.sched_yield

    def counted(name: str, real):
        def call(*args):
            if threading.get_ident() == me:
                waits.append(name)
            return real(*args)

        return call

    time.sleep, os.sched_yield = counted("sleep", sleep), counted("sched_yield", sched_yield)
    try:
        yield waits
    finally:
        time.sleep, os.sched_yield = sleep, sched_yield


def test_that_a_setpoint_in_the_middle_of_its_write_is_not_posted_yet():
    """The pump never waits for the loop's write: a row being written says "nothing new" at
    once (not the half-written row, not a stale copy), and the wake-up that follows the write
    brings the whole setpoint."""
    arrays = sh.SharedArrays.create(1)
    wake_r, wake_w = os.pipe()
    writer = subprocess.Popen(
        [sys.executable, "-c", STOPPED_WRITER, str(arrays.fd), str(wake_w)],
        pass_fds=[arrays.fd, wake_w],
        stdin=subprocess.PIPE,
    )
    os.close(wake_w)
    try:
        assert os.read(wake_r, 1) == b"\0"
        assert arrays.take_setpoint(0, 0)[0] == 1
        writer.stdin.write(b"go")
        writer.stdin.close()
        _, status = os.waitpid(writer.pid, os.WUNTRACED)
        assert os.WIFSTOPPED(status), status  # stopped inside the write of setpoint 2
        with _waits_counted() as waits:
            assert arrays.take_setpoint(0, 1) is None
            assert arrays.take_setpoint(0, 0) is None  # setpoint 1 is half overwritten
        assert waits == [], "the reader waited for the writer"
        os.kill(writer.pid, signal.SIGCONT)
        assert os.read(wake_r, 1) == b"\0"
        seq, values = arrays.take_setpoint(0, 1)
        assert seq == 2 and np.all(values == 2.0), values
    finally:
        writer.kill()
        writer.wait(10)
        os.close(wake_r)
        arrays.close()


BUSY_WRITER = textwrap.dedent("""
    import os, sys
    from rrtapf_flight.link import shared as sh
    arrays = sh.SharedArrays.attach(int(sys.argv[1]), 1)
    wake = int(sys.argv[2])
    for k in range(1, 20001):
        arrays.put_setpoint(0, k, (k, k, k), (k, k, k), (k, k, k), k, k)
        if k % 100 == 0:  # as the loop's flush wakes the worker after a tick's writes
            try:
                os.write(wake, b"\\0")
            except BlockingIOError:
                pass  # a full pipe already holds a wake-up
    arrays.close()
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux scheduling")
def test_that_a_realtime_pump_on_the_writers_cpu_gets_every_last_setpoint_whole():
    """A worker's pump (``SCHED_FIFO``) reads the rows the loop writes, on its own timer too
    (the hold, the poll), so it wakes on the loop's CPU in the middle of writes. Waiting there
    keeps the CPU from the loop (yielding gives it to no normally scheduled thread) and delays
    the other UAVs' releases; the read says "nothing new" instead, and the loop's wake-up
    brings the setpoint."""
    arrays = sh.SharedArrays.create(1)
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_w, False)
    cpu = min(os.sched_getaffinity(0))
    writer = subprocess.Popen(
        [sys.executable, "-c", BUSY_WRITER, str(arrays.fd), str(wake_w)],
        pass_fds=[arrays.fd, wake_w],
        preexec_fn=lambda: os.sched_setaffinity(0, {cpu}),
    )
    os.close(wake_w)
    outcome: dict = {"torn": [], "seen": 0}

    def pump() -> None:
        os.sched_setaffinity(0, {cpu})
        outcome["scheduling"] = raise_to_realtime(20)
        seen, closed = 0, False
        while not closed:
            ready, _, _ = select.select([wake_r], [], [], 2e-4)  # the timer preempts the writer
            closed = bool(ready) and not os.read(wake_r, 4096)
            taken = arrays.take_setpoint(0, seen)
            if taken is None:
                continue
            if not np.all(taken[1] == taken[0]):
                outcome["torn"].append(taken)
            seen = taken[0]
        outcome["seen"] = seen

    try:
        reader = threading.Thread(target=pump)
        reader.start()
        reader.join(60.0)
        assert writer.wait(10) == 0
    finally:
        writer.kill()
        writer.wait(10)
        os.close(wake_r)
        arrays.close()
    if not outcome["scheduling"].realtime:
        pytest.skip(f"no SCHED_FIFO here: {outcome['scheduling'].detail}")
    assert outcome["torn"] == []
    assert outcome["seen"] == 20000, outcome  # the last setpoint, after the last wake-up


def test_that_the_shared_areas_have_no_name_a_killed_process_could_leave_behind():
    arrays = sh.SharedArrays.create(3)
    try:
        assert os.fstat(arrays.fd).st_nlink == 0  # unlinked at once: only descriptors hold it
        arrays.put_setpoint(2, 7, (1, 2, 3), (0, 0, 0), (0, 0, 0), 0.5)
        assert arrays.take_setpoint(2, 0)[0] == 7
    finally:
        arrays.close()


def test_that_a_reader_never_sees_half_of_a_setpoint_written_by_another_process():
    arrays = sh.SharedArrays.create(1)
    try:
        writer = subprocess.Popen(
            [sys.executable, "-c", WRITER, str(arrays.fd)], pass_fds=[arrays.fd]
        )
        seen, last = 0, 0
        while writer.poll() is None or seen == 0:
            taken = arrays.take_setpoint(0, 0)
            if taken is not None:
                seq, values = taken
                assert seq >= last
                assert np.all(values == seq), (seq, values)  # one write, whole
                seen, last = seen + 1, seq
        assert writer.wait(30) == 0
        assert arrays.take_setpoint(0, 0)[0] == 20000
        assert arrays.take_setpoint(0, 20000) is None  # nothing newer than what was taken
    finally:
        arrays.close()


def test_that_the_pose_ring_hands_on_every_pose_and_counts_what_it_overwrote():
    from rrtapf_flight.link.samples import PoseSample

    arrays = sh.SharedArrays.create(2)
    try:
        record = arrays.pose_recorder(1)
        for k in range(10):
            record(PoseSample(float(k), k, (k, 0.0, 0.0), (0.0, 0.0, 0.0)))
        written, records, overwritten = arrays.poses_since(1, 0)
        assert (written, overwritten) == (10, 0)
        assert [sh.pose_from_record(r).timestamp_ms for r in records] == list(range(10))
        for k in range(10, 10 + sh.RING + 7):
            record(PoseSample(float(k), k, (k, 0.0, 0.0), (0.0, 0.0, 0.0)))
        written, records, overwritten = arrays.poses_since(1, 10)
        assert overwritten == 7 and len(records) == sh.RING
        assert sh.pose_from_record(records[-1]).timestamp_ms == 10 + sh.RING + 6
        assert arrays.poses_since(0, 0)[1].size == 0  # the other UAV's ring is untouched
    finally:
        arrays.close()


# ---- order and deaths, against the simulator


def test_that_a_landing_is_never_overtaken_by_the_setpoint_posted_before_it(sim, toc_cache):
    """The loop posts a setpoint, then a landing: the worker sends the setpoint first and
    nothing after the landing (a setpoint after it would take the commander back and hold
    the drone in the air until the watchdog cuts its motors)."""
    with open_pool(sim, toc_cache, workers=1, count=1) as pool:
        link, sender = pool.links[0], pool.senders[0]
        link.takeoff(0.5, 1.0)
        assert wait_until(lambda: sim.ground_truth()[0].position_m[2] > 0.45, timeout_s=4.0)
        for _ in range(3):
            for k in range(5):  # no flush: the pump or the landing's order sends the last
                sender.post_setpoint(hover_setpoint((0.5 + 0.02 * k, 0.5, 0.5)))
            sender.post(Land(1.0))
            assert wait_until(lambda: not sim.ground_truth()[0].flying, timeout_s=5.0)
            link.takeoff(0.5, 1.0)
            assert wait_until(lambda: sim.ground_truth()[0].position_m[2] > 0.45, timeout_s=4.0)
        assert wait_until(lambda: pool.senders[0].stats().setpoints_sent >= 3, timeout_s=1.0)
        assert not any("watchdog" in text for _, text in sim.events(0))


def test_that_a_hold_lasts_until_the_release_and_never_past_the_limit():
    now = 100.0
    assert sh.hold_s(now + 0.005, now) == pytest.approx(0.005)
    assert sh.hold_s(now + sh.HOLD_MAX_S, now) == pytest.approx(sh.HOLD_MAX_S)
    for release in (now - 0.001, now, math.nan, now + sh.HOLD_MAX_S + 0.001, math.inf):
        assert sh.hold_s(release, now) == 0.0  # at once


def test_that_a_worker_holds_each_setpoint_until_its_release_time(sim, toc_cache):
    """``control.setpoint_phase``: the loop posts a tick's setpoints with a release time and
    the worker sends none of them before it, however it woke (a setpoint posted without a
    wake-up is found by the pump's poll, and held too); a release past the hold limit is
    sent at once, not held."""
    with open_pool(sim, toc_cache, workers=1, count=1) as pool:
        sender = pool.senders[0]
        releases = []
        for k in range(8):
            releases.append(time.monotonic() + 0.03)
            sender.post_setpoint(hover_setpoint(STARTS[0]), releases[-1])
            if k % 2 == 0:
                sender.flush()  # the odd ones wait for the pump's poll (worker.PUMP_POLL_S)
            assert wait_until(lambda k=k: sender.stats().setpoints_sent > k, timeout_s=2.0)
        sent = sender.setpoint_send_times_s()
        assert len(sent) == len(releases)
        assert all(s >= r for s, r in zip(sent, releases, strict=True)), (sent, releases)

        far = time.monotonic() + sh.HOLD_MAX_S + 10.0
        sender.post_setpoint(hover_setpoint(STARTS[0]), far)
        sender.flush()
        assert wait_until(lambda: sender.stats().setpoints_sent > len(releases), timeout_s=2.0)
        assert sender.setpoint_send_times_s()[-1] < far


def fifo_threads(pid: int) -> list[int]:
    """The threads of process ``pid`` under ``SCHED_FIFO``."""
    raised = []
    for tid in (int(t) for t in os.listdir(f"/proc/{pid}/task")):
        try:
            policy = os.sched_getscheduler(tid) & ~os.SCHED_RESET_ON_FORK
        except ProcessLookupError:
            continue  # the thread ended meanwhile
        if policy == os.SCHED_FIFO:
            raised.append(tid)
    return raised


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux thread scheduling")
@pytest.mark.parametrize("priority", [20, 0])
def test_that_each_workers_setpoint_pump_runs_under_the_scheduling_it_reports(
    sim, toc_cache, priority
):
    """The thread that releases a worker's setpoints asks for ``SCHED_FIFO`` (0: it does not):
    where the OS grants it, it is the one thread of its worker under it (cflib's threads stay
    normal); where it refuses, the report says why and none is."""
    with open_pool(sim, toc_cache, workers=2, pump_priority=priority) as pool:
        reports = pool.pump_scheduling()
        assert [ids for ids, _ in reports] == [["cf0"], ["cf1"]]
        for pid, (_, scheduling) in zip(pool.pids(), reports, strict=True):
            raised = fifo_threads(pid)
            assert len(raised) == (1 if scheduling.realtime else 0), (scheduling, raised)
            if scheduling.realtime:
                assert os.sched_getparam(raised[0]).sched_priority == priority
            elif priority == 0:
                assert scheduling.detail == "normal scheduling (real-time priority off)"
            else:
                assert scheduling.detail.startswith("normal scheduling (SCHED_FIFO 20")


def test_that_an_emergency_stop_drops_the_setpoint_held_for_its_release(sim, toc_cache):
    with open_pool(sim, toc_cache, workers=1, count=1) as pool:
        sender = pool.senders[0]
        release = time.monotonic() + 0.5
        sender.post_setpoint(hover_setpoint(STARTS[0]), release)
        sender.flush()
        sender.post(EmergencyStop(), urgent=True)
        assert wait_until(lambda: sim.ground_truth()[0].locked, timeout_s=2.0)
        time.sleep(max(0.0, release - time.monotonic()) + 0.2)  # past the release
        assert sender.stats().setpoints_sent == 0, sim.events(0)


def test_that_a_killed_worker_takes_only_its_own_links_down(sim, toc_cache):
    with open_pool(sim, toc_cache, workers=2) as pool:
        lost: list[tuple[str, str]] = []
        for link in pool.links:
            link.add_link_lost_listener(lambda uav, reason: lost.append((uav, reason)))
        os.kill(pool.pids()[0], signal.SIGKILL)

        assert wait_until(lambda: bool(lost), timeout_s=3.0)
        assert lost == [("cf0", "link worker exited (exit code -9)")]
        assert not pool.links[0].is_connected
        with pytest.raises(LinkError, match=r"UAV cf0 \(.*\): link worker exited"):
            pool.links[0].takeoff(0.4, 1.0)
        assert pool.links[1].is_connected
        assert pool.links[1].wait_for_pose(1.0).position_m[0] == pytest.approx(1.0, abs=0.02)


def test_that_a_worker_ignores_the_signals_the_flight_process_handles(sim, toc_cache):
    with open_pool(sim, toc_cache, workers=1, count=1) as pool:
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            os.kill(pool.pids()[0], signum)
        time.sleep(0.2)
        assert pool.links[0].get_param("stabilizer.controller") is not None
        assert pool.links[0].is_connected


ORPHAN_START = textwrap.dedent("""
    import sys, time
    from rrtapf_flight.link.commands import FullState
    from rrtapf_flight.link.workerpool import LinkWorkerPool
    pool = LinkWorkerPool([("cf0", sys.argv[1])], 1, toc_cache_dir=sys.argv[2])
    link, sender = pool.links[0], pool.senders[0]
    link.open(5.0)
    link.start_telemetry()
    link.takeoff(0.5, 1.0)
    time.sleep(1.5)
    hover = FullState((0.5, 0.5, 0.6), (0, 0, 0), (0, 0, 0), 0.0)
""")
"""A flight process with one UAV in a link worker, airborne; the scripts below go on from it."""

ORPHAN = ORPHAN_START + textwrap.dedent("""
    while True:
        sender.post_setpoint(hover)
        sender.flush()
        print("streaming", flush=True)
        time.sleep(0.02)
""")

ORPHAN_HELD = ORPHAN_START + textwrap.dedent("""
    for _ in range(20):  # 0.4 s of 50 Hz setpoints, sent at once
        sender.post_setpoint(hover)
        sender.flush()
        time.sleep(0.02)
    sender.post_setpoint(hover, time.monotonic() + 0.3)  # held: this process dies meanwhile
    sender.flush()
    print("held", flush=True)
    time.sleep(60)
""")


def kill_the_flight_process(sim, toc_cache, script: str, ready: str, before_kill=None):
    """Run ``script`` as the flight process, kill it once it prints ``ready`` (and
    ``before_kill()`` holds), and wait for its worker to land the UAV; returns the UAV's
    ground truth after checking that it is neither locked nor crashed and that no watchdog
    fired."""
    flight = subprocess.Popen(
        [sys.executable, "-c", script, sim.uris[0], toc_cache], stdout=subprocess.PIPE, text=True
    )
    try:
        assert flight.stdout.readline().strip() == ready
        if before_kill is not None:
            assert wait_until(before_kill, timeout_s=5.0)
        flight.kill()
        flight.wait(5)
        assert wait_until(lambda: not sim.ground_truth()[0].flying, timeout_s=8.0)
    finally:
        flight.kill()
    truth = sim.ground_truth()[0]
    assert not truth.locked and not truth.crashed, sim.events(0)
    assert not any("watchdog" in text for _, text in sim.events(0)), sim.events(0)
    return truth


def test_that_a_setpoint_held_for_its_release_does_not_follow_an_orphans_landing(sim, toc_cache):
    """The flight process dies while its worker holds a setpoint for its release: the
    worker lands the UAV, and the held setpoint is not sent after the landing (it would
    take the commander back and hold the drone up until the watchdog cuts its motors)."""
    kill_the_flight_process(sim, toc_cache, ORPHAN_HELD, "held")


def test_that_a_worker_lands_its_uavs_when_the_flight_process_dies(sim, toc_cache):
    truth = kill_the_flight_process(
        sim,
        toc_cache,
        ORPHAN,
        "streaming",
        before_kill=lambda: sim.ground_truth()[0].position_m[2] > 0.55,
    )
    assert math.dist(truth.position_m[:2], (0.5, 0.5)) < 0.05  # landed where it was
