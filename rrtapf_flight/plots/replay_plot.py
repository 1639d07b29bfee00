"""The figures of ``rrtapf replay LOG --plot DIR``, drawn like the paper's.

- ``fig7_trajectories.png``: the flown trajectories over the flight zone, with the obstacles, the
  safe zone and the planned (RRT and smoothed) paths (the paper's Fig. 7); a tracked obstacle
  as its track (where the controller had it, tick by tick) from its start (hollow) to its end,
  and every path re-planned in flight (dash-dot, from a cross where it started);
- ``fig2_snapshots.png``: the same at 20, 50 and 80 % of the navigation time (Figs. 2-3);
- ``fig4_distance_to_goal.png``: the UAVs' average distance to the goal over time (Fig. 4);
- ``fig5_compute_time.png``: compute time of each loop tick (Fig. 5);
- ``fig8_tracking_error.png``: Fig. 8 in x and in y, as the paper reads it (distance to the goal
  point) beside tracking (reference minus pose).

matplotlib is an optional extra (``pip install 'rrtapf-flight[plot]'``); it is imported only
inside these functions, with the non-interactive Agg backend.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight import metrics
from rrtapf_flight.errors import UsageError
from rrtapf_flight.replay.series import obstacle_centers_per_tick

PROGRESS = (0.2, 0.5, 0.8)
"""Snapshot instants of Figs. 2-3, as fractions of the navigation time."""


def require_matplotlib() -> None:
    """Raise a one-line :class:`UsageError` when matplotlib is not installed."""
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise UsageError(
            "--plot needs matplotlib, which is not installed: pip install 'rrtapf-flight[plot]'"
        ) from exc


def _pyplot() -> Any:
    require_matplotlib()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def moving_overlay(log: Any, series: Any) -> dict[str, Any] | None:
    """The tracked obstacles' centres per tick of ``series`` (T, M, 2) and the re-planned
    paths (uav index, path) of a log; None for a mission without tracked obstacles."""
    mission = log.mission()
    if not mission.tracked_indices():
        return None
    centers = obstacle_centers_per_tick(log, series)
    ids = [u.id for u in mission.uavs]
    replans = [
        (ids.index(m["uav_id"]), np.column_stack([m["x_m"], m["y_m"]]))
        for m in log.messages("/rrtapf/replan")
        if m["status"] == "applied"
    ]
    return {"tracked": mission.tracked_indices(), "centers_m": centers, "replans": replans}


def _moving(ax: Any, mission: Any, overlay: dict[str, Any] | None, upto: int | None = None) -> None:
    """Tracked obstacles (their tracks up to tick ``upto``, a disc where they are then) and
    the re-planned paths."""
    from matplotlib.patches import Circle

    if overlay is None:
        return
    centers = overlay["centers_m"] if upto is None else overlay["centers_m"][: upto + 1]
    for k in overlay["tracked"]:
        track = centers[:, k]
        track = track[np.all(np.isfinite(track), axis=1)]
        radius = mission.obstacles[k].radius_m
        if not len(track):
            continue
        ax.plot(*track.T, color="tab:red", lw=0.8, alpha=0.6)
        ax.add_patch(
            Circle(tuple(track[0]), radius, fill=False, edgecolor="tab:red", lw=0.8, ls=":")
        )
        ax.add_patch(Circle(tuple(track[-1]), radius, color="tab:red", alpha=0.5))
    if upto is None:
        for index, path in overlay["replans"]:
            ax.plot(*path.T, color=f"C{index}", lw=0.8, ls="-.", alpha=0.7)
            ax.plot(*path[0], "x", color=f"C{index}", ms=5)


def _scene(ax: Any, mission: Any, plans: list[tuple[np.ndarray, np.ndarray]]) -> None:
    from matplotlib.patches import Circle, Rectangle

    z, s = mission.zone, mission.safe_zone
    ax.add_patch(
        Rectangle(
            (z.x_min_m, z.y_min_m),
            z.x_max_m - z.x_min_m,
            z.y_max_m - z.y_min_m,
            fill=False,
            edgecolor="black",
            linewidth=1.2,
        )
    )
    ax.add_patch(
        Rectangle(
            (s.x_min_m, s.y_min_m),
            s.x_max_m - s.x_min_m,
            s.y_max_m - s.y_min_m,
            facecolor="tab:green",
            alpha=0.12,
            edgecolor="tab:green",
            linestyle=":",
        )
    )
    for obstacle in mission.obstacles:
        if obstacle.tracked is None:  # a tracked one is drawn where it went (_moving)
            ax.add_patch(
                Circle(tuple(obstacle.center_m), obstacle.radius_m, color="0.35", alpha=0.8)
            )
    for i, (raw, smooth) in enumerate(plans):
        ax.plot(*raw.T, color=f"C{i}", lw=0.6, ls=":", alpha=0.6)
        ax.plot(*smooth.T, color=f"C{i}", lw=0.8, ls="--", alpha=0.6)
    ax.plot(*mission.goal_m, "*", color="k", ms=10)
    margin = 0.05 * max(z.x_max_m - z.x_min_m, z.y_max_m - z.y_min_m)
    ax.set_xlim(z.x_min_m - margin, z.x_max_m + margin)
    ax.set_ylim(z.y_min_m - margin, z.y_max_m + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _flown(series: Any) -> np.ndarray:
    """(T, N, 2) horizontal poses while navigating, NaN elsewhere."""
    rows = np.column_stack([series.navigating(i) for i in range(len(series.uav_ids))])
    return np.where(rows[..., None], series.position_m[..., :2], np.nan)


def _save(fig: Any, plt: Any, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


def plot_trajectories(
    path: Path, mission: Any, plans: list, series: Any, overlay: dict[str, Any] | None = None
) -> str:
    """Fig. 7: the flown trajectories, the planned paths, the obstacles (moving ones' tracks,
    re-planned paths)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 6.5))
    _scene(ax, mission, plans)
    _moving(ax, mission, overlay)
    flown = _flown(series)
    for i, uav in enumerate(series.uav_ids):
        ax.plot(*flown[:, i].T, color=f"C{i}", lw=1.4, label=f"{uav} flown")
        ax.plot(*mission.uavs[i].start_m[:2], "o", color=f"C{i}", ms=5)
    title = f"{mission.name}: flown (solid), smoothed plan (dashed), RRT (dotted)"
    if overlay is not None:
        title += (
            f"\nmoving obstacles (red: track, disc at the end), {len(overlay['replans'])} "
            "re-planned paths (dash-dot)"
        )
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    return _save(fig, plt, path)


