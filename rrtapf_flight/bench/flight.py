"""Benchmark of the 50 Hz flight loop: ``rrtapf fly --sim`` with 3, 10, 20 and 30 UAVs.

Flies ``missions/table3.yaml`` (3 UAVs), ``missions/swarm10.yaml`` (10), the first 20 UAVs of
``missions/swarm30.yaml`` (``swarm30:20``) and all 30 against the simulator in its own process,
through real cflib in the link worker processes (``--link-workers``, default one per five UAVs;
0: the links in the flight process), and prints the loop figures of issues 4 and 13:
achieved rate, period error (|period - 20 ms|: p50 / p99 / max), compute per tick (poses read,
monitors, APF, references: p50 / p99), the time to hand the setpoints to cflib, the age of the
pose each tick used, and the pose-to-setpoint latency (pose arrival to its setpoint sent).

It also times one navigator tick (the pure controller: follower, APF, references, setpoints)
for the same missions, in a tight loop and with a 19 ms sleep before each call, as the flight
loop sleeps: the difference is what cold caches cost after a sleep on the machine.

Two experiments of issue 8 follow. **Tracking**: Table III flown with the Crazyflie's PID
controller (which ignores the full-state setpoint's feed-forward, firmware
``position_controller_pid.c``: what position-only setpoints get) and with the Mellinger
controller (which uses it), and with the Mellinger controller and the raw acceleration
feed-forward (``control.accel_feedforward_smoothing: 0``); the horizontal tracking error is
reference minus ground truth, and the feed-forward's change from one tick to the next says
how much it swings (a Mellinger controller tilts the drone with it).
**Stall**: swarm10 over ``simradio://`` with one UAV's radio silent for 0.3 s: the period
error of the nine others' setpoints as they were handed to cflib (their senders are not held
up) and as they reached the drones (the kernel's receive time at the simulator's socket,
``sim.arrival``: after cflib's radio driver thread sent each, without the simulator's own
wake-up delay), and the pose-to-setpoint latency (which the phase's hold adds to);
the same flight without the stall; and with the stall and ``control.setpoint_phase: 0`` (each
setpoint leaves as soon as its tick computed it, as before the phase: the period the drones
see then jitters with the tick's work); and with the stall and ``--realtime-priority 0`` (the
workers' pumps under normal scheduling, as before ``SCHED_FIFO``: they wait for a core when a
release comes).

    python -m rrtapf_flight.bench.flight [--missions table3 swarm10 swarm30:20 swarm30]
        [--link-workers N] [--in-process] [--skip-experiments] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.controller.navigator import Navigator
from rrtapf_flight.flightlog import read_flight_log
from rrtapf_flight.link.realtime import DEFAULT_PRIORITY
from rrtapf_flight.mission import load_mission
from rrtapf_flight.planning.plan import plan_mission
from rrtapf_flight.runner.flight import RELEASED_UNDER, FlightOptions, fly_mission
from rrtapf_flight.runner.summary import summarize
from rrtapf_flight.sim import LinkDrop, SimProcess, SimServer, arrival

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


DEFAULT_MISSIONS = ("table3", "swarm10", "swarm30:20", "swarm30")


def load_bench_mission(spec: str) -> Any:
    """``NAME`` (``missions/NAME.yaml``) or ``NAME:N`` (its first N UAVs), optionally
    ``@HZ``: poses at HZ (``swarm30@100``: what the loop does with 100 Hz poses, which 30
    real UAVs get only from ten Crazyradios)."""

    spec, _, pose_hz = spec.partition("@")
    name, _, count = spec.partition(":")
    mission = load_mission(str(MISSIONS / f"{name}.yaml"))
    if count:
        mission = replace(mission, uavs=mission.uavs[: int(count)])
    if pose_hz:
        mission = replace(mission, control=replace(mission.control, pose_rate_hz=float(pose_hz)))
    return mission


def run_one(
    mission_name: str, in_process: bool = False, link_workers: int | None = None
) -> dict[str, Any]:
    """One ``--sim`` flight; ``in_process``: the simulator as a thread of this process (what
    ``fly --sim`` avoids), for comparison."""
    mission = load_bench_mission(mission_name)
    with tempfile.TemporaryDirectory() as tmp:
        options = FlightOptions(
            sim=True,
            status=False,
            log_path=str(Path(tmp) / "bench.mcap"),
            link_workers=link_workers,
        )
        if in_process:
            with SimServer.from_mission(mission) as sim:
                report = fly_mission(mission, options, sim_server=sim)
        else:
            report = fly_mission(mission, options)
    loop = summarize(report)["loop"]
    if loop is None:
        raise RuntimeError(f"{mission_name}: the flight did not navigate ({report.message})")

    def quantiles(key: str, *names: str) -> list[float]:
        return [loop[key][name] for name in names]

    return {
        "mission": mission_name,
        "uavs": len(mission.uavs),
        "outcome": report.outcome,
        "ticks": loop["ticks"],
        "rate_hz": loop["rate_hz"],
        "period_error_ms": quantiles("period_error_ms", "p50", "p99", "max"),
        "compute_ms": quantiles("compute_ms", "p50", "p99"),
        "send_ms": quantiles("send_ms", "p50", "p99"),
        "pose_age_ms": quantiles("pose_age_ms", "p50", "p99"),
        "pose_to_setpoint_ms": quantiles("pose_to_setpoint_ms", "p50", "p99"),
        "overruns": loop["overruns"],
        "pose_period_ms": 1000.0 / mission.control.pose_rate_hz,
    }


def navigator_tick_us(
    mission_name: str, repetitions: int = 300, sleep_s: float = 0.0
) -> list[float]:
    """Median and p95 (microseconds) of one Navigator.tick, perfectly tracked UAVs."""
    mission = load_bench_mission(mission_name)
    navigator = Navigator(mission, [p.smooth_path_m for p in plan_mission(mission)], mission.seed)
    measured = mission.starts_m()[:, :2].copy()
    everyone = np.ones(len(mission.uavs), dtype=bool)
    times = []
    for _ in range(repetitions):
        if sleep_s:
            time.sleep(sleep_s)
        started = time.perf_counter()
        out = navigator.tick(measured, everyone, everyone)
        times.append(time.perf_counter() - started)
        measured = out.references.position_m.copy()
    return [float(np.percentile(times, q) * 1e6) for q in (50, 95)]


def run(
    missions: tuple[str, ...] = DEFAULT_MISSIONS,
    in_process: bool = False,
    link_workers: int | None = None,
) -> list[dict[str, Any]]:
    rows = []
    for name in missions:
        row = run_one(name, in_process, link_workers)
        row["tick_hot_us"] = navigator_tick_us(name)
        row["tick_after_sleep_us"] = navigator_tick_us(name, sleep_s=0.019)
        rows.append(row)
    return rows


def tracking_error_m(log_path: Path) -> np.ndarray:
    """Horizontal |reference - ground truth| of every UAV at every logged reference."""
    log = read_flight_log(log_path)
    errors = []
    for uav in {r["uav_id"] for r in log.messages("/rrtapf/reference")}:
        truth = log.truth(uav)
        refs = [r for r in log.messages("/rrtapf/reference") if r["uav_id"] == uav]
        t_ref = np.array([r["log_time_ns"] for r in refs])
        xy_ref = np.array([[r["x_m"], r["y_m"]] for r in refs])
        k = np.clip(np.searchsorted(truth.t_ns, t_ref), 0, len(truth.t_ns) - 1)
        errors.append(np.hypot(*(xy_ref - np.asarray(truth.position_m)[k, :2]).T))
    return np.concatenate(errors)


def feed_forward_changes_mps2(log_path: Path) -> np.ndarray:
    """|change of the acceleration feed-forward| from one streamed setpoint to the next, every
    UAV's."""
    log = read_flight_log(log_path)
    setpoints = [s for s in log.messages("/rrtapf/setpoint") if s["kind"] == "full_state"]
    changes = []
    for uav in {s["uav_id"] for s in setpoints}:
        a = np.array([[s["ax_mps2"], s["ay_mps2"]] for s in setpoints if s["uav_id"] == uav])
        changes.append(np.hypot(*np.diff(a, axis=0).T))
    return np.concatenate(changes)


