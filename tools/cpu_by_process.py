"""CPU used by each rrtapf process (flight, link workers, simulator) over a window.

    python tools/cpu_by_process.py [SECONDS]

Run it while a flight runs (e.g. ``rrtapf fly missions/swarm30.yaml --sim`` in another
terminal): it reads user + system time of every process whose command line names rrtapf from
``/proc/PID/stat`` at the start and the end of the window (default 1.5 s) and prints each one's
share of one core, busiest first, and the total (a 2-core machine has 200 %). Linux only.
"""

from __future__ import annotations

import os
import sys
import time


def _rrtapf_processes() -> dict[int, tuple[int, str]]:
    """pid -> (CPU ticks used so far, command line)."""
    found = {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
            if not any(b"rrtapf" in arg for arg in argv):
                continue
            with open(f"/proc/{name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue  # the process ended meanwhile
        ticks = int(fields[11]) + int(fields[12])  # utime + stime
        found[int(name)] = (ticks, b" ".join(argv).decode(errors="replace")[:90])
    return found


def main(argv: list[str]) -> int:
    window_s = float(argv[0]) if argv else 1.5
    before = _rrtapf_processes()
    started = time.monotonic()
    time.sleep(window_s)
    after = _rrtapf_processes()
    elapsed = time.monotonic() - started
    per_tick = 1.0 / os.sysconf("SC_CLK_TCK")
    shares = sorted(
        ((after[pid][0] - before[pid][0]) * per_tick / elapsed * 100, pid, after[pid][1])
        for pid in after
        if pid in before
    )
    for share, pid, command in reversed(shares):
        print(f"{share:6.1f} %  {pid:>7}  {command}")
    print(f"{sum(s for s, _, _ in shares):6.1f} %  total")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
