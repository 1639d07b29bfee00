"""Fault rehearsal: fly a mission on the simulator under every fault and signal, check each run.

``rrtapf rehearse MISSION...`` runs ``rrtapf fly MISSION --sim`` once per case, as separate
processes exactly as an operator would, and checks what a real flight must guarantee:

- every UAV ends on the floor by the simulator's ground truth, and none crashed;
- no traceback, whatever happened;
- the log is readable and holds an outcome, the printed summary says the same outcome, and the
  exit status matches it (0 only for ``completed``; 128 + N after signal N; 1 otherwise);
- ``completed`` only when every UAV reached the goal;
- a signal before the landing is reported as ``interrupted`` (during the landing it changes
  nothing: the UAVs are already coming down, and the outcome stays that of the navigation).

Cases: each fault kind (link drop, a 0.3 s radio stall, 50 % packet loss, 50 ms latency,
Lighthouse loss, low battery) at several times and UAV indices, and SIGINT, SIGTERM, SIGHUP and a
double SIGINT in every phase (connect, preflight, takeoff, navigate, land). ``--quick`` runs a
handful (the CI subset).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rrtapf_flight.errors import UsageError

FAULTS = ("drop", "stall=0.3", "loss=0.5", "latency=0.05", "lighthouse-loss", "low-battery=3.0")
"""The ``--sim-fault`` kinds rehearsed (with their values)."""
FAULT_TIMES_S = (0.5, 3.0, 6.0)
PHASES = ("connect", "preflight", "takeoff", "navigate", "land")
SIGNALS = (("SIGINT", 1), ("SIGTERM", 1), ("SIGHUP", 1), ("SIGINT", 2))
"""(signal, how many times); a second SIGINT stops every motor."""
DOWN_M = 0.1
"""A UAV whose last ground truth is below this is on the floor (the last record is written as
the runner sees it down, a few millimetres before it rests)."""
RUN_TIMEOUT_S = 240.0


@dataclass(frozen=True)
class Case:
    mission: str
    """Path of the mission file."""
    fault: str | None = None
    """A ``--sim-fault`` argument (INDEX:KIND[=VALUE]@S)."""
    signal_name: str | None = None
    signal_count: int = 1
    phase: str | None = None
    """The phase in which the signal is sent (it is sent when the log shows the phase)."""

    @property
    def label(self) -> str:
        name = Path(self.mission).stem
        if self.fault:
            return f"{name} {self.fault}"
        if self.signal_name:
            times = f"{self.signal_count}x" if self.signal_count > 1 else ""
            return f"{name} {times}{self.signal_name}@{self.phase}"
        return f"{name} (no fault)"


@dataclass
class CaseResult:
    case: Case
    exit_status: int | None
    outcome: str | None
    log_path: str | None = None
    problems: list[str] = field(default_factory=list)
    duration_s: float = 0.0
    uavs_down: int = 0
    uavs: int = 0

    @property
    def ok(self) -> bool:
        return not self.problems

    def as_dict(self) -> dict[str, Any]:
        return {
            "case": self.case.label,
            "log": self.log_path,
            "exit_status": self.exit_status,
            "outcome": self.outcome,
            "ok": self.ok,
            "problems": self.problems,
            "duration_s": self.duration_s,
            "uavs_down": self.uavs_down,
            "uavs": self.uavs,
        }


def _uav_count(mission: str) -> int:
    from rrtapf_flight.mission import load_mission

    return len(load_mission(mission).uavs)


def cases(missions: Sequence[str], quick: bool = False) -> list[Case]:
    """The rehearsal matrix (``quick``: the CI subset, first mission only)."""
    if quick:
        first = missions[0]
        last = _uav_count(first) - 1
        return [
            Case(first, fault=f"{last}:drop@3"),
            Case(first, fault="0:stall=0.3@2"),
            Case(first, fault=f"{last}:lighthouse-loss@3"),
            Case(first, fault="0:low-battery=3.0@1"),
            Case(first, signal_name="SIGTERM", phase="preflight"),
            Case(first, signal_name="SIGINT", signal_count=2, phase="navigate"),
        ]
    out = []
    for mission in missions:
        n = _uav_count(mission)
        indices = sorted({0, n // 2, n - 1})
        out += [
            Case(mission, fault=f"{i}:{kind}@{t:g}")
            for kind in FAULTS
            for t in FAULT_TIMES_S
            for i in indices
        ]
        out += [
            Case(mission, signal_name=name, signal_count=count, phase=phase)
            for phase in PHASES
            for name, count in SIGNALS
        ]
    return out


def _phases(log_path: Path) -> list[str]:
    from rrtapf_flight.flightlog import read_flight_log

    try:
        return [
            m["phase"]
            for m in read_flight_log(log_path).messages("/rrtapf/phase")
            if m.get("uav_id") is None
        ]
    except Exception:  # noqa: BLE001 - the file is being written, or not yet there
        return []


def _send_signals(process: subprocess.Popen, case: Case, log_path: Path) -> str | None:
    """Send the case's signal once the log shows its phase; what went wrong, or None."""
    deadline = time.monotonic() + RUN_TIMEOUT_S / 2
    while time.monotonic() < deadline and process.poll() is None:
        if case.phase in _phases(log_path):
            signum = signal.Signals[case.signal_name or "SIGINT"]
            for k in range(case.signal_count):
                if k:
                    time.sleep(0.3)
                process.send_signal(signum)
            return None
        time.sleep(0.02)
    return f"the run never reached the {case.phase} phase"


