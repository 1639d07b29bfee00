"""Figures of one paper-sim run, like the paper's Fig. 2 (snapshots and paths), Fig. 4 (average
distance to goal over time) and Fig. 5 (compute time per step). matplotlib is imported lazily
(Agg backend), so the rest of the program runs without it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rrtapf_flight.errors import UsageError
from rrtapf_flight.metrics import mean_distance_to_goal_m

SNAPSHOTS = (0.2, 0.5, 0.8)


def require_matplotlib() -> None:
    """Raise a one-line :class:`UsageError` when matplotlib is not installed."""
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise UsageError(
            "--plot needs matplotlib, which is not installed: pip install 'rrtapf-flight[plot]'"
        ) from exc


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _scene(ax, trace, upto: int, title: str, labels: bool = False) -> None:
    """One panel: safe zone, obstacles where they are at epoch ``upto``, each robot's smoothed
    RRT path (dashed) and the path it flew so far; ``labels`` names them for a legend."""
    from matplotlib.patches import Circle, Rectangle

    x0, x1, y0, y1 = trace.zone_m
    sx0, sx1, sy0, sy1 = trace.safe_zone_m
    ax.add_patch(
        Rectangle(
            (sx0, sy0),
            sx1 - sx0,
            sy1 - sy0,
            color="tab:green",
            alpha=0.12,
            label="safe zone" if labels else None,
        )
    )
    for k, (c, r) in enumerate(
        zip(trace.obstacle_centers_m[upto], trace.obstacle_radii_m, strict=True)
    ):
        ax.add_patch(
            Circle(
                tuple(c),
                r,
                color="0.35",
                alpha=0.8,
                label="obstacle (now)" if labels and k == 0 else None,
            )
        )
    colors = [f"C{i}" for i in range(trace.positions_m.shape[1])]
    for i, color in enumerate(colors):
        ax.plot(
            *trace.smooth_paths_m[i].T,
            color=color,
            lw=0.6,
            ls="--",
            alpha=0.6,
            label="smoothed RRT path" if labels and i == 0 else None,
        )
        ax.plot(
            *trace.positions_m[: upto + 1, i].T,
            color=color,
            lw=1.2,
            label=f"robot {i + 1}" if labels else None,
        )
        ax.plot(*trace.positions_m[upto, i], "o", color=color, ms=4)
    ax.plot(*trace.goal_m, "*", color="k", ms=10, label="goal" if labels else None)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (units)", fontsize=8)
    ax.set_ylabel("y (units)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(title, fontsize=9)


def plot_fig2(path: str, trace: Any) -> None:
    """Robot positions at 20 / 50 / 80 % of the run and the full paths (Fig. 2 / Fig. 3)."""
    plt = _pyplot()
    epochs = trace.positions_m.shape[0] - 1
    fig, axes = plt.subplots(1, 4, figsize=(14, 4.4))
    for ax, share in zip(axes[:3], SNAPSHOTS, strict=True):
        k = int(round(share * epochs))
        _scene(ax, trace, k, f"{int(share * 100)} % (epoch {k})")
    _scene(axes[3], trace, epochs, f"full paths ({epochs} epochs)", labels=True)
    fig.legend(
        *axes[3].get_legend_handles_labels(),
        loc="lower center",
        ncol=min(10, 4 + trace.positions_m.shape[1]),
        fontsize=8,
        frameon=False,
    )
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fig4(path: str, trace: Any) -> None:
    """Average distance of the robots to the goal over time (Fig. 4)."""
    plt = _pyplot()
    dist = mean_distance_to_goal_m(trace.positions_m, trace.goal_m)
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.plot(np.arange(len(dist)), dist)
    ax.set_xlabel("epoch (1 s)")
    ax.set_ylabel("average distance to goal (units)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fig5(path: str, step_time_s: np.ndarray) -> None:
    """Compute time of the follower + APF step per epoch (Fig. 5)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.4))
    micros = step_time_s * 1e6
    ax.plot(np.arange(len(micros)), micros, lw=0.5)
    ax.set_xlabel("epoch (1 s)")
    ax.set_ylabel("compute time per step (\u00b5s, log scale)")
    if len(micros):
        ax.set_yscale("log")  # every spike shown, and the bulk still readable
        ax.set_ylim(max(micros.min() * 0.8, 1e-3), micros.max() * 1.5)
        median = float(np.median(micros))
        ax.axhline(median, color="k", lw=0.6, ls="--")
        ax.set_title(
            f"median {median:.0f} \u00b5s, max {micros.max():.0f} \u00b5s "
            "(the paper's MATLAB: 10-40 ms)",
            fontsize=8,
        )
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_all(directory: str, result: Any) -> list[str]:
    """Write fig2/fig4/fig5 PNGs of a recorded :class:`SeedResult` into ``directory``."""
    if result.trace is None:
        raise UsageError(f"seed {result.seed}: nothing recorded to plot ({result.error})")
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"seed{result.seed}"
    paths = [
        str(out / f"fig2_{stem}.png"),
        str(out / f"fig4_{stem}.png"),
        str(out / f"fig5_{stem}.png"),
    ]
    plot_fig2(paths[0], result.trace)
    plot_fig4(paths[1], result.trace)
    plot_fig5(paths[2], result.step_time_s)
    return paths
