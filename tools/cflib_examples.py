"""Run cflib example scripts, unmodified, against a fresh simulated Crazyflie each, and say by
ground truth what the drone did.

    python tools/cflib_examples.py [--timeout S] [--sigint-after S] SCRIPT.py [SCRIPT.py ...]

The scripts come from a checkout of bitcraze/crazyflie-lib-python (``examples/``); each runs
with ``CFLIB_URI=udp://127.0.0.1:19850`` in its own directory, against a new simulator (so no
commander priority is left held by an earlier script's ``close_link``).  Per script: the exit
status, the last line it printed, and the drone's ground truth while it ran (highest point,
x/y extent, yaw range, where it ended, whether it crashed or was locked).  ``--sigint-after``
stops scripts that run until Ctrl-C (``supervisor/reading_supervisor.py``).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from rrtapf_flight.sim import SimDroneSpec, SimServer

PORT = 19850


def _watch(server: SimServer, stop: threading.Event, out: list) -> None:
    while not stop.is_set():
        out.append(server.ground_truth()[0])
        time.sleep(0.05)


def run(script: Path, timeout_s: float, sigint_after_s: float | None) -> dict:
    with SimServer([SimDroneSpec(start_m=(0.0, 0.0, 0.0))], base_port=PORT) as server:
        truth: list = []
        stop = threading.Event()
        watcher = threading.Thread(target=_watch, args=(server, stop, truth), daemon=True)
        watcher.start()
        env = dict(os.environ, CFLIB_URI=f"udp://127.0.0.1:{PORT}", PYTHONUNBUFFERED="1")
        proc = subprocess.Popen(
            [sys.executable, str(script.resolve())],
            cwd=script.parent,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            try:
                output, _ = proc.communicate(timeout=sigint_after_s or timeout_s)
            except subprocess.TimeoutExpired:
                if sigint_after_s is None:
                    raise
                proc.send_signal(signal.SIGINT)  # communicate again: no output is lost
                output, _ = proc.communicate(timeout=timeout_s)
            status = str(proc.returncode)
        except subprocess.TimeoutExpired:
            proc.kill()
            output, _ = proc.communicate()
            status = f"timed out after {timeout_s:.0f} s"
        stop.set()
        watcher.join()
        events = [e for _, e in server.events(0)]
    lines = [line for line in output.splitlines() if line.strip()]
    z = [t.position_m[2] for t in truth]
    return {
        "script": str(script),
        "status": status,
        "last_line": lines[-1] if lines else "",
        "max_z_m": max(z, default=0.0),
        "x_m": (min(t.position_m[0] for t in truth), max(t.position_m[0] for t in truth)),
        "y_m": (min(t.position_m[1] for t in truth), max(t.position_m[1] for t in truth)),
        "yaw_deg": (
            min(math.degrees(t.yaw_rad) for t in truth),
            max(math.degrees(t.yaw_rad) for t in truth),
        ),
        "end_m": truth[-1].position_m,
        "crashed": any(t.crashed for t in truth),
        "locked": any(t.locked for t in truth),
        "events": events,
    }


def _report(r: dict) -> str:
    def span(lo_hi: tuple[float, float]) -> str:
        return f"{lo_hi[0]:+.2f}..{lo_hi[1]:+.2f}"

    end = ", ".join(f"{v:+.2f}" for v in r["end_m"])
    return (
        f"{r['script']}\n  exit {r['status']}; last line: {r['last_line'][:100]}\n"
        f"  ground truth: max height {r['max_z_m']:.2f} m, x {span(r['x_m'])} m, "
        f"y {span(r['y_m'])} m, yaw {span(r['yaw_deg'])} deg, ended at ({end}) m"
        f"{', CRASHED' if r['crashed'] else ''}{', LOCKED' if r['locked'] else ''}\n"
        f"  simulator events: {', '.join(r['events']) or 'none'}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scripts", nargs="+", type=Path)
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per script")
    parser.add_argument(
        "--sigint-after",
        type=float,
        default=None,
        help="send Ctrl-C to a script still running after this many seconds",
    )
    args = parser.parse_args(argv)
    for script in args.scripts:
        if not script.is_file():
            print(f"{script}: no such file", file=sys.stderr)
            return 2
    for script in args.scripts:
        print(_report(run(script, args.timeout, args.sigint_after)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
