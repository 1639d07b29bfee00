"""The Lighthouse memory of the simulated firmware: base-station geometry and calibration
(firmware ``lighthouse_core.c`` memory handler; the layout cflib's ``LighthouseMemory`` reads).

Base station ``bs`` has its geometry at ``bs * 0x100`` (origin, rotation matrix rows as f32,
then a ``valid`` byte: 49 bytes) and its calibration at ``0x1000 + bs * 0x100`` (two sweeps of
seven f32, the uid u32, ``valid``: 61 bytes).  Stations beyond the build's count fail to read,
which is how cflib's ``LighthouseMemHelper`` learns how many there are.  Both are writable, as
from the Crazyflie client's geometry estimation; the simulated Lighthouse positions the drone
whatever they hold.
"""

from __future__ import annotations

import struct

from rrtapf_flight.sim.power import NonVolatile

GEO_START_ADDR = 0x0000
CALIB_START_ADDR = 0x1000
PAGE_BYTES = 0x100
MAX_BASE_STATIONS = 4
"""``CONFIG_DECK_LIGHTHOUSE_MAX_N_BS`` of a default build."""
GEOMETRY_BYTES = 4 * 12 + 1
CALIBRATION_BYTES = 2 * 7 * 4 + 4 + 1
MEMORY_BYTES = CALIB_START_ADDR + CALIBRATION_BYTES * MAX_BASE_STATIONS
"""What the firmware reports (``lighthouse_position_est.c``), although the last calibration
pages reach beyond it."""
TYPE_LIGHTHOUSE = 0x14

DEFAULT_GEOMETRY = (
    ((-2.0, -2.0, 2.6), ((0.70, -0.70, 0.12), (0.70, 0.71, 0.0), (-0.08, 0.08, 0.99))),
    ((2.0, 2.0, 2.6), ((-0.70, 0.70, 0.12), (-0.70, -0.71, 0.0), (0.08, -0.08, 0.99))),
)
"""Two base stations in opposite upper corners of a lab, facing the flight space."""


def pack_geometry(
    origin: tuple[float, ...], rows: tuple[tuple[float, ...], ...], valid: bool
) -> bytes:
    return (
        struct.pack("<3f", *origin)
        + b"".join(struct.pack("<3f", *r) for r in rows)
        + bytes((int(valid),))
    )


def pack_calibration(
    sweeps: tuple[tuple[float, ...], tuple[float, ...]], uid: int, valid: bool
) -> bytes:
    return (
        struct.pack("<7f", *sweeps[0])
        + struct.pack("<7f", *sweeps[1])
        + struct.pack("<I?", uid, valid)
    )


class LighthouseMemory:
    """Geometry and calibration of ``MAX_BASE_STATIONS`` stations: at boot what was persisted,
    else the factory set-up (the first two stations valid)."""

    mem_type = TYPE_LIGHTHOUSE
    size = MEMORY_BYTES

    def __init__(self, nonvolatile: NonVolatile) -> None:
        self._stored = nonvolatile
        self.geometry = [bytearray(GEOMETRY_BYTES) for _ in range(MAX_BASE_STATIONS)]
        self.calibration = [bytearray(CALIBRATION_BYTES) for _ in range(MAX_BASE_STATIONS)]
        for bs, (origin, rows) in enumerate(DEFAULT_GEOMETRY):
            self.geometry[bs][:] = pack_geometry(origin, rows, True)
            sweep = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            self.calibration[bs][:] = pack_calibration((sweep, sweep), 0x1A2B3C00 + bs, True)
        for bs, record in nonvolatile.geometry.items():
            self.geometry[bs][:] = record
        for bs, record in nonvolatile.calibration.items():
            self.calibration[bs][:] = record

    def persist(self, geometry_mask: int, calibration_mask: int) -> None:
        """Localization command 11: keep these stations' records across a reboot."""
        for bs in range(MAX_BASE_STATIONS):
            if geometry_mask >> bs & 1:
                self._stored.geometry[bs] = bytes(self.geometry[bs])
            if calibration_mask >> bs & 1:
                self._stored.calibration[bs] = bytes(self.calibration[bs])

    def _page(self, addr: int, length: int) -> tuple[bytearray, int] | None:
        """The station record ``addr`` falls in, and the offset in it; None outside any."""
        if CALIB_START_ADDR <= addr < CALIB_START_ADDR + MAX_BASE_STATIONS * PAGE_BYTES:
            records, base = self.calibration, CALIB_START_ADDR
        elif GEO_START_ADDR <= addr < GEO_START_ADDR + MAX_BASE_STATIONS * PAGE_BYTES:
            records, base = self.geometry, GEO_START_ADDR
        else:
            return None
        bs, offset = divmod(addr - base, PAGE_BYTES)
        record = records[bs]
        if offset + length > len(record):
            return None
        return record, offset

    def read(self, addr: int, length: int) -> bytes | None:
        found = self._page(addr, length)
        if found is None:
            return None
        record, offset = found
        return bytes(record[offset : offset + length])

    def write(self, addr: int, data: bytes) -> bool:
        found = self._page(addr, len(data))
        if found is None:
            return False
        record, offset = found
        if any(record is g for g in self.geometry):
            record[-1] = 0  # invalid until the chunk with the valid byte arrives
        record[offset : offset + len(data)] = data
        return True

    def valid_mask(self, calibration: bool) -> int:
        """``lighthouse.bsGeoVal`` / ``bsCalVal``: a bit per station whose record is valid."""
        records = self.calibration if calibration else self.geometry
        return sum(1 << bs for bs, r in enumerate(records) if r[-1])