TRACKING_VARIANTS = (
    ("pid", "pid", None),
    ("mellinger", "mellinger", None),
    ("mellinger, raw feed-forward", "mellinger", 0.0),
)
"""(label, ``control.onboard_controller``, ``control.accel_feedforward_smoothing_s`` or None
for the mission's): the tracking experiment's flights."""


def tracking(
    variants: tuple[tuple[str, str, float | None], ...] = TRACKING_VARIANTS,
) -> list[dict[str, Any]]:
    """Table III with each variant: tracking error mean and p95 (cm), and the feed-forward's
    tick-to-tick change (m/s^2)."""

    mission = load_mission(str(MISSIONS / "table3.yaml"))
    rows = []
    for label, controller, smoothing_s in variants:
        control = replace(mission.control, onboard_controller=controller)
        if smoothing_s is not None:
            control = replace(control, accel_feedforward_smoothing_s=smoothing_s)
        with tempfile.TemporaryDirectory() as tmp:
            log_path = Path(tmp) / "tracking.mcap"
            report = fly_mission(
                replace(mission, control=control),
                FlightOptions(sim=True, status=False, log_path=str(log_path)),
            )
            errors = tracking_error_m(log_path)
            changes = feed_forward_changes_mps2(log_path)
        rows.append(
            {
                "controller": label,
                "outcome": report.outcome,
                "mean_cm": float(errors.mean() * 100),
                "p95_cm": float(np.percentile(errors, 95) * 100),
                "max_cm": float(errors.max() * 100),
                "feed_forward_change_mps2": [
                    float(np.median(changes)),
                    float(np.percentile(changes, 99)),
                ],
                "feed_forward_change_over_half": float(np.mean(changes > 0.5)),
            }
        )
    return rows


