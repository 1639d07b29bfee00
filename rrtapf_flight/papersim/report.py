"""Table II beside the paper's values: distributions over seeds, as text and as JSON."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rrtapf_flight.metrics import Distribution
from rrtapf_flight.papersim.scenario import PAPER_STEP_TIME_S, PAPER_TABLE2
from rrtapf_flight.papersim.sim import SeedResult


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    if a.shape[-1] != len(b) or not len(b):
        return float("nan")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def smoothness_comparisons(planned: Sequence[SeedResult], paper: Sequence[float]) -> dict:
    """Ways to set our per-run smoothness values beside Table II's per-robot values (RMSE, rad).

    - ``per_robot_medians``: robot i's median over the seeds against the paper's robot i (the
      headline ``smoothness_rmse_to_paper_rad``); fair if Table II's values are means over
      runs. Our robot numbers are exchangeable, so six equal medians are at least the
      paper's own spread around its mean away.
    - ``sorted_per_run``: each run's values sorted, largest first; the median over the seeds
      of the k-th largest against the paper's k-th largest. Fair if Table II is one run whose
      robot numbers carry no meaning (the best relabelling of the paper's robots).
    - ``by_start_distance``: each run's robots numbered by their start distance to the goal,
      nearest first, against the paper's numbering. The paper does not say its robots are
      numbered so: a hypothesis, not a reading.
    - ``sorted_own_runs_to_profile``: how far our own runs (sorted) lie from that median
      profile: the distance one run of this very simulation would have, i.e. what
      ``sorted_per_run`` can be expected to be at best if Table II is one run.
    - ``per_seed`` / ``per_seed_sorted``: each seed's own RMSE (as numbered / sorted); the
      minimum is one seed picked for its fit, not a comparison.
    """
    ref = np.asarray(paper, dtype=float)
    runs = [r for r in planned if len(r.smoothness_rad) == len(ref)]
    if not runs or not len(ref):
        nan = float("nan")
        empty: dict = {"per_seed": {}, "per_seed_sorted": {}}
        return {"per_robot_medians": nan, "sorted_per_run": nan, "by_start_distance": nan} | empty
    v = np.array([r.smoothness_rad for r in runs])
    ref_sorted = np.sort(ref)[::-1]
    v_sorted = -np.sort(-v, axis=1)
    profile = np.median(v_sorted, axis=0)
    own = np.sqrt(np.mean((v_sorted - profile) ** 2, axis=1))
    out: dict = {
        "per_robot_medians": _rmse(np.median(v, axis=0), ref),
        "sorted_per_run": _rmse(profile, ref_sorted),
        "sorted_per_run_medians_rad": profile.tolist(),
        "sorted_own_runs_to_profile": {
            "median": float(np.median(own)),
            "p95": float(np.percentile(own, 95)),
        },
    }
    if all(len(r.start_goal_distance_m) == len(ref) for r in runs):
        order = np.argsort(np.array([r.start_goal_distance_m for r in runs]), axis=1)
        by_start = np.median(np.take_along_axis(v, order, axis=1), axis=0)
        out["by_start_distance"] = _rmse(by_start, ref)
        out["by_start_distance_medians_rad"] = by_start.tolist()
    else:
        out["by_start_distance"] = float("nan")
    for name, values, target in (("per_seed", v, ref), ("per_seed_sorted", v_sorted, ref_sorted)):
        per = np.sqrt(np.mean((values - target) ** 2, axis=1))
        best = int(np.argmin(per))
        out[name] = {
            "median": float(np.median(per)),
            "p5": float(np.percentile(per, 5)),
            "p95": float(np.percentile(per, 95)),
            "min": float(per[best]),
            "min_seed": int(runs[best].seed),
        }
    return out


def summarize(scenario: str, results: Sequence[SeedResult]) -> dict:
    """Aggregate seeds: per-robot smoothness, collisions, success share, epochs, step time."""
    planned = [r for r in results if r.planned]
    n_robots = max((len(r.smoothness_rad) for r in planned), default=0)
    per_robot = [
        Distribution.of([r.smoothness_rad[i] for r in planned]).as_dict() for i in range(n_robots)
    ]
    all_smooth = [s for r in planned for s in r.smoothness_rad]
    times = np.concatenate([r.step_time_s for r in planned]) if planned else np.zeros(0)
    collisions = [r.robot_collisions for r in planned]
    contacts = [r.obstacle_contacts for r in planned]
    paper = PAPER_TABLE2.get(scenario, {})
    paper_smooth = np.asarray(paper.get("smoothness", ()), dtype=float)
    medians = np.array([d["median"] for d in per_robot], dtype=float)
    rmse = (
        float(np.sqrt(np.mean((medians - paper_smooth) ** 2)))
        if (len(medians) == len(paper_smooth) and len(medians))
        else float("nan")
    )
    return {
        "scenario": scenario,
        "seeds": len(results),
        "planned": len(planned),
        "planning_failures": [{"seed": r.seed, "error": r.error} for r in results if not r.planned],
        "success_share": (sum(r.success for r in planned) / len(results)) if results else 0.0,
        "failed_seeds": [r.seed for r in results if not r.success],
        "smoothness_per_robot_rad": per_robot,
        "smoothness_all_rad": Distribution.of(all_smooth).as_dict(),
        "smoothness_rmse_to_paper_rad": rmse,
        "smoothness_comparisons_rad": smoothness_comparisons(planned, paper_smooth),
        "robot_collisions_mean": float(np.mean(collisions)) if collisions else 0.0,
        "robot_collisions_total": int(np.sum(collisions)),
        "obstacle_contacts_mean": float(np.mean(contacts)) if contacts else 0.0,
        "obstacle_contacts_total": int(np.sum(contacts)),
        "runs_with_obstacle_contact": int(sum(c > 0 for c in contacts)),
        "min_robot_distance_m": Distribution.of(
            [r.min_robot_distance_m for r in planned]
        ).as_dict(),
        "min_obstacle_clearance_m": Distribution.of(
            [r.min_obstacle_clearance_m for r in planned]
        ).as_dict(),
        "epochs": Distribution.of([r.epochs for r in planned]).as_dict(),
        "clipped_steps_total": int(sum(r.clipped_steps for r in planned)),
        "step_time_us": {
            "median": float(np.median(times) * 1e6) if times.size else float("nan"),
            "p95": float(np.percentile(times, 95) * 1e6) if times.size else float("nan"),
        },
        "paper": {
            "smoothness_per_robot_rad": list(paper.get("smoothness", ())),
            "collisions_mean": paper.get("collisions"),
            "step_time_s_range": list(PAPER_STEP_TIME_S.get(scenario, ())),
        },
    }


def _dist(d: dict, digits: int = 4) -> str:
    return f"{d['median']:.{digits}f} [{d['p5']:.{digits}f}, {d['p95']:.{digits}f}]"


def _num(value: float | None, spec: str) -> str:
    """A figure, or "-" where there is none (one robot has no pairs to collide)."""
    if value is None or not np.isfinite(value):
        return "-"
    return format(value, spec)


def format_summary(s: dict) -> str:
    """Human-readable Table II comparison (median [p5, p95] over seeds)."""
    paper = s["paper"]
    preset = f", preset {s['preset']}" if "preset" in s else ""
    lines = [
        f"paper-sim {s['scenario']}{preset}: {s['seeds']} seeds "
        f"({s['planned']} planned), distributions are median [p5, p95] over seeds",
        f"{'metric':<34} {'this run':<30} paper (Table II)",
    ]
    smooth_paper = paper["smoothness_per_robot_rad"]
    for i, d in enumerate(s["smoothness_per_robot_rad"]):
        ref = f"{smooth_paper[i]:.4f}" if i < len(smooth_paper) else "-"
        lines.append(f"{'smoothness robot ' + str(i + 1) + ' (rad)':<34} {_dist(d):<30} {ref}")
    ref_all = f"{np.mean(smooth_paper):.4f} (mean)" if smooth_paper else "-"
    lines.append(
        f"{'smoothness all robots (rad)':<34} {_dist(s['smoothness_all_rad']):<30} {ref_all}"
    )
    lines.append(
        f"{'smoothness RMSE to Table II (rad)':<34} "
        f"{_num(s['smoothness_rmse_to_paper_rad'], '.4f'):<30} (per-robot medians)"
    )
    comp = s.get("smoothness_comparisons_rad", {})
    if comp.get("per_seed"):
        lines.append(
            f"{'  same, each run sorted (rad)':<34} {_num(comp['sorted_per_run'], '.4f'):<30} "
            "(k-th largest against the paper's k-th largest)"
        )
        lines.append(
            f"{'  same, by start distance (rad)':<34} "
            f"{_num(comp['by_start_distance'], '.4f'):<30} (nearest robot first; a hypothesis)"
        )
        seed = comp["per_seed_sorted"]
        best = f"median {seed['median']:.4f}, min {seed['min']:.4f} (seed {seed['min_seed']})"
        lines.append(f"{'  one run, sorted (rad)':<34} {best:<30} (a single seed: not a fit)")
    lines.append(
        f"{'robot-robot collisions / run':<34} {_num(s['robot_collisions_mean'], '.2f'):<30} "
        f"{_num(paper['collisions_mean'], '.2f')}"
    )
    lines.append(
        f"{'robot-obstacle contacts / run':<34} {_num(s['obstacle_contacts_mean'], '.2f'):<30} "
        f"- ({s['runs_with_obstacle_contact']} runs with a contact)"
    )
    share = f"{100 * s['success_share']:.1f} %"
    lines.append(f"{'runs at equilibrium near goal':<34} {share:<30} -")
    lines.append(f"{'epochs used':<34} {_dist(s['epochs'], 0):<30} <= 10000")
    lines.append(
        f"{'min robot-robot distance':<34} {_dist(s['min_robot_distance_m'], 2):<30} "
        f"> 1 (collision rule)"
    )
    lines.append(
        f"{'min robot-obstacle clearance':<34} "
        f"{_dist(s['min_obstacle_clearance_m'], 2):<30} (centre to surface)"
    )
    t = s["step_time_us"]
    lo, hi = paper["step_time_s_range"] or (float("nan"), float("nan"))
    timing = f"median {t['median']:.0f}, p95 {t['p95']:.0f}"
    lines.append(
        f"{'compute per step (us)':<34} {timing:<30} {lo * 1e3:g}-{hi * 1e3:g} ms (MATLAB)"
    )
    if s["failed_seeds"]:
        lines.append(f"seeds without success: {s['failed_seeds'][:20]}")
    for f in s["planning_failures"][:5]:
        lines.append(f"planning failed, seed {f['seed']}: {f['error']}")
    return "\n".join(lines)
