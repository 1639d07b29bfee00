"""Live status on the terminal: per UAV phase, distance to goal, speed, battery, tracking error.

On a terminal the block is redrawn in place a few times a second; otherwise (a pipe, CI) one
compact line is printed every ``line_period_s``. Nothing here is on the flight's critical path
but the cheap :meth:`StatusPrinter.update` check of whether it is time to print.
"""

from __future__ import annotations

import math
import sys
from typing import TextIO

import numpy as np

from rrtapf_flight.runner.crew import Crew


class StatusPrinter:
    def __init__(self, stream: TextIO | None = None, *, redraw_period_s: float = 0.25,
                 line_period_s: float = 2.0) -> None:
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.period_s = redraw_period_s if self.tty else line_period_s
        self._next_s = 0.0
        self._lines_drawn = 0

    def update(self, t_s: float, crew: Crew, position_m: np.ndarray, velocity_mps: np.ndarray,
               battery_v: np.ndarray, reference_xy_m: np.ndarray, goal_m: tuple[float, float],
               loop_hz: float) -> None:
        if t_s < self._next_s:
            return
        self._next_s = t_s + self.period_s
        header = f"t {t_s:6.1f} s  loop {loop_hz:5.1f} Hz"
        facts = []
        for i, state in enumerate(crew.states):
            x, y, _ = position_m[i]
            seen = math.isfinite(x)
            goal = math.dist((x, y), goal_m) if seen else math.nan
            error = math.dist((x, y), reference_xy_m[i]) if seen else math.nan
            speed = float(np.linalg.norm(velocity_mps[i, :2]))
            facts.append((state.uav_id, state.phase.value, goal, speed, battery_v[i], error))
        if not self.tty:
            parts = [f"{uav} {phase} {goal:.2f} m" for uav, phase, goal, *_ in facts]
            self.stream.write(f"{header}  " + "; ".join(parts) + "\n")
            self.stream.flush()
            return
        block = [header] + [
            f"{uav:>6} {phase:<10} goal {goal:5.2f} m  speed {speed:4.2f} m/s  "
            f"battery {volts:4.2f} V  tracking {error * 100:5.1f} cm"
            for uav, phase, goal, speed, volts, error in facts
        ]
        if self._lines_drawn:
            self.stream.write(f"\x1b[{self._lines_drawn}F")
        self.stream.write("".join(f"\x1b[2K{line}\n" for line in block))
        self._lines_drawn = len(block)
        self.stream.flush()