STALL_FLIGHTS = (
    ("with_stall", "with stall", None, DEFAULT_PRIORITY, True),
    ("without", "without", None, DEFAULT_PRIORITY, False),
    ("with_stall_phase_0", "with stall, setpoint_phase 0", 0.0, DEFAULT_PRIORITY, True),
    ("with_stall_normal_scheduling", "with stall, --realtime-priority 0", None, 0, True),
)
"""(key, label, ``control.setpoint_phase`` or None for the mission's, the pumps'
``SCHED_FIFO`` priority, stalled?) of the stall experiment's flights, in flying order."""


def stall(stalled: int = 4, at_s: float = 3.0, duration_s: float = 0.3) -> dict[str, Any]:
    """swarm10 over simradio:// with UAV ``stalled`` silent for ``duration_s``, the same
    flight without the stall, with it at ``setpoint_phase`` 0, and with it under normal
    scheduling (:data:`STALL_FLIGHTS`): the setpoint period error of the others in each."""
    mission = load_mission(str(MISSIONS / "swarm10.yaml"))
    ids = [u.id for u in mission.uavs]
    others = [u for k, u in enumerate(ids) if k != stalled]
    fault = (int(at_s * mission.control.rate_hz), stalled, LinkDrop(duration_s=duration_s))
    out: dict[str, Any] = {"uavs": len(ids), "stalled": ids[stalled], "stall_s": duration_s}
    for name, _, phase, priority, stalls in STALL_FLIGHTS:
        flown = mission
        if phase is not None:
            flown = replace(mission, control=replace(mission.control, setpoint_phase=phase))
        with tempfile.TemporaryDirectory() as tmp, SimProcess.from_mission(flown) as sim:
            report = fly_mission(
                flown,
                FlightOptions(
                    sim=True,
                    status=False,
                    sim_link="radio",
                    sim_faults=(fault,) if stalls else (),
                    pump_priority=priority,
                    log_path=str(Path(tmp) / "stall.mcap"),
                ),
                sim_server=sim,
            )
            offset_s = -arrival.minus_monotonic_s(sim.time_s)
            arrivals = {uav: sim.setpoint_arrivals(k) for k, uav in enumerate(ids)}
            acks = {uav: sim.radio_ack_delays_s(k) for k, uav in enumerate(ids)}
            pumps = sorted(
                {
                    e["message"].split(RELEASED_UNDER, 1)[-1]
                    for e in read_flight_log(Path(tmp) / "stall.mcap").events()
                    if e["kind"] == "setpoint_scheduling"
                }
            )
        nav = report.navigation
        if nav is None:
            raise RuntimeError(f"stall: the flight did not navigate ({report.message})")

        def errors_ms(uavs: list[str], times: dict[str, Any], nav: Any = nav) -> np.ndarray:
            return np.array(
                [
                    abs(b - a - nav.nominal_period_s) * 1e3
                    for uav in uavs
                    for a, b in zip(times[uav], times[uav][1:], strict=False)
                ]
            )

        errors = errors_ms(others, nav.setpoint_sent_s)
        # the same setpoints at the drones: the arrivals matched to the hand-offs, on one clock
        handed = {uav: np.asarray(nav.setpoint_sent_s[uav]) - offset_s for uav in others}
        matched = {uav: _matched_arrivals(handed[uav], arrivals[uav]) for uav in others}
        at_drones = errors_ms(others, matched)
        delay_ms = 1e3 * np.concatenate(
            [matched[uav] - handed[uav][: len(matched[uav])] for uav in others]
        )
        ack_ms = 1e3 * np.array(
            [
                delay
                for uav in others
                for arrived, delay in acks[uav]
                if len(handed[uav]) and handed[uav][0] <= arrived <= handed[uav][-1]
            ]
        )
        loop = summarize(report)["loop"]
        out[name] = {
            "outcome": report.outcome,
            "others_period_error_ms": [float(np.percentile(errors, q)) for q in (50, 99)]
            + [float(errors.max())],
            "others_arrival_period_error_ms": [float(np.percentile(at_drones, q)) for q in (50, 99)]
            + [float(at_drones.max())],
            "hand_off_to_arrival_ms": [float(np.percentile(delay_ms, q)) for q in (50, 99)],
            "simulator_ack_delay_ms": [float(np.percentile(ack_ms, q)) for q in (50, 99)],
            "stalled_longest_gap_ms": float(
                errors_ms([ids[stalled]], nav.setpoint_sent_s).max() + nav.nominal_period_s * 1e3
            ),
            "loop_period_error_ms": [loop["period_error_ms"][k] for k in ("p50", "p99", "max")],
            "pose_to_setpoint_ms": [loop["pose_to_setpoint_ms"][k] for k in ("p50", "p99")],
            "pumps": pumps,
        }
    return out


