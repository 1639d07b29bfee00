"""A Foxglove layout for a flight log: the 3-D scene, per-UAV plots and the events.

Built with ``foxglove.layouts`` (foxglove-sdk). ``python tools/foxglove_layout.py [MISSION]``
writes it; docs/foxglove-layout.json is the one for missions/table3.yaml (cf1..cf3). In
Foxglove: open the log, then Layouts -> Import from file.
"""

from __future__ import annotations

from collections.abc import Sequence

from rrtapf_flight.flightlog import channels as ch
from rrtapf_flight.flightlog import scene


def _uav_series(topic: str, field: str, uav_ids: Sequence[str], label: str) -> list:
    import foxglove.layouts as fl

    return [
        fl.PlotSeries(value=f'{topic}{{uav_id=="{uav_id}"}}.{field}', label=f"{uav_id} {label}")
        for uav_id in uav_ids
    ]


def foxglove_layout(uav_ids: Sequence[str]) -> str:
    """The layout as JSON, for the UAVs ``uav_ids``."""
    import foxglove.layouts as fl

    three_d = fl.ThreeDeePanel(
        title="Scene",
        config=fl.ThreeDeeConfig(
            fixed_frame=scene.WORLD,
            follow_tf=scene.WORLD,
            topics={
                topic: fl.BaseRendererSceneUpdateTopicSettings(visible=True)
                for topic in (scene.STATIC, scene.UAVS, scene.PATHS, scene.OBSTACLES, scene.FORCES)
            },
        ),
    )
    x_plot = fl.PlotPanel(
        title="x: pose and reference (Fig. 8)",
        config=fl.PlotConfig(
            paths=[
                *_uav_series(ch.POSE, "x_m", uav_ids, "pose x"),
                *_uav_series(ch.REFERENCE, "x_m", uav_ids, "reference x"),
            ],
            show_legend=True,
        ),
    )
    y_plot = fl.PlotPanel(
        title="y: pose and reference",
        config=fl.PlotConfig(
            paths=[
                *_uav_series(ch.POSE, "y_m", uav_ids, "pose y"),
                *_uav_series(ch.REFERENCE, "y_m", uav_ids, "reference y"),
            ],
            show_legend=True,
        ),
    )
    loop_plot = fl.PlotPanel(
        title="Loop compute and lateness (s)",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(value=f"{ch.LOOP}.compute_s", label="compute"),
                fl.PlotSeries(value=f"{ch.LOOP}.lateness_s", label="lateness"),
            ],
            show_legend=True,
        ),
    )
    battery_plot = fl.PlotPanel(
        title="Battery (V)",
        config=fl.PlotConfig(
            paths=_uav_series(ch.BATTERY, "vbat_v", uav_ids, "vbat"), show_legend=True
        ),
    )
    events = fl.TablePanel(title="Events", config=fl.TableConfig(topic_path=ch.EVENT))
    outcome = fl.RawMessagesPanel(
        title="Outcome", config=fl.RawMessagesConfig(topic_path=ch.OUTCOME)
    )
    plots = fl.TabContainer(
        tabs=[
            fl.TabItem(
                title="Tracking",
                content=fl.SplitContainer(
                    direction="column",
                    items=[fl.SplitItem(content=x_plot), fl.SplitItem(content=y_plot)],
                ),
            ),
            fl.TabItem(
                title="Loop and battery",
                content=fl.SplitContainer(
                    direction="column",
                    items=[fl.SplitItem(content=loop_plot), fl.SplitItem(content=battery_plot)],
                ),
            ),
        ]
    )
    right = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(proportion=2, content=plots),
            fl.SplitItem(content=events),
            fl.SplitItem(proportion=0.6, content=outcome),
        ],
    )
    layout = fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[fl.SplitItem(proportion=1.4, content=three_d), fl.SplitItem(content=right)],
        )
    )
    return layout.to_json()


def layout_topics(layout_json: str) -> set[str]:
    """Every topic a layout names (for the test that they exist in a flight's log)."""
    import json
    import re

    text = json.dumps(json.loads(layout_json))
    return set(re.findall(r"(/(?:rrtapf|scene)/[a-z_]+|/tf\b)", text))
