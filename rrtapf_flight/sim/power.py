"""Power and reboot of a simulated Crazyflie: the nRF51's commands and what survives a boot.

cflib's ``PowerSwitch`` (``cflib/utils/power_switch.py``) and the bootloader's ``Cloader``
address the radio chip, not the STM32: a null-port packet ``[0xFE, cmd, data...]`` (header
0xFF; target 0xFE is the nRF51).  Over UDP, ``PowerSwitch`` opens its own socket and counts any
answer within 0.1 s as done, so the simulator answers each command to its sender (and does not
take that socket for the session's client).  Commands (nRF firmware ``src/platform.c``,
``src/main.c``):

- ``0x01`` all off: the drone is unpowered; nothing answers any more;
- ``0x02`` STM32 off: motors stop, the STM32 answers nothing; the nRF still takes commands;
- ``0x03`` STM32 on: a fresh boot of the flight firmware if it was off (a running one is left
  alone);
- ``0xFF`` reset init (answered ``[0xFE, 0xFF, address...]``), then ``0xF0 1`` boots the firmware,
  ``0xF0 0`` enters the bootloader (the flight firmware answers nothing until a boot).

A boot starts every volatile part afresh (log blocks, parameter values, trajectory memory and
definitions, commander, planner, supervisor, estimator); :class:`NonVolatile` is what the
firmware keeps in its EEPROM across it: stored persistent parameters and the persisted
Lighthouse geometry and calibration. One thing is the simulator's, not the firmware's: a boot
of a drone standing on the floor puts it back on its start pad (someone in the lab carrying it
back), so that repeated example scripts start where the first one did.
"""

from __future__ import annotations

from dataclasses import dataclass, field

NULL_HEADER = 0xFF
NRF_TARGET = 0xFE
ALL_OFF, STM_OFF, STM_ON, RESET_INIT, RESET_TO = 0x01, 0x02, 0x03, 0xFF, 0xF0
RADIO_ADDRESS = bytes((0xE7, 0xE7, 0xE7, 0xE7))

ON, STM_POWERED_OFF, UNPOWERED = "on", "stm-off", "unpowered"


@dataclass
class NonVolatile:
    """What a boot keeps: stored parameter values (id -> value) and persisted Lighthouse
    records (station -> bytes), written by the firmware's persist commands."""

    params: dict[int, float] = field(default_factory=dict)
    geometry: dict[int, bytes] = field(default_factory=dict)
    calibration: dict[int, bytes] = field(default_factory=dict)


@dataclass(frozen=True)
class PowerCommand:
    """An nRF command: the reply to its sender and what happens to the flight firmware
    (``None``: nothing, ``"boot"``, ``"power-on"`` (a boot only if it is off), or a new power
    state)."""

    reply: bytes
    action: str | None


def nrf_command(data: bytes) -> PowerCommand | None:
    """Decode a datagram as an nRF command; None if it is not one."""
    if len(data) < 3 or data[0] != NULL_HEADER or data[1] != NRF_TARGET:
        return None
    cmd, rest = data[2], data[3:]
    echo = bytes(data[:3])
    if cmd == ALL_OFF:
        return PowerCommand(echo, UNPOWERED)
    if cmd == STM_OFF:
        return PowerCommand(echo, STM_POWERED_OFF)
    if cmd == STM_ON:
        return PowerCommand(echo, "power-on")
    if cmd == RESET_INIT:
        return PowerCommand(bytes((NULL_HEADER, NRF_TARGET, RESET_INIT)) + RADIO_ADDRESS, None)
    if cmd == RESET_TO and rest:
        return PowerCommand(echo + rest[:1], "boot" if rest[0] == 1 else STM_POWERED_OFF)
    return PowerCommand(echo, None)
