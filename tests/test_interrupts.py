"""FlightInterrupts: how signals stop a run before takeoff, and are counted after it."""

from __future__ import annotations

import os
import signal

import pytest

from rrtapf_flight.runner.interrupts import FlightInterrupts, FlightSignal


def test_that_a_second_signal_while_the_run_unwinds_does_not_interrupt_the_cleanup():
    """A double Ctrl-C before takeoff: the first stops the run; the second, arriving while the
    links close and the log gets its outcome, must not break off that cleanup (the rehearsal's
    ``2xSIGINT@connect`` ended with exit -2 and no clean close when it did)."""
    cleaned = False
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN when pytest started in the background
    with FlightInterrupts() as interrupts:
        with pytest.raises(FlightSignal):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):  # the handler runs between bytecodes
                pass
        os.kill(os.getpid(), signal.SIGINT)  # during the cleanup
        for _ in range(1000):
            pass
        cleaned = True
    assert cleaned and interrupts.name == "SIGINT"
    assert signal.getsignal(signal.SIGINT) is before  # the handler it found is back


def test_that_after_takeoff_signals_are_counted_never_raised():
    with FlightInterrupts() as interrupts:
        interrupts.count_from_now()
        os.kill(os.getpid(), signal.SIGTERM)
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):
            pass
    assert interrupts.count == 2 and interrupts.name == "SIGTERM"
