"""Typed readers for YAML nodes: numbers, points, ranges and parameter dataclasses.

Each reader either returns an SI value or raises the node's :class:`MissionError`. Lengths are
multiplied by the file's unit scale (``cm`` -> 0.01) exactly here, so nothing downstream sees
anything but metres.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import typing
from typing import Any, Literal

from rrtapf_flight.errors import MissionError
from rrtapf_flight.mission.yamlnodes import Node, shown

UNIT_SCALES_M: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}
"""Units a mission file may be written in, and the metres in one of each."""

_SUFFIX_LENGTH_POWER: dict[str, int] = {"_mps2": 1, "_mps": 1, "_m": 1, "_s": 0}
"""Field-name suffixes: how the YAML key is spelled (suffix dropped) and whether it scales."""


def mapping(
    node: Node, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> dict[str, Node]:
    """The children of a mapping node, after checking for unknown and missing keys."""
    if node.kind != "map":
        raise node.error(f"must be a mapping, not {node.describe()}")
    items: dict[str, Node] = node.items  # type: ignore[assignment]
    allowed = set(required) | set(optional)
    for key, child in items.items():
        if key not in allowed:
            known = ", ".join(sorted(allowed))
            close = difflib.get_close_matches(key, sorted(allowed), n=1)
            hint = f"did you mean {close[0]}? " if close else ""
            raise MissionError(
                child.source, child.line, child.path, f"unknown key ({hint}known: {known})"
            )
    for key in required:
        if key not in items:
            raise node.error("missing required key", child=key)
    return items


def sequence(node: Node, length: int | None = None) -> list[Node]:
    if node.kind != "seq":
        raise node.error(f"must be a list, not {node.describe()}")
    items: list[Node] = node.items  # type: ignore[assignment]
    if length is not None and len(items) != length:
        raise node.error(f"must have {length} elements, not {len(items)}")
    return items


def number(
    node: Node,
    *,
    minimum: float | None = None,
    exclusive: bool = False,
    maximum: float | None = None,
) -> float:
    value = node.value
    if node.kind != "scalar" or isinstance(value, bool) or not isinstance(value, (int, float)):
        raise node.error(f"must be a number, not {node.describe()}")
    try:
        value = float(value)
    except OverflowError:
        raise node.error(f"an integer of {len(str(value))} digits is too large") from None
    if minimum is not None and (value < minimum or (exclusive and value == minimum)):
        relation = ">" if exclusive else ">="
        raise node.error(f"must be {relation} {_fmt(minimum)}, not {_fmt(value)}")
    if maximum is not None and value > maximum:
        raise node.error(f"must be <= {_fmt(maximum)}, not {_fmt(value)}")
    return value


def integer(node: Node, *, minimum: int | None = None, maximum: int | None = None) -> int:
    value = node.value
    if node.kind != "scalar" or isinstance(value, bool) or not isinstance(value, int):
        raise node.error(f"must be an integer, not {node.describe()}")
    if minimum is not None and value < minimum:
        raise node.error(f"must be >= {minimum}, not {value}")
    if maximum is not None and value > maximum:
        raise node.error(f"must be <= {maximum}, not {value}")
    return int(value)


MAX_STRING_CHARS = 200
"""Longest name, id, unit or URI a mission file may give."""


def string(
    node: Node, *, choices: tuple[str, ...] | None = None, max_length: int = MAX_STRING_CHARS
) -> str:
    value = node.value
    if node.kind != "scalar" or not isinstance(value, str) or not value.strip():
        raise node.error(f"must be a non-empty string, not {node.describe()}")
    if choices is not None and value not in choices:
        raise node.error(f"must be one of {', '.join(choices)}, not {shown(value)}")
    if len(value) > max_length:
        raise node.error(f"{len(value)} characters: at most {max_length}")
    if any(c in value for c in "\t\n\r"):
        raise node.error(f"must be one line without tabs, not {shown(value)}")
    return value


def boolean(node: Node) -> bool:
    if node.kind != "scalar" or not isinstance(node.value, bool):
        raise node.error(f"must be true or false, not {node.describe()}")
    return bool(node.value)


def point(node: Node, dims: int, scale_m: float) -> tuple[float, ...]:
    """A coordinate list of ``dims`` numbers, converted to metres."""
    return tuple(number(item) * scale_m for item in sequence(node, dims))


def interval(node: Node, scale: float, *, minimum: float | None = None) -> tuple[float, float]:
    """A ``[low, high]`` pair with ``low <= high``, converted with ``scale``."""
    low_node, high_node = sequence(node, 2)
    low = number(low_node, minimum=minimum) * scale
    high = number(high_node, minimum=minimum) * scale
    if high < low:
        raise node.error(
            f"[low, high] must have low <= high, not [{_fmt(low / scale)}, {_fmt(high / scale)}]"
        )
    return low, high


def yaml_key(field_name: str) -> str:
    """How a parameter field is spelled in a mission file: its unit suffix dropped."""
    for suffix in _SUFFIX_LENGTH_POWER:
        if field_name.endswith(suffix):
            return field_name[: -len(suffix)]
    return field_name


def length_scaled(field_name: str) -> bool:
    return any(
        field_name.endswith(suffix) and power for suffix, power in _SUFFIX_LENGTH_POWER.items()
    )


def parameters(node: Node | None, cls: type, scale_m: float) -> Any:
    """Build the frozen parameter dataclass ``cls`` from a mapping node (defaults for the rest).

    Keys are the field names without unit suffix; numbers must be finite and non-negative unless
    the field's metadata gives ``min`` / ``max`` / ``min_exclusive``; ``Literal`` fields accept
    only their values.
    """
    if node is None:
        return cls()
    hints = typing.get_type_hints(cls)
    fields = {yaml_key(f.name): f for f in dataclasses.fields(cls)}
    items = mapping(node, (), tuple(fields))
    values: dict[str, Any] = {}
    for key, child in items.items():
        spec = fields[key]
        values[spec.name] = _parameter_value(child, hints[spec.name], spec, scale_m)
    return cls(**values)


def _parameter_value(node: Node, hint: Any, spec: dataclasses.Field, scale_m: float) -> Any:
    origin = typing.get_origin(hint)
    meta = spec.metadata
    if origin is Literal:
        return string(node, choices=tuple(typing.get_args(hint)))
    if hint is bool:
        return boolean(node)
    if hint is str:
        return string(node)
    scale = scale_m if length_scaled(spec.name) else 1.0
    minimum = meta.get("min", 0.0)
    maximum = meta.get("max")
    if hint is int:
        value = integer(node, minimum=int(minimum) if minimum is not None else None)
        if maximum is not None and value > maximum:
            raise node.error(f"must be <= {maximum}, not {value}")
        return value
    if hint is float:
        # bounds are SI: compared in the file's units (a cm mission's max_speed 30 is 0.3 m/s)
        low = None if minimum is None else minimum / scale
        high = None if maximum is None else maximum / scale
        raw = number(node, minimum=low, exclusive=meta.get("min_exclusive", False), maximum=high)
        return raw * scale
    if origin is tuple:
        return tuple(
            number(item, minimum=minimum) * scale
            for item in sequence(node, len(typing.get_args(hint)))
        )
    raise node.error(f"parameter type {hint!r} is not supported by the mission loader")


def _fmt(value: float) -> str:
    return f"{value:g}" if math.isfinite(value) else str(value)
