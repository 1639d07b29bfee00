"""The fixed-rate schedule, on a fake clock (no wall time)."""

from rrtapf_flight.runner.schedule import RateSchedule


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def now(self) -> float:
        return self.t

    def sleep_until(self, deadline_s: float) -> None:
        self.t = max(self.t, deadline_s)


def test_that_ticks_follow_an_absolute_schedule_despite_work_time():
    clock = FakeClock()
    schedule = RateSchedule(50.0, clock)
    starts = []
    for _ in range(100):
        timing = schedule.wait()
        starts.append(timing.start_s)
        clock.t += 0.013  # work shorter than the period
    assert abs((starts[-1] - starts[0]) - 99 * 0.02) < 1e-9
    assert schedule.overruns == 0


def test_that_an_overrun_skips_missed_deadlines_instead_of_bursting():
    clock = FakeClock()
    schedule = RateSchedule(50.0, clock)
    schedule.wait()
    clock.t += 0.065  # overran three deadlines
    late = schedule.wait()
    assert schedule.overruns == 1
    assert late.skipped == 2
    after = schedule.wait()
    assert after.start_s - late.start_s > 0.0  # waits for the next deadline, no burst
    assert abs(after.due_s - (late.due_s + 0.02)) < 1e-9
