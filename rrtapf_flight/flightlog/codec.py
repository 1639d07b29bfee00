"""JSON payloads of the flight log, and dataclasses to and from plain dicts.

Messages are strict JSON (what Foxglove parses) that validate against their channel's schema: a
field without a value (None) is left out of its object and the reader gives back None; a
dataclass field at a non-finite default (``Box.z_max_m = inf``) is left out too and the rebuild
restores it, so a mission survives the round trip exactly. Any other float JSON cannot hold
(inf, nan: a lost UAV's position in a tick's arrays) is noted in the message's ``nonfinite``
list, ``{"field", "index", "value"}``, with 0.0 in its array place (a scalar is left out), and
the reader puts it back: lossless, and still valid against the schema. Only inside nested
objects (a mission's non-default infinity) is it written as ``{"$float": "inf"}``.

``orjson`` encodes (the same shortest round-trip digits as Python's repr, several times faster);
a payload with a non-finite float, or with what orjson does not take, goes through the standard
library's encoder, which gives the same values.
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import orjson

FLOAT_TAG = "$float"
_TAG_BYTES = b'"$float"'
NONFINITE_KEY = "nonfinite"
_NONFINITE_BYTES = b'"nonfinite"'
_encoder = json.JSONEncoder(allow_nan=False, separators=(",", ":"), default=lambda o: _plain(o))


def _plain(obj: Any) -> Any:
    """JSON-able form of the objects json does not know (numpy values, dataclasses)."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclass_to_dict(obj)
    raise TypeError(f"cannot write a {type(obj).__name__} to the flight log")


def tagged(value: float) -> Any:
    """A float as :func:`encode` writes it: itself when finite, else ``{"$float": repr}``.
    For a field that is often non-finite (a pose's unknown yaw): the payload then encodes in
    one pass instead of two."""
    return value if math.isfinite(value) else {FLOAT_TAG: repr(float(value))}