def plot_snapshots(
    path: Path, mission: Any, plans: list, series: Any, overlay: dict[str, Any] | None = None
) -> str:
    """Figs. 2-3: positions and trajectories so far at 20 / 50 / 80 % of the navigation."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(PROGRESS), figsize=(4.2 * len(PROGRESS), 4.4))
    flown = _flown(series)
    t_s = series.t_s
    for ax, fraction in zip(axes, PROGRESS, strict=True):
        _scene(ax, mission, plans)
        upto = int(np.searchsorted(t_s, fraction * t_s[-1])) if len(t_s) else 0
        _moving(ax, mission, overlay, upto)
        for i in range(len(series.uav_ids)):
            ax.plot(*flown[: upto + 1, i].T, color=f"C{i}", lw=1.2)
            here = series.position_m[min(upto, len(t_s) - 1), i, :2] if len(t_s) else None
            if here is not None:
                ax.plot(*here, "o", color=f"C{i}", ms=5)
        ax.set_title(
            f"{fraction:.0%} progress (t = {t_s[upto] if len(t_s) else 0:.1f} s)", fontsize=9
        )
    return _save(fig, plt, path)


def plot_distance_to_goal(path: Path, mission: Any, series: Any) -> str:
    """Fig. 4: the navigating UAVs' average distance to the goal over time."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    flown = _flown(series)
    if np.all(np.isfinite(flown)):
        distance = metrics.mean_distance_to_goal_m(flown, mission.goal_m)
    else:  # some UAVs not navigating on some ticks: the average over those that are
        d = flown - np.asarray(mission.goal_m, dtype=float)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            distance = np.nanmean(np.hypot(d[..., 0], d[..., 1]), axis=1)
    ax.plot(series.t_s, distance, color="tab:blue")
    ax.set_xlabel("time since navigation start (s)")
    ax.set_ylabel("average distance to goal (m)")
    ax.grid(alpha=0.3)
    return _save(fig, plt, path)


def plot_compute_time(path: Path, series: Any) -> str:
    """Fig. 5: the loop's compute time per tick (poses, monitors, APF, before sending)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    ax.plot(series.t_s, series.compute_s * 1e3, color="tab:red", lw=0.8)
    ax.set_xlabel("time since navigation start (s)")
    ax.set_ylabel("compute time per tick (ms)")
    ax.grid(alpha=0.3)
    return _save(fig, plt, path)


def plot_tracking_error(path: Path, mission: Any, series: Any) -> str:
    """Fig. 8 in two readings, x and y for every UAV over time: the paper's, the distance to
    the goal point (it "approaches zero" as the UAVs arrive), and ours, |reference - pose| (how
    closely the drone follows the setpoints it is sent)."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 5.5), sharex=True)
    flown = _flown(series)
    readings = (
        np.abs(np.asarray(mission.goal_m, dtype=float)[:2] - flown),
        np.abs(series.reference_m[..., :2] - flown),
    )
    titles = ("|goal - pose| (the paper's Fig. 8 reading)", "|reference - pose| (tracking)")
    for col, (error, title) in enumerate(zip(readings, titles, strict=True)):
        for axis, name in enumerate(("x", "y")):
            ax = axes[axis, col]
            for i, uav in enumerate(series.uav_ids):
                ax.plot(series.t_s, error[:, i, axis], color=f"C{i}", lw=1.0, label=uav)
            ax.set_ylabel(f"|error {name}| (m)")
            ax.grid(alpha=0.3)
        axes[0, col].set_title(title, fontsize=9)
        axes[1, col].set_xlabel("time since navigation start (s)")
    axes[0, 0].legend(fontsize=8)
    return _save(fig, plt, path)


def plot_all(
    directory: str | os.PathLike[str],
    mission: Any,
    plans: list,
    series: Any,
    overlay: dict[str, Any] | None = None,
) -> list[str]:
    """Write every figure into ``directory`` (created); returns the paths.

    ``plans``: (raw (K, 2), smoothed (P, 2)) per UAV in mission order; ``series``: a
    :class:`~rrtapf_flight.replay.series.FlightSeries`; ``overlay``: :func:`moving_overlay`.
    """
    require_matplotlib()
    out = Path(directory)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--plot: cannot create {out}: {exc.strerror or exc}") from exc
    if not series.count:
        raise UsageError("--plot: the log holds no navigation tick to plot")
    return [
        plot_trajectories(out / "fig7_trajectories.png", mission, plans, series, overlay),
        plot_snapshots(out / "fig2_snapshots.png", mission, plans, series, overlay),
        plot_distance_to_goal(out / "fig4_distance_to_goal.png", mission, series),
        plot_compute_time(out / "fig5_compute_time.png", series),
        plot_tracking_error(out / "fig8_tracking_error.png", mission, series),
    ]
