"""Which MCAP writer the flight log uses, by measurement: hand-written, ``mcap``'s, foxglove-sdk's.

Run: ``python -m rrtapf_flight.bench.logwriter [--uavs 10] [--ticks 3000] [--kills 5]``
(needs the ``mcap``, ``zstandard`` and ``foxglove-sdk`` packages; ``pip install -e '.[test]'``).

Every writer gets the same already-encoded JSON messages of one 50 Hz tick of the runner with N
UAVs (the records of :mod:`rrtapf_flight.flightlog.bench`: per UAV two poses, a reference, a
setpoint and a ground-truth record; per tick the tick input, the forces and the loop timing), so
what differs is only the cost of appending them to the file. Printed per writer: the append cost
per tick (median, p95, p99 over ``--ticks`` ticks), the file size per minute of flight, and what a
``kill -9`` loses: a child process writes ticks in real time, is killed after a random 2-3 s,
and the log time of the last message the ``mcap`` library's streaming reader still reads is
compared with the kill time (median and worst over ``--kills`` kills).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rrtapf_flight.flightlog import channels as ch

TICK_NS = 20_000_000
WRITERS = ("hand-written", "mcap-zstd", "foxglove-zstd", "foxglove-unchunked", "flight log")
"""``hand-written``: our own writer of formats 1-2 (:mod:`rrtapf_flight.bench.handwritten_mcap`);
``foxglove-unchunked``: the writer the flight log uses since format 3; ``flight log``: that
writer behind the flight log's 100 ms reorder window (:class:`McapFile`), as a flight writes."""


def tick_messages(uavs: int, tick: int) -> list[tuple[str, bytes]]:
    """One tick's messages as (topic, JSON bytes), as the flight log writes them (its JSON
    channels only: the 3-D scene is foxglove-sdk's alone), read back with ``mcap``'s reader."""
    from mcap.reader import make_reader

    from rrtapf_flight.flightlog.writer import FlightLogWriter

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "tick.mcap"
        log = FlightLogWriter(path, run_info={})
        rng = np.random.default_rng(tick)
        ids = [f"cf{i}" for i in range(uavs)]
        pos = rng.uniform(0, 2, (uavs, 3))
        f2 = rng.normal(size=(uavs, 2))
        t = (tick + 1) * TICK_NS  # the first pose, 10 ms before the tick, at >= 0
        for k, uav in enumerate(ids):
            px, py, pz = pos[k].tolist()
            log.pose(t - 10_000_000, uav, px, py, pz, 0.01, -0.02, 0.0, 0.0, tick * 20)
            log.pose(t, uav, px, py, pz, 0.01, -0.02, 0.0, 0.0, tick * 20 + 10)
            log.reference(t, tick, uav, (px, py, pz), (0.1, 0.2, 0.0))
            log.setpoint(t, uav, (px, py, pz), 0.0, tick=tick)
            log.truth(t, uav, (px, py, pz), (0.1, 0.2, 0.0), False)
        log.tick_input(
            t,
            tick,
            ids,
            pos,
            pos * 0.1,
            np.zeros(uavs),
            [t] * uavs,
            [tick * 10] * uavs,
            [True] * uavs,
        )
        log.forces(
            t,
            tick,
            ids,
            f2,
            f2,
            f2,
            f2,
            perturbation=f2,
            unperturbed_norm=f2[:, 0],
            equilibrium=[False] * uavs,
        )
        log.loop(t, tick, 0.02, 0.0004, False, lateness_s=0.0001)
        log.close()
        with open(path, "rb") as stream:
            return [
                (channel.topic, message.data)
                for _, channel, message in make_reader(stream).iter_messages(log_time_order=False)
                if channel.message_encoding == ch.MESSAGE_ENCODING
            ]


class _Sink:
    """append(topic, t_ns, data) and close() over one of the compared writers."""

    def __init__(self, kind: str, path: Path) -> None:
        self.kind = kind
        topics = [c.topic for c in ch.CHANNELS]
        schemas = {c.topic: (c.schema_name, c.json_schema()) for c in ch.CHANNELS}
        if kind == "hand-written":
            from rrtapf_flight.bench.handwritten_mcap import JsonMcapFile

            self._file = JsonMcapFile(
                path,
                library="bench",
                metadata_name="rrtapf",
                metadata_items={},
                channels=[(t, *schemas[t]) for t in topics],
                flush_period_ns=100_000_000,
                buffer_bytes=1 << 16,
            )
            ids = self._file.ids
            self.append = lambda topic, t_ns, data: self._file.append_message(
                ids[topic], t_ns, data, False
            )
            self.close = self._file.close
        elif kind == "flight log":
            from rrtapf_flight.flightlog.mcapfile import McapFile

            self._file = McapFile(
                path,
                metadata_name="rrtapf",
                metadata_items={},
                channels=[(t, *schemas[t]) for t in topics],
                flush_period_ns=100_000_000,
            )
            self.append = self._file.append
            self.close = self._file.close
        elif kind == "mcap-zstd":
            from mcap.writer import CompressionType, Writer

            self._stream = open(path, "wb")  # noqa: SIM115
            writer = Writer(self._stream, compression=CompressionType.ZSTD)
            writer.start("", "bench")
            ids = {}
            for topic in topics:
                name, data = schemas[topic]
                sid = writer.register_schema(name, "jsonschema", data)
                ids[topic] = writer.register_channel(topic, "json", sid)

            def append(topic: str, t_ns: int, data: bytes) -> None:
                writer.add_message(ids[topic], t_ns, data, t_ns)

            def close() -> None:
                writer.finish()
                self._stream.close()

            self.append, self.close = append, close
        else:
            import foxglove
            from foxglove.mcap import MCAPWriteOptions

            self._ctx = ctx = foxglove.Context()
            options = (
                MCAPWriteOptions(use_chunks=False, compression=None)
                if kind == "foxglove-unchunked"
                else MCAPWriteOptions()
            )
            writer = foxglove.open_mcap(
                path, allow_overwrite=True, context=ctx, writer_options=options
            )
            chans = {
                topic: foxglove.Channel(
                    topic,
                    message_encoding="json",
                    context=ctx,
                    schema=foxglove.Schema(
                        name=schemas[topic][0], encoding="jsonschema", data=schemas[topic][1]
                    ),
                )
                for topic in topics
            }
            self._last_flush_ns = 0

            def append(topic: str, t_ns: int, data: bytes) -> None:
                chans[topic].log(data, log_time=t_ns)
                if t_ns - self._last_flush_ns >= 100_000_000:
                    self._last_flush_ns = t_ns
                    writer.flush()

            self._writer = writer
            self.append, self.close = append, writer.close


