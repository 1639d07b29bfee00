"""YAML documents as trees of nodes that remember their line, for `FILE:LINE: field: ...` errors.

PyYAML's composer keeps a start mark on every node; :func:`compose_file` walks that tree into
:class:`Node` objects (mapping, sequence or scalar) whose ``line`` is 1-based and whose ``path`` is
the dotted field name (``uavs[1].start``). Every failure raises :class:`MissionError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import yaml

from rrtapf_flight.errors import MissionError


@dataclass
class Node:
    """One YAML node: ``kind`` is "map", "seq" or "scalar"."""

    kind: str
    line: int
    path: str
    source: str
    value: Any = None
    """The Python value of a scalar; ``None`` for collections."""
    items: dict[str, Node] | list[Node] = field(default_factory=dict)
    """Children: ``dict`` for a mapping (insertion order kept), ``list`` for a sequence."""

    def error(self, message: str, *, child: str | None = None) -> MissionError:
        """A MissionError at this node (or naming one of its keys that is not there)."""
        name = self.path if child is None else join_path(self.path, child)
        return MissionError(self.source, self.line, name or "(top level)", message)

    def describe(self) -> str:
        if self.kind == "map":
            return "a mapping"
        if self.kind == "seq":
            return "a list"
        return f"{type_name(self.value)} {self.value!r}"


def join_path(parent: str, key: str) -> str:
    if key.startswith("["):
        return parent + key
    return f"{parent}.{key}" if parent else key


def type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    return type(value).__name__


def compose_file(path: str) -> Node:
    """Parse ``path`` into a :class:`Node` tree; syntax errors name their line."""
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as exc:
        raise MissionError(path, None, "", f"cannot read mission file: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise MissionError(path, None, "", "not a text file (UTF-8 expected)") from None
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            raise MissionError(path, 1, "", "the file is empty; a mission mapping is expected")
        return _walk(root, "", path, loader)
    except yaml.MarkedYAMLError as exc:
        # The context mark is where the broken construct began (an unclosed bracket's line);
        # the problem mark is where the parser noticed, named in the message when it differs.
        mark = exc.context_mark or exc.problem_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or "invalid YAML"
        if exc.context:
            problem = f"{exc.context}: {problem}"
        noticed = exc.problem_mark
        if noticed is not None and line is not None and noticed.line + 1 != line:
            problem += f" (noticed on line {noticed.line + 1})"
        raise MissionError(path, line, "", f"YAML syntax error: {problem}") from None
    except yaml.YAMLError as exc:
        raise MissionError(path, None, "", f"YAML error: {exc}") from None
    finally:
        loader.dispose()


def _walk(node: yaml.Node, path: str, source: str, loader: yaml.SafeLoader) -> Node:
    line = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        children: dict[str, Node] = {}
        for key_node, value_node in node.value:
            key_line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                raise MissionError(source, key_line, path or "(top level)", "keys must be names")
            key = str(loader.construct_object(key_node))
            if key in children:
                raise MissionError(source, key_line, join_path(path, key), "duplicate key")
            child = _walk(value_node, join_path(path, key), source, loader)
            child.line = key_line if child.kind != "scalar" else child.line
            children[key] = child
        return Node("map", line, path, source, items=children)
    if isinstance(node, yaml.SequenceNode):
        elements = [
            _walk(item, f"{path}[{index}]", source, loader) for index, item in enumerate(node.value)
        ]
        return Node("seq", line, path, source, items=elements)
    value = loader.construct_object(node)
    if isinstance(value, float) and not math.isfinite(value):
        raise MissionError(source, line, path, f"must be a finite number, not {value}")
    return Node("scalar", line, path, source, value=value)
