"""The memory subsystem of the simulated firmware (CRTP port 4; firmware ``crtp_mem.c``,
``mem.c``): the memories a Crazyflie 2.1 with a Lighthouse deck lists to cflib, and the
info / read / write channels they are reached through.

Listed in the firmware's registration order, without the ones we do not simulate: the
trajectory memory of the high-level commander (raw bytes that ``define_trajectory`` points
into), the memory tester and the Lighthouse memory (base-station geometry and calibration,
:mod:`rrtapf_flight.sim.lighthouse_memory`).  A stock build also lists the I2C EEPROM (config
block), the deck memory and the deck's 1-wire memory; they are not listed here (cflib reads
none of them while connecting, and a 1-wire memory that failed to read would hang cflib's
memory refresh).
"""

from __future__ import annotations

import struct
from typing import Protocol

from rrtapf_flight.sim.lighthouse_memory import LighthouseMemory
from rrtapf_flight.sim.power import NonVolatile

INFO_CHANNEL, READ_CHANNEL, WRITE_CHANNEL = 0, 1, 2
CMD_GET_NBR, CMD_GET_INFO = 1, 2
STATUS_OK = 0
EIO = 5
"""``memRead`` / ``memWrite`` failed (out of range, unknown memory, refused write)."""
MAX_CHUNK_BYTES = 24
TYPE_TRAJECTORY, TYPE_TESTER = 0x12, 0x15
TRAJECTORY_MEMORY_BYTES = 4096
TESTER_BYTES = 0x1000


class MemoryRegion(Protocol):
    """One memory as ``mem.c`` registers it: a type, a size, a read and a write handler."""

    mem_type: int
    size: int

    def read(self, addr: int, length: int) -> bytes | None: ...

    def write(self, addr: int, data: bytes) -> bool: ...


class RawMemory:
    """Plain bytes (the trajectory memory): reads and writes inside the size succeed."""

    def __init__(self, mem_type: int, size: int) -> None:
        self.mem_type = mem_type
        self.size = size
        self.data = bytearray(size)

    def read(self, addr: int, length: int) -> bytes | None:
        if addr < 0 or addr + length > self.size:
            return None
        return bytes(self.data[addr : addr + length])

    def write(self, addr: int, data: bytes) -> bool:
        if addr < 0 or addr + len(data) > self.size:
            return False
        self.data[addr : addr + len(data)] = data
        return True


class MemoryTester:
    """``mem.c``'s tester: reads give ``(addr + i) & 0xFF``; writes are checked against that
    pattern, mismatches counted (log ``memTst.errCntW``), and always answered OK."""

    mem_type = TYPE_TESTER
    size = TESTER_BYTES

    def __init__(self) -> None:
        self.write_errors = 0

    def read(self, addr: int, length: int) -> bytes | None:
        return bytes((addr + i) & 0xFF for i in range(length))

    def write(self, addr: int, data: bytes) -> bool:
        self.write_errors += sum(1 for i, b in enumerate(data) if b != (addr + i) & 0xFF)
        return True


class MemoryTable:
    """The listed memories and their port-4 packets; ``handle`` returns the reply payload
    (header included) or None when the firmware stays silent."""

    def __init__(self, nonvolatile: NonVolatile) -> None:
        self.trajectory = RawMemory(TYPE_TRAJECTORY, TRAJECTORY_MEMORY_BYTES)
        self.tester = MemoryTester()
        self.lighthouse = LighthouseMemory(nonvolatile)
        self.regions: list[MemoryRegion] = [self.trajectory, self.tester, self.lighthouse]

    def handle(self, channel: int, payload: bytes) -> bytes | None:
        if channel == INFO_CHANNEL:
            return self._info(payload)
        if len(payload) < 5:
            return None
        mem_id, addr = struct.unpack_from("<BI", payload)
        region = self.regions[mem_id] if mem_id < len(self.regions) else None
        if channel == READ_CHANNEL and len(payload) >= 6:
            length = payload[5]
            data = None
            if region is not None and length <= MAX_CHUNK_BYTES:
                data = region.read(addr, length)
            status = STATUS_OK if data is not None else EIO
            return (
                bytes((0x40 | READ_CHANNEL,))
                + struct.pack("<BIB", mem_id, addr, status)
                + (data or b"")
            )
        if channel == WRITE_CHANNEL:
            data = payload[5:]
            ok = region is not None and len(data) <= MAX_CHUNK_BYTES and region.write(addr, data)
            return bytes((0x40 | WRITE_CHANNEL,)) + struct.pack(
                "<BIB", mem_id, addr, STATUS_OK if ok else EIO
            )
        return None

    def _info(self, payload: bytes) -> bytes | None:
        if not payload:
            return None
        if payload[0] == CMD_GET_NBR:
            return bytes((0x40, CMD_GET_NBR, len(self.regions)))
        if payload[0] == CMD_GET_INFO and len(payload) >= 2:
            mem_id = payload[1]
            if mem_id >= len(self.regions):
                return bytes((0x40, CMD_GET_INFO, mem_id))
            region = self.regions[mem_id]
            return (
                bytes((0x40,))
                + struct.pack("<BBBI", CMD_GET_INFO, mem_id, region.mem_type, region.size)
                + bytes(8)
            )
        return None