def _stats(samples_s: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_s) * 1e6
    return {f"p{q}_us": float(np.percentile(arr, q)) for q in (50, 95, 99)}


def measure_cost(kind: str, uavs: int, ticks: int) -> dict[str, float]:
    """Append cost per tick and bytes per minute of flight for one writer."""
    templates = [tick_messages(uavs, i) for i in range(8)]
    samples: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        sink = _Sink(kind, path)
        clock = time.perf_counter
        for i in range(ticks):
            messages = templates[i % len(templates)]
            t_ns = (i + 1) * TICK_NS
            t0 = clock()
            for topic, data in messages:
                sink.append(topic, t_ns, data)
            samples.append(clock() - t0)
        sink.close()
        size = path.stat().st_size
    result = _stats(samples)
    result["mb_per_minute"] = size / 1e6 * (60.0 / (ticks * TICK_NS * 1e-9))
    return result


def _child(kind: str, uavs: int, path: str) -> None:
    """Write ticks in real time until killed; log times are wall-clock ns."""
    templates = [tick_messages(uavs, i) for i in range(8)]
    sink = _Sink(kind, Path(path))
    print("ready", flush=True)
    next_t = time.monotonic()
    i = 0
    while True:
        for topic, data in templates[i % len(templates)]:
            sink.append(topic, time.time_ns(), data)
        i += 1
        next_t += TICK_NS * 1e-9
        time.sleep(max(0.0, next_t - time.monotonic()))


def last_readable_time_ns(path: Path) -> int:
    """Log time of the last message ``mcap``'s non-seeking reader still reads (0: none)."""
    from mcap.reader import NonSeekingReader

    last = 0
    with open(path, "rb") as stream:
        try:
            for _schema, _channel, message in NonSeekingReader(stream).iter_messages(
                log_time_order=False
            ):
                last = max(last, message.log_time)
        except Exception:  # noqa: BLE001 - a truncated file ends the stream somewhere
            pass
    return last


def measure_kill_loss(kind: str, uavs: int, kills: int, seed: int = 0) -> dict[str, float]:
    """Log time lost to ``kill -9``: kill time minus the last readable message's log time."""
    rng = random.Random(seed)
    losses_s: list[float] = []
    for k in range(kills):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"kill{k}.mcap"
            proc = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "rrtapf_flight.bench.logwriter",
                    "--child",
                    kind,
                    "--uavs",
                    str(uavs),
                    "--path",
                    str(path),
                ],
                stdout=subprocess.PIPE,
                text=True,
            )
            assert proc.stdout is not None
            proc.stdout.readline()
            time.sleep(rng.uniform(2.0, 3.0))
            killed_ns = time.time_ns()
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
            last = last_readable_time_ns(path)
            losses_s.append((killed_ns - last) * 1e-9 if last else math.inf)
    return {"median_s": float(np.median(losses_s)), "worst_s": float(max(losses_s))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--uavs", type=int, default=10)
    parser.add_argument("--ticks", type=int, default=3000, help="ticks timed per writer")
    parser.add_argument("--kills", type=int, default=5, help="kill -9 trials per writer")
    parser.add_argument("--writers", nargs="+", choices=WRITERS, default=list(WRITERS))
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--child", choices=WRITERS, help=argparse.SUPPRESS)
    parser.add_argument("--path", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child, args.uavs, args.path)
        return 0
    results = {}
    for kind in args.writers:
        results[kind] = measure_cost(kind, args.uavs, args.ticks)
        results[kind].update(
            {f"kill_loss_{k}": v for k, v in measure_kill_loss(kind, args.uavs, args.kills).items()}
        )
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print(f"{args.uavs} UAVs, {args.ticks} ticks, {args.kills} kills per writer")
    print(
        f"{'writer':<20} {'p50 us':>8} {'p95 us':>8} {'p99 us':>8} {'MB/min':>8} "
        f"{'kill loss median s':>19} {'worst s':>8}"
    )
    for kind, r in results.items():
        print(
            f"{kind:<20} {r['p50_us']:>8.1f} {r['p95_us']:>8.1f} {r['p99_us']:>8.1f} "
            f"{r['mb_per_minute']:>8.2f} {r['kill_loss_median_s']:>19.3f} "
            f"{r['kill_loss_worst_s']:>8.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