def _tag_non_finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else {FLOAT_TAG: repr(obj)}
    if isinstance(obj, Mapping):
        return {str(k): _tag_non_finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_tag_non_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _tag_non_finite(obj.tolist())
    if isinstance(obj, np.generic) or dataclasses.is_dataclass(obj):
        return _tag_non_finite(_plain(obj))
    return obj


def _make_fast_encode() -> Callable[[Any], str] | None:
    """CPython's C encoder called directly: the same output as ``_encoder.encode`` without
    building a new encoder per call (a quarter of the cost of a pose record). None if this
    Python lacks it or it does not behave as expected; ``encode`` then uses ``_encoder``."""
    maker = getattr(json.encoder, "c_make_encoder", None)
    if maker is None:
        return None
    try:
        c_encode = maker(
            None, _plain, json.encoder.encode_basestring_ascii, None, ":", ",", False, False, False
        )
        probe = {"a": [1.5, "\u00e9", None, True, np.int64(3)], "b": {"c": -0.0}}
        if "".join(c_encode(probe, 0)) != _encoder.encode(probe):
            return None
    except (TypeError, ValueError):  # another signature: fall back to the public API
        return None
    return lambda obj: "".join(c_encode(obj, 0))


_fast_encode = _make_fast_encode()

_ORJSON_OPTIONS = (
    orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_PASSTHROUGH_DATACLASS | orjson.OPT_PASSTHROUGH_DATETIME
)
"""numpy arrays natively (a non-contiguous one through ``_plain``); dataclasses and datetimes
through ``_plain`` as with the standard encoder, so both give the same JSON values."""


def omit_none(obj: Any) -> Any:
    """``obj`` with every object key whose value is None left out, at any depth; a dataclass
    also leaves out a non-finite float field equal to its default (``z_max_m = inf``), which
    the reader's rebuild restores. For nested payloads (a mission, an outcome)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None or (
                isinstance(value, float)
                and not math.isfinite(value)
                and isinstance(f.default, float)
                and value == f.default
            ):
                continue
            out[f.name] = omit_none(value)
        return out
    if isinstance(obj, Mapping):
        return {str(k): omit_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [omit_none(v) for v in obj]
    return obj


def encode(payload: Mapping[str, Any]) -> bytes:
    """Compact strict JSON of a payload (numpy arrays and scalars allowed); a top-level key
    whose value is None is left out (see :func:`omit_none` for nested ones)."""
    for value in payload.values():
        if value is None:
            payload = {k: v for k, v in payload.items() if v is not None}
            break
    # orjson first (10x the standard encoder on a pose record). It writes null for a
    # non-finite float, so any null sends the payload down the standard path, which notes
    # them (a payload that holds None in a list gets the same JSON there).
    try:
        data = orjson.dumps(payload, default=_plain, option=_ORJSON_OPTIONS)
    except TypeError:  # orjson.JSONEncodeError: an integer beyond 64 bits, a non-str key...
        data = b"null"
    if b"null" not in data:
        return data
    dump = _fast_encode or _encoder.encode
    try:
        text = dump(payload)
    except ValueError:  # a non-finite float somewhere
        payload = _note_non_finite(payload)
        try:
            text = dump(payload)
        except ValueError:  # deeper than a top-level array: tagged in place
            text = dump(_tag_non_finite(payload))
    return text.encode("utf-8")


def _is_non_finite(value: Any) -> bool:
    return isinstance(value, float) and not math.isfinite(value)


def _note_non_finite(payload: Mapping[str, Any]) -> dict[str, Any]:
    """Top-level non-finite scalars left out and array items set to 0.0, each noted in
    ``nonfinite`` (see the module docstring)."""
    out: dict[str, Any] = {}
    notes: list[dict[str, Any]] = []
    for key, value in payload.items():
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if _is_non_finite(value):
            notes.append({"field": key, "value": repr(float(value))})
            continue
        if isinstance(value, (list, tuple)) and any(_is_non_finite(v) for v in value):
            items = list(value)
            for i, item in enumerate(items):
                if _is_non_finite(item):
                    notes.append({"field": key, "index": i, "value": repr(float(item))})
                    items[i] = 0.0
            value = items
        out[key] = value
    if notes:
        out[NONFINITE_KEY] = notes
    return out


def _restore_non_finite(message: dict[str, Any]) -> None:
    for note in message.pop(NONFINITE_KEY, ()):
        value = float(note["value"])
        if "index" in note:
            message[note["field"]][note["index"]] = value
        else:
            message[note["field"]] = value


def _untag(obj: dict[str, Any]) -> Any:
    if len(obj) == 1 and FLOAT_TAG in obj:
        return float(obj[FLOAT_TAG])
    return obj


def decode(data: bytes) -> dict[str, Any]:
    """Inverse of :func:`encode` (raises ValueError on bad JSON or a non-object)."""
    if _TAG_BYTES in data:
        value = json.loads(data, object_hook=_untag)
    else:
        value = json.loads(data)
    if not isinstance(value, dict):
        raise ValueError("message is not a JSON object")
    if _NONFINITE_BYTES in data:
        _restore_non_finite(value)
    return value


def dataclass_to_dict(obj: Any) -> dict[str, Any]:
    """A (nested, frozen) dataclass as a plain dict; tuples become lists."""
    return dataclasses.asdict(obj)


def dataclass_from_dict(cls: type, data: Any) -> Any:
    """Rebuild a dataclass of type ``cls`` from :func:`dataclass_to_dict`'s output.

    Follows the type hints: nested dataclasses, ``X | None``, ``Literal[...]``, ``tuple[X, ...]``,
    ``tuple[X, Y]``, ``list[X]``, ``dict[str, X]`` and plain scalars. Unknown keys are an error
    (ValueError), missing keys take the field's default.
    """
    return _convert(cls, data)


def _convert(hint: Any, value: Any) -> Any:
    if hint is Any:
        return value
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value)
            except (TypeError, ValueError) as exc:
                errors.append(str(exc))
        raise ValueError("; ".join(errors) or f"{value!r} does not match {hint}")
    if origin is typing.Literal:
        if value not in args:
            raise ValueError(f"expected one of {list(args)}, got {value!r}")
        return value
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v) for v in value)
        if len(args) != len(value):
            raise ValueError(f"expected {len(args)} items, got {len(value)}")
        return tuple(_convert(a, v) for a, v in zip(args, value, strict=True))
    if origin is list:
        return [_convert(args[0], v) for v in value]
    if origin is dict:
        return {k: _convert(args[1], v) for k, v in value.items()}
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if not isinstance(value, Mapping):
            raise ValueError(f"{hint.__name__}: expected an object, got {type(value).__name__}")
        hints = typing.get_type_hints(hint)
        names = {f.name for f in dataclasses.fields(hint) if f.init}
        unknown = set(value) - names
        if unknown:
            raise ValueError(f"{hint.__name__}: unknown fields {sorted(unknown)}")
        return hint(**{k: _convert(hints[k], v) for k, v in value.items()})
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"expected a number, got {value!r}")
        return float(value)
    if hint in (int, str, bool):
        if not isinstance(value, hint) or (hint is int and isinstance(value, bool)):
            raise ValueError(f"expected {hint.__name__}, got {value!r}")
        return value
    return value


def dataclass_json_schema(cls: type) -> dict[str, Any]:
    """JSON-schema of :func:`dataclass_to_dict`'s output for ``cls``, from its type hints.

    ``X | None`` gives X's schema (null is allowed by convention, not by the schema), tuples and
    lists give arrays, Literals give strings. Arrays of arrays are refused (Foxglove cannot read
    them), as are hints this function does not know.
    """
    return _hint_schema(cls, cls.__name__)


def _hint_schema(hint: Any, where: str) -> dict[str, Any]:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        if len(options) != 1:
            raise ValueError(f"{where}: unions other than X | None are not supported")
        return _hint_schema(options[0], where)
    if origin is typing.Literal:
        return {"type": "string", "enum": list(args)}
    if origin in (tuple, list):
        items = {a for a in args if a is not Ellipsis}
        if len(items) != 1:
            raise ValueError(f"{where}: a sequence of mixed types")
        item = _hint_schema(items.pop(), where)
        if item.get("type") == "array":
            raise ValueError(f"{where}: arrays of arrays are not supported")
        return {"type": "array", "items": item}
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        hints = typing.get_type_hints(hint)
        fields = [f for f in dataclasses.fields(hint) if f.init]
        props = {f.name: _hint_schema(hints[f.name], f"{where}.{f.name}") for f in fields}
        return {"type": "object", "properties": props}
    scalars = {float: "number", int: "integer", str: "string", bool: "boolean"}
    if hint in scalars:
        return {"type": scalars[hint]}
    raise ValueError(f"{where}: no JSON-schema for {hint!r}")
