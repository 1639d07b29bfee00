"""The live terminal status: the phases as they begin, and a UAV whose pose is stale."""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass
from enum import Enum

import numpy as np

from rrtapf_flight.runner.status import StatusPrinter


class _Phase(Enum):
    FLYING = "flying"
    LANDING = "landing"


@dataclass
class _State:
    uav_id: str
    phase: _Phase


@dataclass
class _Crew:
    """What the status reads of the crew: each UAV's id and phase."""

    states: list


def _update(printer, ages):
    crew = _Crew([_State("cf1", _Phase.FLYING), _State("cf2", _Phase.LANDING)])
    position = np.array([[1.0, 1.0, 0.5], [2.0, 2.0, 0.5]])
    printer.update(
        3.0,
        crew,
        position,
        np.zeros((2, 3)),
        np.array([4.0, 3.9]),
        np.array([[1.0, 1.1], [2.0, 2.0]]),
        (1.0, 2.0),
        50.0,
        pose_age_s=ages,
    )


def test_that_each_phase_is_said_once_as_it_begins_and_flying_is_left_to_the_swarm():
    out = io.StringIO()
    printer = StatusPrinter(out)
    printer.phase("plan", None)
    printer.phase("flying", "cf1")
    printer.phase("landing", "cf2", "low_battery")
    printer.phase("landed", "cf2")
    assert out.getvalue().splitlines() == [
        "rrtapf: planning",
        "rrtapf: cf2 landing (low_battery)",
        "rrtapf: cf2 landed",
    ]


def test_that_a_stale_pose_shows_how_long_it_is_unseen_instead_of_its_last_numbers():
    out = io.StringIO()
    _update(StatusPrinter(out, stale_after_s=0.25), np.array([0.01, 1.3]))
    (line,) = out.getvalue().splitlines()
    assert "cf1 flying 1.00 m" in line
    assert "cf2 landing no pose for 1.3 s" in line
    assert "2.00 m" not in line.split("cf2", 1)[1]  # its last distance is not repeated


def test_that_the_stale_threshold_is_an_edge_and_a_missing_pose_is_said_so():
    out = io.StringIO()
    _update(StatusPrinter(out, stale_after_s=0.25), np.array([0.25, math.inf]))
    (line,) = out.getvalue().splitlines()
    assert "cf1 flying 1.00 m" in line and "cf2 landing no pose yet" in line


def test_that_on_a_terminal_a_phase_line_is_not_drawn_over_by_the_next_block():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    out = Tty()
    printer = StatusPrinter(out)
    _update(printer, np.array([0.0, 0.0]))
    printer.phase("landed", "cf2")
    printer._next_s = 0.0
    _update(printer, np.array([0.0, 0.0]))
    after = out.getvalue().split("rrtapf: cf2 landed\n", 1)[1]
    assert after.startswith("\x1b[2Kt ")  # the block again, with no cursor-up over the line
    assert not re.match(r"\x1b\[\d+F", after)