def _matched_arrivals(handed_s: np.ndarray, arrivals_s: list[float]) -> np.ndarray:
    """The arrivals of the setpoints handed to cflib at ``handed_s`` (both on the simulator's
    clock): the first arrival at or after the first hand-off and the ones after it, one per
    hand-off (an acknowledged radio link delivers each, in order; the setpoints before, e.g.
    none, and after, the last one sent early before the landing, are left out)."""
    if len(handed_s) == 0:
        return np.zeros(0)
    arrivals = np.asarray(arrivals_s)
    first = int(np.searchsorted(arrivals, handed_s[0]))
    return arrivals[first : first + len(handed_s)]


def format_experiments(track: list[dict[str, Any]], stalled: dict[str, Any]) -> str:
    lines = ["", "tracking error |reference - ground truth|, Table III --sim (cm):"]
    for r in track:
        change = r["feed_forward_change_mps2"]
        lines.append(
            f"  {r['controller']:<28} mean {r['mean_cm']:.1f}  p95 {r['p95_cm']:.1f}  "
            f"max {r['max_cm']:.1f}; feed-forward change per tick p50/p99 {change[0]:.3f}/"
            f"{change[1]:.2f} m/s^2, over 0.5: {100 * r['feed_forward_change_over_half']:.1f} %"
            f"  ({r['outcome']})"
        )
    lines += [
        "",
        f"stall: swarm10 over simradio://, {stalled['stalled']} silent for "
        f"{stalled['stall_s']:g} s; the same flight without it; with it at setpoint_phase 0; "
        "with it under normal scheduling:",
    ]
    for name, label, *_ in STALL_FLIGHTS:
        run = stalled[name]
        others = "/".join(f"{v:.2f}" for v in run["others_period_error_ms"])
        arrived = "/".join(f"{v:.2f}" for v in run["others_arrival_period_error_ms"])
        ack = "/".join(f"{v:.2f}" for v in run["simulator_ack_delay_ms"])
        delay = "/".join(f"{v:.2f}" for v in run["hand_off_to_arrival_ms"])
        loop = "/".join(f"{v:.2f}" for v in run["loop_period_error_ms"])
        lines.append(
            f"  {label:<33}: setpoint period error of the other "
            f"{stalled['uavs'] - 1}, ms p50/p99/max {others} handed to cflib, {arrived} at "
            f"the drones (hand-off to arrival p50/p99 {delay} ms; the simulator's ACK delay "
            f"p50/p99 {ack} ms); longest gap of "
            f"{stalled['stalled']} {run['stalled_longest_gap_ms']:.0f} ms; loop period "
            f"error ms p50/p99/max {loop}; pose->setpoint ms p50/p99 "
            f"{'/'.join(f'{v:.1f}' for v in run['pose_to_setpoint_ms'])} ({run['outcome']}; "
            f"pumps under {' / '.join(run['pumps'])})"
        )
    return "\n".join(lines)


