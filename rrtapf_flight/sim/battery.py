"""A LiPo battery that drains with time (faster with the motors on) and sags under load."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Battery:
    """Open-circuit voltage ``open_v``; the reported voltage sags by ``sag_v`` with motors on.

    Defaults: about 6 minutes of flight from 4.1 V to the 3.2 V low-power threshold, like a
    Crazyflie 2.1 with its 250 mAh cell.
    """

    open_v: float = 4.1
    idle_drain_vps: float = 2e-4
    flight_drain_vps: float = 2.5e-3
    sag_v: float = 0.25
    low_v: float = 3.2
    empty_v: float = 3.0
    full_v: float = 4.2

    def update(self, dt_s: float, motors_on: bool) -> None:
        rate = self.flight_drain_vps if motors_on else self.idle_drain_vps
        self.open_v = max(self.empty_v - 0.2, self.open_v - rate * dt_s)

    def voltage_v(self, motors_on: bool) -> float:
        return self.open_v - (self.sag_v if motors_on else 0.0)

    def state(self, motors_on: bool) -> int:
        """pm.state: 0 battery, 3 low power, 4 shutdown."""
        v = self.voltage_v(motors_on)
        if v < self.empty_v:
            return 4
        return 3 if v < self.low_v else 0

    def level_percent(self, motors_on: bool) -> int:
        v = self.voltage_v(motors_on)
        frac = (v - self.empty_v) / (self.full_v - self.empty_v)
        return int(round(100 * min(1.0, max(0.0, frac))))
