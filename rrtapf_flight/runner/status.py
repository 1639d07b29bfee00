"""Live status on the terminal: every phase of the flight as it begins (planning, connecting,
preflight, takeoff, navigating, landing, and each UAV's own: landed, lost, ...), then during the
navigation per UAV its phase, distance to goal, speed, battery and tracking error.

On a terminal the block is redrawn in place a few times a second; otherwise (a pipe, CI) one
compact line is printed every ``line_period_s``. A UAV whose pose is older than
``stale_after_s`` shows how long it has been unseen instead of its last numbers. Nothing here is
on the flight's critical path but the cheap :meth:`StatusPrinter.update` check of whether it is
time to print.
"""

from __future__ import annotations

import math
import sys
from typing import TextIO

import numpy as np

from rrtapf_flight.runner.crew import Crew

SWARM_PHASES = {
    "plan": "planning",
    "connect": "connecting",
    "preflight": "preflight checks",
    "takeoff": "taking off",
    "navigate": "navigating",
    "land": "landing",
}
"""The swarm's phases as the log names them, and as the status says them."""


class StatusPrinter:
    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        redraw_period_s: float = 0.25,
        line_period_s: float = 2.0,
        stale_after_s: float = 0.25,
    ) -> None:
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.period_s = redraw_period_s if self.tty else line_period_s
        self.stale_after_s = stale_after_s
        self._next_s = 0.0
        self._lines_drawn = 0

    def phase(self, phase: str, uav_id: str | None, message: str = "") -> None:
        """A line for every phase the flight or one UAV enters (below the status block)."""
        if uav_id is None:
            line = f"rrtapf: {SWARM_PHASES.get(phase, phase)}"
        elif phase == "flying":
            return  # every UAV flies after the takeoff: the swarm's phase says it
        else:
            line = f"rrtapf: {uav_id} {phase}" + (f" ({message})" if message else "")
        self.stream.write(line + "\n")
        self.stream.flush()
        self._lines_drawn = 0  # the next block is drawn below this line, not over it

    def update(
        self,
        t_s: float,
        crew: Crew,
        position_m: np.ndarray,
        velocity_mps: np.ndarray,
        battery_v: np.ndarray,
        reference_xy_m: np.ndarray,
        goal_m: tuple[float, float],
        loop_hz: float,
        pose_age_s: np.ndarray | None = None,
    ) -> None:
        if t_s < self._next_s:
            return
        self._next_s = t_s + self.period_s
        header = f"t {t_s:6.1f} s  loop {loop_hz:5.1f} Hz"
        ages = np.zeros(len(crew.states)) if pose_age_s is None else np.asarray(pose_age_s)
        facts = []
        for i, state in enumerate(crew.states):
            x, y, _ = position_m[i]
            age = float(ages[i])
            stale = not (math.isfinite(x) and age <= self.stale_after_s)
            goal = math.dist((x, y), goal_m) if not stale else math.nan
            error = math.dist((x, y), reference_xy_m[i]) if not stale else math.nan
            speed = float(np.linalg.norm(velocity_mps[i, :2]))
            unseen = (
                ("no pose yet" if not math.isfinite(age) else f"no pose for {age:.1f} s")
                if stale
                else ""
            )
            facts.append(
                (state.uav_id, state.phase.value, goal, speed, battery_v[i], error, unseen)
            )
        if not self.tty:
            parts = [
                f"{uav} {phase} " + (unseen or f"{goal:.2f} m")
                for uav, phase, goal, _, _, _, unseen in facts
            ]
            self.stream.write(f"{header}  " + "; ".join(parts) + "\n")
            self.stream.flush()
            return
        block = [header] + [
            f"{uav:>6} {phase:<10} "
            + (
                unseen
                or (
                    f"goal {goal:5.2f} m  speed {speed:4.2f} m/s  "
                    f"battery {volts:4.2f} V  tracking {error * 100:5.1f} cm"
                )
            )
            for uav, phase, goal, speed, volts, error, unseen in facts
        ]
        if self._lines_drawn:
            self.stream.write(f"\x1b[{self._lines_drawn}F")
        self.stream.write("".join(f"\x1b[2K{line}\n" for line in block))
        self._lines_drawn = len(block)
        self.stream.flush()
