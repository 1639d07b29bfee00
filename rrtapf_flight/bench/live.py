"""What the live view costs the 50 Hz loop: no viewer, a viewer, a viewer that stops reading.

Run: ``python -m rrtapf_flight.bench.live [--mission swarm10] [--runs 2] [--json]``.

Each mode flies the mission in ``--sim`` with ``--live`` on a free loopback port (the first mode
without it) while :class:`FoxgloveViewer`, a Foxglove WebSocket client (protocol
``foxglove.sdk.v1``) in a process of its own, as a real viewer is, subscribes to every channel:
it reads everything (``viewer``), or subscribes and then never reads again (``stalled viewer``:
its socket buffers fill, the server drops its oldest messages). Printed per mode, medians over
the runs: the loop's period error (p50 / p99 / max), compute per tick (p50 / p99), overruns, and
the messages the reading viewer received.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.bench.flight import load_bench_mission
from rrtapf_flight.runner.flight import FlightOptions, fly_mission
from rrtapf_flight.runner.summary import summarize

MODES = ("no viewer", "viewer", "stalled viewer")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class FoxgloveViewer:
    """A Foxglove WebSocket client in a thread: connects (retrying until the server is up),
    subscribes to every channel advertised and counts the messages per topic until the server
    goes away. ``stall``: stop reading once subscribed (a viewer on a frozen laptop)."""

    def __init__(self, port: int, *, stall: bool = False, give_up_s: float = 60.0) -> None:
        self.port = port
        self.stall = stall
        self.counts: dict[str, int] = {}
        self.server_name: str | None = None
        self._give_up_s = give_up_s
        self._done = threading.Event()
        self._thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self._thread.start()

    async def _run(self) -> None:
        import websockets

        deadline = time.monotonic() + self._give_up_s
        while time.monotonic() < deadline and not self._done.is_set():
            try:
                async with websockets.connect(
                    f"ws://127.0.0.1:{self.port}", subprotocols=["foxglove.sdk.v1"], max_queue=1
                ) as ws:
                    await self._receive(ws)
                return
            except OSError:
                await asyncio.sleep(0.05)

    async def _receive(self, ws: Any) -> None:
        import websockets

        topics: dict[int, str] = {}
        subscribed: list[int] = []
        try:
            async for frame in ws:
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message["op"] == "serverInfo":
                        self.server_name = message["name"]
                    elif message["op"] == "advertise":
                        new = []
                        for channel in message["channels"]:
                            topics[channel["id"]] = channel["topic"]
                            new.append({"id": len(subscribed), "channelId": channel["id"]})
                            subscribed.append(channel["id"])
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                        if self.stall:
                            while not self._done.is_set():  # hold the connection, read nothing
                                await asyncio.sleep(0.1)
                            return
                elif frame[0] == 1:  # MessageData: opcode, subscription id (u32), time, data
                    topic = topics[subscribed[int.from_bytes(frame[1:5], "little")]]
                    self.counts[topic] = self.counts.get(topic, 0) + 1
        except websockets.ConnectionClosed:
            pass

    def close(self) -> None:
        self._done.set()
        self._thread.join(timeout=30)


def _viewer_process(port: int, stall: bool) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rrtapf_flight.bench.live",
            "--viewer",
            str(port),
            *(["--stall"] if stall else []),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )


def run_one(mission_name: str, mode: str) -> dict[str, Any]:
    mission = load_bench_mission(mission_name)
    port = free_port()
    viewer = None if mode == "no viewer" else _viewer_process(port, mode == "stalled viewer")
    received = 0
    try:
        with tempfile.TemporaryDirectory() as tmp:
            options = FlightOptions(
                sim=True,
                status=False,
                log_path=str(Path(tmp) / "b.mcap"),
                live=None if viewer is None else ("127.0.0.1", port),
            )
            report = fly_mission(mission, options)
    finally:
        if viewer is not None and mode == "stalled viewer":
            viewer.kill()  # it reads nothing, so it would not notice the server go
            viewer.wait()
        elif viewer is not None:
            out, _ = viewer.communicate(timeout=60)
            received = sum(json.loads(out or "{}").values())
    loop = summarize(report)["loop"]
    if loop is None:
        raise RuntimeError(f"{mission_name}: the flight did not navigate ({report.message})")
    return {
        "outcome": report.outcome,
        "period_error_ms": [loop["period_error_ms"][q] for q in ("p50", "p99", "max")],
        "compute_ms": [loop["compute_ms"][q] for q in ("p50", "p99")],
        "overruns": loop["overruns"],
        "viewer_messages": received,
    }


def run(mission_name: str, runs: int) -> dict[str, dict[str, Any]]:
    results: dict[str, list[dict[str, Any]]] = {mode: [] for mode in MODES}
    for _ in range(runs):
        for mode in MODES:  # interleaved, so that the machine's drift hits every mode alike
            results[mode].append(run_one(mission_name, mode))
    summary = {}
    for mode, rows in results.items():
        summary[mode] = {
            "runs": len(rows),
            "outcomes": [r["outcome"] for r in rows],
            "period_error_ms": np.median([r["period_error_ms"] for r in rows], axis=0).tolist(),
            "compute_ms": np.median([r["compute_ms"] for r in rows], axis=0).tolist(),
            "overruns": float(np.median([r["overruns"] for r in rows])),
            "viewer_messages": float(np.median([r["viewer_messages"] for r in rows])),
        }
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mission", default="swarm10")
    parser.add_argument("--runs", type=int, default=2, help="flights per mode")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--viewer", type=int, metavar="PORT", help=argparse.SUPPRESS)
    parser.add_argument("--stall", action="store_true", help=argparse.SUPPRESS)
    ns = parser.parse_args(argv)
    if ns.viewer is not None:  # the viewer process: counts until the server goes away
        viewer = FoxgloveViewer(ns.viewer, stall=ns.stall)
        viewer._thread.join()
        print(json.dumps(viewer.counts))
        return 0
    summary = run(ns.mission, ns.runs)
    if ns.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"{ns.mission}, {ns.runs} flight(s) per mode, medians")
    print(
        f"{'mode':<16} {'period error p50/p99/max ms':>28} {'compute p50/p99 ms':>19} "
        f"{'overruns':>8} {'viewer msgs':>11}"
    )
    for mode, s in summary.items():
        pe, cp = s["period_error_ms"], s["compute_ms"]
        print(
            f"{mode:<16} {pe[0]:>10.2f} {pe[1]:>7.2f} {pe[2]:>8.2f} {cp[0]:>10.2f} "
            f"{cp[1]:>7.2f} {s['overruns']:>8.0f} {s['viewer_messages']:>11.0f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