def format_rows(rows: list[dict[str, Any]]) -> str:
    head = (
        f"{'mission':<14} {'UAVs':>4} {'rate Hz':>8} {'period err ms p50/p99/max':>26} "
        f"{'compute ms p50/p99':>19} {'send ms p50/p99':>16} {'pose age ms p50/p99':>20} "
        f"{'pose->setpoint ms p50/p99':>26} {'overruns':>8} {'pose period ms':>14}"
    )
    lines = [head]
    for r in rows:

        def pair(values: list[float]) -> str:
            return "/".join(f"{v:.2f}" for v in values)

        lines.append(
            f"{r['mission']:<14} {r['uavs']:>4} {r['rate_hz']:>8.2f} "
            f"{pair(r['period_error_ms']):>26} {pair(r['compute_ms']):>19} "
            f"{pair(r['send_ms']):>16} {pair(r['pose_age_ms']):>20} "
            f"{pair(r['pose_to_setpoint_ms']):>26} {r['overruns']:>8} "
            f"{r['pose_period_ms']:>14.0f}"
        )
    lines.append("")
    lines.append("navigator tick alone, us p50/p95: tight loop | after a 19 ms sleep")
    for r in rows:
        hot = "/".join(f"{v:.0f}" for v in r["tick_hot_us"])
        cold = "/".join(f"{v:.0f}" for v in r["tick_after_sleep_us"])
        lines.append(f"  {r['mission']:<9} {r['uavs']:>3} UAVs: {hot} | {cold}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rrtapf_flight.bench.flight", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--missions",
        nargs="+",
        default=list(DEFAULT_MISSIONS),
        metavar="NAME[:N][@HZ]",
        help="missions/NAME.yaml, or its first N UAVs; @HZ: poses at HZ",
    )
    parser.add_argument(
        "--link-workers",
        type=int,
        default=None,
        metavar="N",
        help="link worker processes (default one per 5 UAVs; 0: none)",
    )
    parser.add_argument("--json", action="store_true")
    parser.add_argument(
        "--in-process",
        action="store_true",
        help="run the simulator as a thread of this process (for comparison)",
    )
    parser.add_argument(
        "--skip-experiments",
        action="store_true",
        help="only the loop figures (no tracking and stall flights)",
    )
    args = parser.parse_args(argv)
    rows = run(tuple(args.missions), args.in_process, args.link_workers)
    if args.skip_experiments:
        print(json.dumps(rows, indent=2) if args.json else format_rows(rows))
        return 0
    track, stalled = tracking(), stall()
    if args.json:
        print(json.dumps({"loop": rows, "tracking": track, "stall": stalled}, indent=2))
    else:
        print(format_rows(rows) + format_experiments(track, stalled))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
