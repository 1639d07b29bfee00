"""Run many seeds of the paper simulation in parallel worker processes, with a progress bar."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import TextIO

from rrtapf_flight.mission.model import Mission
from rrtapf_flight.papersim.scenario import PaperSimParams
from rrtapf_flight.papersim.sim import SeedResult, run_seed


class ProgressBar:
    """A one-line progress bar on a terminal stream; silent when the stream is not a TTY."""

    def __init__(self, total: int, label: str, stream: TextIO | None = None, width: int = 30):
        self.total = max(total, 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.done = 0
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, count: int = 1) -> None:
        self.done += count
        if not self.enabled:
            return
        filled = int(self.width * self.done / self.total)
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total}")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _run_one(job: tuple[Mission, int, PaperSimParams]) -> SeedResult:
    mission, seed, params = job
    return run_seed(mission, seed, params)


def run_seeds(
    mission: Mission,
    seeds: Sequence[int],
    params: PaperSimParams | None = None,
    workers: int | None = None,
    on_result: Callable[[SeedResult], None] | None = None,
) -> list[SeedResult]:
    """:func:`run_seed` for every seed, in ``workers`` processes (default: all CPUs).

    Results come back in seed order whatever the order they finish in; ``on_result`` is called
    as each one finishes (the progress bar).
    """
    params = params or PaperSimParams()
    workers = workers or os.cpu_count() or 1
    jobs = [(mission, int(s), params) for s in seeds]
    if workers <= 1 or len(jobs) <= 1:
        results = []
        for job in jobs:
            results.append(_run_one(job))
            if on_result:
                on_result(results[-1])
        return results
    by_seed: dict[int, SeedResult] = {}
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = [pool.submit(_run_one, job) for job in jobs]
        for future in futures:
            result = future.result()
            by_seed[result.seed] = result
            if on_result:
                on_result(result)
    return [by_seed[int(s)] for s in seeds]
