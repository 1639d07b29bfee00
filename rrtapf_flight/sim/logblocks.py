"""Log blocks of one simulated drone: the control channel with the firmware's error codes and the
periodic data packets (crtp-firmware-side.md section 2)."""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rrtapf_flight.sim.toc import LOG_TYPES, LOG_VARS, pack_log_value

ENOENT, E2BIG, ENOEXEC, ENOMEM, EEXIST = 2, 7, 8, 12, 17
MAX_BLOCKS = 16
MAX_OPS = 128
MAX_BLOCK_BYTES = 26
CMD_DELETE, CMD_START, CMD_STOP, CMD_RESET = 0x02, 0x03, 0x04, 0x05
CMD_CREATE_V2, CMD_APPEND_V2, CMD_START_V2 = 0x06, 0x07, 0x08
LOG_DATA_HEADER = 0x52


@dataclass
class LogBlock:
    block_id: int
    ops: list[tuple[int, int]] = field(default_factory=list)
    """(fetch type code, variable id) in op order."""
    period_s: float = 0.0
    running: bool = False
    generation: int = 0
    """Bumped on every start/stop/delete so that stale timer entries do nothing."""

    def size_bytes(self) -> int:
        return sum(LOG_TYPES[code][1] for code, _ in self.ops)


class LogBlocks:
    """All log blocks of one drone.

    ``schedule(due_s, callback)`` is the server's timer; a started block re-arms itself at
    absolute multiples of its period (no drift).  ``send(data)`` sends a log data packet (a
    stream: packet loss may drop it).
    """

    def __init__(
        self,
        drone: Any,
        schedule: Callable[[float, Callable[[float], None]], None],
        send: Callable[[bytes], None],
    ) -> None:
        self._drone = drone
        self._schedule = schedule
        self._send = send
        self.blocks: dict[int, LogBlock] = {}
        self.packets_sent = 0

    def ops_in_use(self) -> int:
        return sum(len(b.ops) for b in self.blocks.values())

    def reset(self) -> None:
        for block in self.blocks.values():
            block.generation += 1
        self.blocks.clear()

    def control(self, payload: bytes, now_s: float) -> bytes:
        """Handle a port 5 channel 1 request; returns the 3-byte reply payload."""
        cmd = payload[0]
        block_id = payload[1] if len(payload) > 1 else 0
        if cmd == CMD_RESET:
            self.reset()
            return bytes((cmd, 0, 0))
        if cmd == CMD_CREATE_V2:
            if block_id in self.blocks:
                return bytes((cmd, block_id, EEXIST))
            if len(self.blocks) >= MAX_BLOCKS or self.ops_in_use() >= MAX_OPS:
                return bytes((cmd, block_id, ENOMEM))
            self.blocks[block_id] = LogBlock(block_id)
            return bytes((cmd, block_id, self._append(self.blocks[block_id], payload[2:])))
        block = self.blocks.get(block_id)
        if cmd == CMD_APPEND_V2:
            err = ENOENT if block is None else self._append(block, payload[2:])
            return bytes((cmd, block_id, err))
        if cmd in (CMD_START, CMD_START_V2):
            if block is None:
                return bytes((cmd, block_id, ENOENT))
            if cmd == CMD_START:
                period_ms = 10 * (payload[2] if len(payload) > 2 else 0)
            else:
                period_ms = struct.unpack_from("<H", payload, 2)[0] if len(payload) >= 4 else 0
            self._start(block, period_ms / 1000.0, now_s)
            return bytes((cmd, block_id, 0))
        if cmd == CMD_STOP:
            if block is None:
                return bytes((cmd, block_id, ENOENT))
            block.running = False
            block.generation += 1
            return bytes((cmd, block_id, 0))
        if cmd == CMD_DELETE:
            if block is None:
                return bytes((cmd, block_id, ENOENT))
            block.generation += 1
            del self.blocks[block_id]
            return bytes((cmd, block_id, 0))
        return bytes((cmd, block_id, ENOEXEC))

    def _append(self, block: LogBlock, op_bytes: bytes) -> int:
        """Append 3-byte ops ``[type, var_id u16]``; a trailing partial op is ignored."""
        ops = []
        for k in range(len(op_bytes) // 3):
            type_byte, var_id = struct.unpack_from("<BH", op_bytes, 3 * k)
            if var_id >= len(LOG_VARS):
                return ENOENT
            fetch = type_byte & 0x0F
            if fetch not in LOG_TYPES:
                fetch = LOG_VARS[var_id].type_code
            ops.append((fetch, var_id))
        if self.ops_in_use() + len(ops) > MAX_OPS:
            return ENOMEM
        if block.size_bytes() + sum(LOG_TYPES[c][1] for c, _ in ops) > MAX_BLOCK_BYTES:
            return E2BIG
        block.ops.extend(ops)
        return 0

    def _start(self, block: LogBlock, period_s: float, now_s: float) -> None:
        block.generation += 1
        generation = block.generation
        if period_s <= 0.0:
            block.running = False
            self._schedule(now_s, lambda t: self._fire_once(block, generation, t))
            return
        block.running = True
        block.period_s = period_s
        due = [now_s + period_s]

        def fire(t_s: float) -> None:
            if block.generation != generation or not block.running:
                return
            self.sample(block, t_s)
            due[0] += period_s
            if due[0] < t_s - period_s:
                due[0] = t_s + period_s
            self._schedule(due[0], fire)

        self._schedule(due[0], fire)

    def _fire_once(self, block: LogBlock, generation: int, t_s: float) -> None:
        if block.generation == generation:
            self.sample(block, t_s)

    def sample(self, block: LogBlock, t_s: float) -> None:
        ms = int(t_s * 1000.0) & 0xFFFFFF
        parts = [bytes((LOG_DATA_HEADER, block.block_id, ms & 0xFF, (ms >> 8) & 0xFF, ms >> 16))]
        drone = self._drone
        for code, var_id in block.ops:
            parts.append(pack_log_value(code, LOG_VARS[var_id].getter(drone)))
        self.packets_sent += 1
        self._send(b"".join(parts))
