"""Named sets of the paper simulation's open choices: ours and the paper's own.

A preset is a list of ``FIELD=VALUE`` settings applied to a Table I scenario, in the syntax of
the sweep tool (:func:`apply`): an :class:`~rrtapf_flight.params.apf.ApfParams` field
(``goal_distance=final``), ``sim.FIELD`` a :class:`PaperSimParams` field or ``planner.FIELD`` a
planner parameter.

- ``rrtapf``: the scenario files as committed, the defaults docs/method.md argues for.
- ``paper-literal``: every open choice read as the paper prints it, jointly: rho_g the raw
  distance to the final goal (eq. 8-9), eq. 9 for robot-robot repulsion too, the perturbation
  of eqs. 6-7 every step, the equilibrium test on the total (perturbed) force, no goal bias in
  the RRT (Section II-A samples the whole space), no speed limit.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from collections.abc import Iterable

from rrtapf_flight.errors import UsageError
from rrtapf_flight.mission.model import Mission
from rrtapf_flight.mission.yamlnodes import DECIMAL_INTEGER, DECIMAL_NUMBER
from rrtapf_flight.papersim.scenario import PaperSimParams

PRESETS: dict[str, tuple[str, ...]] = {
    "rrtapf": (),
    "paper-literal": (
        "goal_distance=final",
        "goal_gradient=unit",
        "robot_repulsion=eq9",
        "perturbation=every_step",
        "sim.equilibrium_force=perturbed",
        f"sim.max_step_m={math.inf}",
        "planner.goal_bias=0",
    ),
}
"""Preset name -> its settings (``FIELD=VALUE``)."""


def _convert(current: object, text: str) -> object:
    if isinstance(current, bool):
        if text.lower() not in ("1", "true", "yes", "0", "false", "no"):
            raise ValueError(text)
        return text.lower() in ("1", "true", "yes")
    if isinstance(current, int):
        if not re.fullmatch(DECIMAL_INTEGER, text):
            raise ValueError(text)
        return int(text)
    if isinstance(current, float):
        if not re.fullmatch(rf"{DECIMAL_NUMBER}|[-+]?inf(inity)?", text, re.IGNORECASE):
            raise ValueError(text)
        value = float(text)
        if math.isinf(value) and "inf" not in text.lower():  # 1e400 overflows; inf: no limit
            raise ValueError(text)
        return value
    return text


def _check_range(obj: object, name: str, value: object, where: str) -> None:
    """The bounds a field's metadata gives (as the mission loader checks them)."""
    meta = next(f.metadata for f in dataclasses.fields(obj) if f.name == name)
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return
    low, high = meta.get("min"), meta.get("max")
    if low is not None and (value < low or (meta.get("min_exclusive") and value == low)):
        bound = f"> {low:g}" if meta.get("min_exclusive") else f">= {low:g}"
        raise UsageError(f"{where}{name}={value}: must be {bound}")
    if high is not None and value > high:
        raise UsageError(f"{where}{name}={value}: must be <= {high:g}")
    if isinstance(getattr(obj, name), float) and name.endswith("_m") and value < 0 and low is None:
        raise UsageError(f"{where}{name}={value}: a length must be >= 0")


def _replace(obj: object, name: str, text: str, where: str) -> object:
    if not dataclasses.is_dataclass(obj) or name not in {f.name for f in dataclasses.fields(obj)}:
        raise UsageError(f"{where}{name}: not a setting (see docs/method.md, section 3)")
    hint = typing.get_type_hints(type(obj))[name]
    choices = typing.get_args(hint) if typing.get_origin(hint) is typing.Literal else ()
    if choices and text not in choices:
        raise UsageError(f"{where}{name}={text}: one of {', '.join(choices)}")
    try:
        value = _convert(getattr(obj, name), text)
    except ValueError:
        raise UsageError(f"{where}{name}={text}: not a value of this setting") from None
    _check_range(obj, name, value, where)
    return dataclasses.replace(obj, **{name: value})


def apply(
    mission: Mission, sim: PaperSimParams, field: str, text: str
) -> tuple[Mission, PaperSimParams]:
    """``(mission, sim)`` with ``field`` set to the value written ``text``; ``speed=LO:HI`` is
    the obstacle speed range; ``a+b=V`` sets both fields."""
    if field == "speed":
        lo, hi = (float(v) for v in text.split(":"))
        layout = dataclasses.replace(mission.random_layout, obstacle_speed_mps=(lo, hi))
        return dataclasses.replace(mission, random_layout=layout), sim
    for name in field.split("+"):
        if name.startswith("sim."):
            sim = _replace(sim, name[4:], text, "sim.")
        elif name.startswith("planner."):
            planner = _replace(mission.planner, name[8:], text, "planner.")
            mission = dataclasses.replace(mission, planner=planner)
        else:
            mission = dataclasses.replace(mission, apf=_replace(mission.apf, name, text, ""))
    return mission, sim


def apply_settings(
    mission: Mission, sim: PaperSimParams, settings: Iterable[str]
) -> tuple[Mission, PaperSimParams]:
    """Apply ``FIELD=VALUE`` settings in order."""
    for setting in settings:
        field, sep, text = setting.partition("=")
        if not sep or not field:
            raise UsageError(f"{setting!r}: a setting is FIELD=VALUE")
        mission, sim = apply(mission, sim, field, text)
    return mission, sim


def apply_preset(
    mission: Mission, sim: PaperSimParams, name: str
) -> tuple[Mission, PaperSimParams]:
    if name not in PRESETS:
        raise UsageError(f"unknown preset {name!r} (known: {', '.join(PRESETS)})")
    return apply_settings(mission, sim, PRESETS[name])