def expected_exit(outcome: str | None, signal_name: str | None) -> set[int]:
    if outcome == "completed":
        return {0}
    if outcome == "interrupted":
        return {128 + int(signal.Signals[signal_name])} if signal_name else set()
    return {1}


def run_case(case: Case, workdir: Path) -> CaseResult:
    """Fly one case and check it (see the module docstring)."""
    from rrtapf_flight.flightlog import read_flight_log

    log_path = workdir / (case.label.replace(" ", "_").replace(":", "-") + ".mcap")
    command = [
        sys.executable,
        "-m",
        "rrtapf_flight.cli",
        "fly",
        case.mission,
        "--sim",
        "--quiet",
        "--json",
        "--log",
        str(log_path),
    ]
    if case.fault:
        command += ["--sim-fault", case.fault]
    started = time.monotonic()
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    problems = []
    if case.signal_name:
        missed = _send_signals(process, case, log_path)
        if missed:
            problems.append(missed)
    try:
        out, err = process.communicate(timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        problems.append(f"no exit within {RUN_TIMEOUT_S:g} s")
    result = CaseResult(
        case, process.returncode, None, str(log_path), problems, time.monotonic() - started
    )
    if "Traceback" in err:
        problems.append("traceback: " + err.strip().splitlines()[-1])
    try:
        log = read_flight_log(log_path)
    except Exception as exc:  # noqa: BLE001 - reported as the problem it is
        problems.append(f"log unreadable: {exc}")
        return result
    outcome = log.outcome()
    result.outcome = outcome["status"] if outcome else None
    if outcome is None:
        problems.append("the log has no outcome")
    _check_summary(out, result)
    _check_truth(log, result)
    if case.signal_name and case.phase != "land" and result.outcome != "interrupted":
        problems.append(
            f"{case.signal_name} in {case.phase} ended {result.outcome}, not interrupted"
        )
    if process.returncode not in expected_exit(result.outcome, case.signal_name):
        problems.append(f"exit status {process.returncode} for outcome {result.outcome}")
    return result


def _check_summary(stdout: str, result: CaseResult) -> None:
    text = stdout.strip()
    if not text:
        return  # stopped before takeoff: one line on stderr, no summary
    try:
        summary = json.loads(text)
    except json.JSONDecodeError:
        result.problems.append("the summary is not one JSON document")
        return
    if summary["outcome"] != result.outcome:
        result.problems.append(f"summary says {summary['outcome']}, log says {result.outcome}")
    missed = [u for u, facts in summary["uavs"].items() if not facts["reached_goal"]]
    if summary["outcome"] == "completed" and missed:
        result.problems.append(f"completed, but not at the goal: {', '.join(missed)}")


def _check_truth(log: Any, result: CaseResult) -> None:
    """Every UAV on the floor, none crashed, by the simulator's ground truth."""
    ids = [u["id"] for u in (log.mission_dict or {}).get("uavs", [])]
    result.uavs = len(ids)
    for uav in ids:
        track = log.truth(uav)
        if not len(track.t_ns):
            result.uavs_down += 1  # nothing flew: truth is recorded from takeoff on
            continue
        z = float(track.position_m[-1][2])
        if any(track.crashed):
            result.problems.append(f"{uav} crashed (ground truth)")
        if not z < DOWN_M or not math.isfinite(z):
            result.problems.append(f"{uav} last seen {z:.2f} m up (ground truth)")
        else:
            result.uavs_down += 1


def select(todo: Sequence[Case], labels: Sequence[str]) -> list[Case]:
    """The cases of ``todo`` whose label is one of ``labels``, in matrix order; a label that
    names no case is a :class:`UsageError` naming it and the labels there are."""
    known = {c.label for c in todo}
    for label in labels:
        if label not in known:
            raise UsageError(
                f"--case {label!r}: no such case (there are {len(known)}, e.g. "
                f"{', '.join(repr(c.label) for c in todo[:2])}; --list prints them)"
            )
    wanted = set(labels)
    return [c for c in todo if c.label in wanted]


def rehearse(
    missions: Sequence[str],
    quick: bool = False,
    jobs: int = 2,
    progress: Any = None,
    logs_dir: str | None = None,
    only: Sequence[str] = (),
) -> list[CaseResult]:
    """Run every case (``only``: the cases of those labels), ``jobs`` at a time;
    ``progress(result)`` after each. ``logs_dir`` keeps every run's flight log there (named
    after its case); None: a temporary directory, from which the log of a failed case is kept
    in ``$TMPDIR/rrtapf-rehearse-failed``."""
    todo = cases(missions, quick)
    if only:
        todo = select(todo, only)
    with tempfile.TemporaryDirectory(prefix="rrtapf-rehearse-") as tmp:
        where = Path(logs_dir) if logs_dir is not None else Path(tmp)
        where.mkdir(parents=True, exist_ok=True)
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            results = []
            for result in pool.map(lambda c: run_case(c, where), todo):
                if logs_dir is None and not result.ok:
                    _keep_log(result)
                results.append(result)
                if progress is not None:
                    progress(result)
    return results


def _keep_log(result: CaseResult) -> None:
    """A failed case's log outlives the temporary directory (its path is in the result)."""
    if result.log_path is None or not Path(result.log_path).exists():
        return
    kept = Path(tempfile.gettempdir()) / "rrtapf-rehearse-failed"
    kept.mkdir(exist_ok=True)
    target = kept / Path(result.log_path).name
    shutil.copyfile(result.log_path, target)
    result.log_path = str(target)


def table(results: Sequence[CaseResult]) -> str:
    """The results as a markdown table (docs/flight.md holds one)."""
    lines = ["| case | exit | outcome | UAVs down | result |", "| --- | --- | --- | --- | --- |"]
    for r in results:
        verdict = "ok" if r.ok else "FAIL: " + "; ".join(r.problems)
        lines.append(
            f"| {r.case.label} | {r.exit_status} | {r.outcome} | "
            f"{r.uavs_down}/{r.uavs} | {verdict} |"
        )
    passed = sum(r.ok for r in results)
    lines.append("")
    lines.append(f"{passed} of {len(results)} runs passed every check.")
    return "\n".join(lines)
