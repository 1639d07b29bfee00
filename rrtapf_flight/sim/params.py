"""The parameter subsystem of one simulated drone (port 2, crtp-firmware-side.md section 3):
reads, writes (with a hook for their effects), set-by-name, extended types, defaults and the
persistence queries.  Replies go through ``reply(data)``."""

from __future__ import annotations

import struct
from collections.abc import Callable

from rrtapf_flight.sim.toc import PARAM_EXTENDED, PARAM_IDS, PARAM_READ_ONLY, PARAMS

ENOENT, EACCES, EINVAL = 2, 13, 22


class ParamTable:
    """Current values of every parameter in :data:`PARAMS` (ids = TOC order)."""

    def __init__(
        self,
        reply: Callable[[bytes], None],
        on_write: Callable[[str, str, float], None],
        stored: dict[int, float] | None = None,
    ) -> None:
        self._reply = reply
        self._on_write = on_write
        self.stored = {} if stored is None else stored
        """Persistent parameters stored to EEPROM (id -> value): loaded at boot."""
        self.values: list[float] = [self.stored.get(k, p.default) for k, p in enumerate(PARAMS)]

    def get(self, group: str, name: str) -> float:
        return self.values[PARAM_IDS[(group, name)]]

    def set_local(self, group: str, name: str, value: float) -> None:
        """The drone changes a parameter itself: store it and tell the client (misc cmd 1)."""
        pid = PARAM_IDS[(group, name)]
        self.values[pid] = value
        self._reply(b"\x2f" + struct.pack("<BH", 1, pid) + self._pack(pid))

    def handle(self, header: int, channel: int, payload: bytes) -> None:
        """Channels 1 (read), 2 (write) and 3 (misc)."""
        h = bytes((header,))
        if channel == 3:
            self._misc(h, payload)
            return
        if len(payload) < 2:
            return
        pid = struct.unpack_from("<H", payload)[0]
        if pid >= len(PARAMS):
            self._reply(h + payload[:2] + bytes((ENOENT,)))
            return
        p = PARAMS[pid]
        if channel == 1:
            self._reply(h + payload[:2] + b"\x00" + self._pack(pid))
        elif channel == 2:
            if p.type_byte & PARAM_READ_ONLY:
                return
            size = struct.calcsize(p.fmt)
            if len(payload) < 2 + size:
                return
            self._write(pid, struct.unpack_from(p.fmt, payload, 2)[0])
            self._reply(h + payload[:2] + self._pack(pid))

    def _pack(self, pid: int) -> bytes:
        p = PARAMS[pid]
        value = self.values[pid]
        return struct.pack(p.fmt, value if p.is_float else int(value))

    def _write(self, pid: int, value: float) -> None:
        self.values[pid] = value
        self._on_write(PARAMS[pid].group, PARAMS[pid].name, value)

    def _misc(self, h: bytes, payload: bytes) -> None:
        cmd = payload[0]
        if cmd == 0x00:
            parts = payload[1:].split(b"\x00", 2)
            if len(parts) < 3 or not parts[2]:
                return
            group, name, rest = (
                parts[0].decode(errors="replace"),
                parts[1].decode(errors="replace"),
                parts[2],
            )
            prefix = h + payload[: 1 + len(parts[0]) + 1 + len(parts[1]) + 1]
            pid = PARAM_IDS.get((group, name))
            if pid is None:
                self._reply(prefix + bytes((ENOENT,)))
                return
            p = PARAMS[pid]
            if p.type_byte & PARAM_READ_ONLY:
                self._reply(prefix + bytes((EACCES,)))
                return
            size = struct.calcsize(p.fmt)
            if (rest[0] & 0x0F) != (p.type_byte & 0x0F) or len(rest) < 1 + size:
                self._reply(prefix + bytes((EINVAL,)))
                return
            self._write(pid, struct.unpack_from(p.fmt, rest, 1)[0])
            self._reply(prefix + b"\x00")
            self._reply(b"\x2f" + struct.pack("<BH", 1, pid) + self._pack(pid))
            return
        if len(payload) < 3:
            return
        pid = struct.unpack_from("<H", payload, 1)[0]
        idb = payload[:3]
        if pid >= len(PARAMS):
            self._reply(h + idb + bytes((ENOENT,)))
            return
        p = PARAMS[pid]
        persistent = bool(p.type_byte & PARAM_EXTENDED)
        if cmd in (0x07, 0x02):
            if cmd == 0x02:
                self._reply(h + idb + bytes((1 if persistent else 0,)))
            elif persistent:
                self._reply(h + idb + b"\x00\x01")
            else:
                self._reply(h + idb + bytes((ENOENT,)))
        elif cmd in (0x08, 0x06):
            default = struct.pack(p.fmt, p.default if p.is_float else int(p.default))
            self._reply(h + idb + (b"\x00" if cmd == 0x08 else b"") + default)
        elif cmd in (0x03, 0x05):
            if persistent and cmd == 0x03:
                self.stored[pid] = self.values[pid]
            elif persistent:
                self.stored.pop(pid, None)
            self._reply(h + idb + (b"\x00" if persistent else bytes((ENOENT,))))
        elif cmd == 0x04:
            if not persistent:
                self._reply(h + idb + bytes((ENOENT,)))
            else:
                default = struct.pack(p.fmt, p.default if p.is_float else int(p.default))
                if pid in self.stored:
                    value = self.stored[pid]
                    self._reply(
                        h
                        + idb
                        + b"\x01"
                        + default
                        + struct.pack(p.fmt, value if p.is_float else int(value))
                    )
                else:
                    self._reply(h + idb + b"\x00" + default)
