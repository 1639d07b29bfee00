"""A command run without the right to real-time scheduling, for the tests of a refused
``--realtime-priority``: Linux refuses ``SCHED_FIFO`` without ``CAP_SYS_NICE`` and with an
rtprio limit of 0; a process that has the capability (root, file or ambient capabilities)
drops it first, with util-linux ``setpriv``."""

from __future__ import annotations

import os
import shutil


def has_cap_sys_nice() -> bool:
    """CAP_SYS_NICE (bit 23) in this process's effective capabilities."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("CapEff:"):
                return bool(int(line.split()[1], 16) >> 23 & 1)
    return False


def without_cap_sys_nice(command: list[str]) -> list[str] | None:
    """``command`` as it runs without CAP_SYS_NICE (prefixed with ``setpriv`` where this
    process has it); None where it has it and there is no ``setpriv``."""
    if not has_cap_sys_nice():
        return command
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        return None
    drop = ["--inh-caps=-sys_nice", "--ambient-caps=-sys_nice"]
    if os.geteuid() == 0:
        drop.append("--bounding-set=-sys_nice")
    return [setpriv, *drop, "--", *command]
