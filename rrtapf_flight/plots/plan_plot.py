"""The figure of ``rrtapf plan --plot``: zone, obstacles, RRT trees, raw and smoothed paths.

matplotlib is an optional extra (``pip install 'rrtapf-flight[plot]'``); it is imported only
inside these functions, with the non-interactive Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rrtapf_flight.errors import UsageError

_COLORS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
)


def require_matplotlib() -> None:
    """Raise a one-line :class:`UsageError` when matplotlib is not installed."""
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise UsageError(
            "--plot needs matplotlib, which is not installed: pip install 'rrtapf-flight[plot]'"
        ) from exc


def plot_plans(
    path: str,
    world: Any,
    goal_m: Sequence[float],
    plans: Sequence[Any],
    clearance_m: float,
    safe_zone: Any = None,
    title: str = "",
) -> None:
    """Write a PNG of the planning problem and every UAV's tree, raw path and smoothed path."""
    require_matplotlib()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    fig, ax = plt.subplots(figsize=(9.0, 7.0))
    try:
        ax.add_patch(
            Rectangle(
                (world.x_min_m, world.y_min_m),
                world.x_max_m - world.x_min_m,
                world.y_max_m - world.y_min_m,
                fill=False,
                edgecolor="black",
                linewidth=1.5,
                label="flight zone",
            )
        )
        if safe_zone is not None:
            ax.add_patch(
                Rectangle(
                    (safe_zone.x_min_m, safe_zone.y_min_m),
                    safe_zone.x_max_m - safe_zone.x_min_m,
                    safe_zone.y_max_m - safe_zone.y_min_m,
                    facecolor="tab:green",
                    alpha=0.12,
                    edgecolor="tab:green",
                    linestyle=":",
                    label="safe zone",
                )
            )
        for k, (center, radius) in enumerate(zip(world.centers_m, world.radii_m, strict=True)):
            ax.add_patch(
                Circle(
                    tuple(center),
                    radius,
                    color="dimgray",
                    alpha=0.8,
                    label="obstacle" if k == 0 else None,
                )
            )
            ax.add_patch(
                Circle(
                    tuple(center),
                    radius + clearance_m,
                    fill=False,
                    edgecolor="dimgray",
                    linestyle="--",
                    linewidth=0.8,
                    label="clearance" if k == 0 else None,
                )
            )
        for k, plan in enumerate(plans):
            color = _COLORS[k % len(_COLORS)]
            nodes = np.asarray(plan.nodes_m)
            parents = np.asarray(plan.parents)
            child = np.flatnonzero(parents >= 0)
            if child.size:
                segs = np.stack([nodes[parents[child]], nodes[child]], axis=1)
                xs = np.column_stack([segs[:, :, 0], np.full(child.size, np.nan)]).ravel()
                ys = np.column_stack([segs[:, :, 1], np.full(child.size, np.nan)]).ravel()
                ax.plot(xs, ys, color=color, alpha=0.25, linewidth=0.5)
            raw = np.asarray(plan.raw_path_m)
            smooth = np.asarray(plan.smooth_path_m)
            ax.plot(
                raw[:, 0],
                raw[:, 1],
                color=color,
                linestyle="--",
                linewidth=1.0,
                label=f"{plan.uav_id} RRT path",
            )
            ax.plot(
                smooth[:, 0],
                smooth[:, 1],
                color=color,
                linewidth=2.0,
                label=f"{plan.uav_id} smoothed",
            )
            ax.plot(raw[0, 0], raw[0, 1], marker="o", color=color, markersize=7)
        ax.plot(
            goal_m[0],
            goal_m[1],
            marker="*",
            color="gold",
            markeredgecolor="black",
            markersize=16,
            linestyle="none",
            label="goal",
        )
        pad = 0.03 * max(world.x_max_m - world.x_min_m, world.y_max_m - world.y_min_m)
        ax.set_xlim(world.x_min_m - pad, world.x_max_m + pad)
        ax.set_ylim(world.y_min_m - pad, world.y_max_m + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        if title:
            ax.set_title(title)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, framealpha=0.85)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
    finally:
        plt.close(fig)
