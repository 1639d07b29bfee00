"""YAML documents as trees of nodes that remember their line, for `FILE:LINE: field: ...` errors.

PyYAML's composer keeps a start mark on every node; :func:`compose_file` walks that tree into
:class:`Node` objects (mapping, sequence or scalar) whose ``line`` is 1-based and whose ``path`` is
the dotted field name (``uavs[1].start``). Every failure raises :class:`MissionError`.

A mission file may come from anyone, so nothing in it may take long or much memory to reject.
Before anything is composed, the file's event stream (linear in its size) is checked:

- a regular file (a FIFO or a device would block or never end), size at most
  :data:`MAX_FILE_BYTES`, UTF-8 text (a bad byte is named by its line);
- at most :data:`MAX_VALUES` values (a mission has a few hundred);
- no anchors or aliases: a mission has no use for them, and nine nested aliases in 450 bytes
  expand to gigabytes (an "alias bomb"), a recursive one to an endless tree;
- nesting at most :data:`MAX_DEPTH` deep (PyYAML's composer recurses);
- one document.

Scalars that do not construct (a 5000-digit integer, an unknown or misapplied ``!!`` tag, a
merge key), strings with control characters or lone surrogates, and values that are not plain
scalars (dates, binary) are errors on their line too. A plain ``1e-3`` is the number YAML 1.2
reads (YAML 1.1, PyYAML's, wants ``1.0e-3``). libyaml parses when PyYAML has it (30x faster).
"""

from __future__ import annotations

import math
import os
import re
import stat
from dataclasses import dataclass, field
from typing import Any

import yaml

from rrtapf_flight.errors import MissionError

MAX_FILE_BYTES = 1 << 20
"""A mission file is a few kilobytes; anything above 1 MiB is refused unread."""
MAX_DEPTH = 32
"""Deepest nesting of mappings and lists a mission file may have (it needs 4)."""
MAX_VALUES = 100_000
"""Most values (scalars, lists, mappings) a mission file may hold: swarm30.yaml has ~300."""
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml's parser (with PyYAML's safe constructors) where PyYAML was built with it."""
DECIMAL_NUMBER = r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
"""A finite number as people type it, in ASCII decimal (``float`` also takes ``１``, `` 1``,
``1_0``, ``nan``): the one grammar of numbers in mission files and on the command line."""
DECIMAL_INTEGER = r"[-+]?[0-9]+"
"""An integer in ASCII decimal (``int`` also takes `` 1``, ``1_0`` and fullwidth digits)."""
_YAML12_NUMBER = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)[eE][-+]?[0-9]+|[-+]\.[0-9]+")
"""``1e-3``, ``2E5``, ``+.5``: numbers in YAML 1.2, strings in YAML 1.1 (which wants a dot
before an exponent and no sign before a bare fraction). ``08`` stays a string, as in both."""
_PLAIN_INT = re.compile(r"[-+]?(0|[1-9][0-9]*)")
_PLAIN_FLOAT = re.compile(rf"{DECIMAL_NUMBER}|[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)")
"""Plain integers and floats in decimal: YAML 1.1 also reads ``010`` (octal 8), ``0x1F``,
``0b101``, ``1:30`` (90) and ``1_000``, which a mission file refuses as surely misread."""
_INT_TAG, _FLOAT_TAG, _STR_TAG = (f"tag:yaml.org,2002:{t}" for t in ("int", "float", "str"))
_COLLECTION_TAGS = {"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"}
MAX_INT_BITS = 1024
"""Larger integers (over ~308 digits) are refused: no float holds them."""
SHOWN_CHARS = 60
"""Values in messages are cut to this many characters (a 500 kB value is not echoed)."""
_SCALAR_TYPES = (str, int, float, bool, type(None))
_NOT_TEXT = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\ud800-\udfff]")
"""Control characters (tab and newline excepted) and lone surrogates: not printable text."""
_MERGE_TAG = "tag:yaml.org,2002:merge"
_VALUE_TAG = "tag:yaml.org,2002:value"
TOP = "(top level)"
FILE = "(file)"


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
        return MissionError(self.source, self.line, name or TOP, message)

    def describe(self) -> str:
        if self.kind == "map":
            return "a mapping"
        if self.kind == "seq":
            return "a list"
        return f"{type_name(self.value)} {shown(self.value)}"


def shown(value: Any) -> str:
    """``repr(value)``, cut to :data:`SHOWN_CHARS` characters for a message."""
    text = repr(value)
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 3] + "..."


def join_path(parent: str, key: str) -> str:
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


def read_text(path: str) -> str:
    """The file's text, or a MissionError naming the file (not a regular file, too large,
    unreadable, not UTF-8)."""
    if not path:
        raise MissionError("''", 1, FILE, "no mission file named (an empty path)")
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise MissionError(path, 1, FILE, f"cannot read mission file: {exc.strerror}") from None
    except ValueError as exc:  # a NUL in the path
        raise MissionError(repr(path), 1, FILE, f"cannot read mission file: {exc}") from None
    if stat.S_ISDIR(mode):
        raise MissionError(path, 1, FILE, "is a directory, not a mission file")
    if not stat.S_ISREG(mode):
        raise MissionError(path, 1, FILE, "not a regular file (a pipe or a device?)")
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise MissionError(path, 1, FILE, f"cannot read mission file: {exc.strerror}") from None
    if len(data) > MAX_FILE_BYTES:
        raise MissionError(
            path, 1, FILE, f"larger than {MAX_FILE_BYTES // 1024} KiB: not a mission file"
        ) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MissionError(
            path, line, FILE, f"not a text file (byte 0x{data[exc.start]:02X} is not UTF-8)"
        ) from None


class _Position:
    """The field path of each event of a YAML event stream (``uavs[0].start``)."""

    def __init__(self) -> None:
        self._stack: list[list[Any]] = []
        """Per open collection: [kind, its path, expecting a key?, last key, last index]."""

    def path(self, event: yaml.Event) -> str:
        """The path of the node ``event`` starts (call once per node event, in order)."""
        if not self._stack:
            return ""
        top = self._stack[-1]
        kind, parent = top[0], top[1]
        if kind == "seq":
            top[4] += 1
            return f"{parent}[{top[4]}]"
        if top[2]:  # a key
            top[2] = False
            top[3] = str(getattr(event, "value", "?"))
            return parent
        top[2] = True
        return join_path(parent, top[3])

    def open(self, event: yaml.Event, path: str) -> None:
        kind = "map" if isinstance(event, yaml.MappingStartEvent) else "seq"
        self._stack.append([kind, path, True, "?", -1])

    def close(self) -> None:
        self._stack.pop()

    @property
    def depth(self) -> int:
        return len(self._stack)


def _check_events(text: str, path: str) -> set[tuple[int, int]]:
    """Refuse anchors, aliases, deep nesting and extra documents, from the event stream;
    returns where (line, column) the scalars with an explicit tag (``!!str 7``) start."""
    position = _Position()
    documents = values = 0
    explicit: set[tuple[int, int]] = set()
    for event in yaml.parse(text, Loader=_LOADER):
        line = event.start_mark.line + 1
        if isinstance(event, yaml.DocumentStartEvent):
            documents += 1
            if documents > 1:
                raise MissionError(
                    path, line, TOP, "a second YAML document: a mission file holds one"
                )
        if isinstance(event, yaml.CollectionEndEvent):
            position.close()
            continue
        if not isinstance(event, yaml.NodeEvent):
            continue
        values += 1
        if values > MAX_VALUES:
            raise MissionError(
                path, line, TOP, f"more than {MAX_VALUES} values: not a mission file"
            )
        if isinstance(event, yaml.ScalarEvent) and event.tag not in (None, "!"):
            explicit.add((event.start_mark.line, event.start_mark.column))
        where = position.path(event) or TOP
        if isinstance(event, yaml.AliasEvent) or event.anchor is not None:
            name = event.anchor
            raise MissionError(
                path,
                line,
                where,
                f"YAML anchors and aliases (&{name}, "
                f"*{name}) are not allowed in a mission file: write the value out",
            )
        if isinstance(event, yaml.CollectionStartEvent):
            position.open(event, "" if where == TOP else where)
            if position.depth > MAX_DEPTH:
                cut = where[:40] + "..."  # 32 levels make a path of 63+ characters
                raise MissionError(
                    path,
                    line,
                    cut,
                    f"nested more than {MAX_DEPTH} levels deep: not a mission file",
                )
    return explicit


def _syntax_error(path: str, exc: yaml.YAMLError, text: str) -> MissionError:
    if isinstance(exc, yaml.reader.ReaderError):  # a character YAML does not allow
        line = text.count("\n", 0, max(0, exc.position)) + 1
        return MissionError(
            path, line, TOP, f"character #x{exc.character:04X} is not allowed in YAML"
        )
    # The context mark is where the broken construct began (an unclosed bracket's line); the
    # problem mark is where the parser noticed, named in the message when it differs.
    began = getattr(exc, "context_mark", None)
    noticed = getattr(exc, "problem_mark", None)
    line = (began or noticed).line + 1 if (began or noticed) is not None else 1
    problem = " ".join((getattr(exc, "problem", None) or str(exc) or "invalid YAML").split())
    context = getattr(exc, "context", None)
    if context:
        problem = f"{' '.join(context.split())}: {problem}"
    if began is not None and noticed is not None and noticed.line != began.line:
        problem += f" (noticed on line {noticed.line + 1})"
    return MissionError(path, line, TOP, f"YAML syntax error: {problem}")


REPARSE_BYTES = 64 * 1024
"""Files up to this size that libyaml finds wrong are parsed again by PyYAML for its error."""


def _clearer_error(exc: yaml.YAMLError, text: str) -> yaml.YAMLError:
    """PyYAML's own error for ``text`` where libyaml found one: it names the character or the
    token it got (libyaml's says less); for a small file only, PyYAML being 30x slower."""
    if _LOADER is yaml.SafeLoader or len(text) > REPARSE_BYTES:
        return exc
    try:
        for _ in yaml.parse(text, Loader=yaml.SafeLoader):
            pass
    except yaml.YAMLError as python_exc:
        return python_exc
    except Exception:  # noqa: BLE001 - PyYAML's reader fails on some escapes (\UFFFFFFFF)
        return exc
    return exc


def compose_file(path: str) -> Node:
    """Parse ``path`` into a :class:`Node` tree; every problem names its line."""
    text = read_text(path)
    try:
        explicit = _check_events(text, path)
    except yaml.YAMLError as exc:
        raise _syntax_error(path, _clearer_error(exc, text), text) from None
    loader = _LOADER(text)
    try:
        root = loader.get_single_node()
        if root is None:
            raise MissionError(path, 1, TOP, "the file is empty; a mission mapping is expected")
        return _walk(root, "", path, loader, explicit)
    except yaml.YAMLError as exc:
        raise _syntax_error(path, exc, text) from None
    finally:
        loader.dispose()


def _construct(node: yaml.Node, path: str, source: str, loader: yaml.SafeLoader) -> Any:
    line = node.start_mark.line + 1
    try:
        return loader.construct_object(node)
    except yaml.constructor.ConstructorError as exc:
        raise MissionError(
            source, line, path or TOP, f"cannot read this value: {exc.problem}"
        ) from None
    except (ValueError, OverflowError, TypeError) as exc:
        why = "a number with too many digits" if "digits" in str(exc) else str(exc)
        raise MissionError(source, line, path or TOP, f"cannot read this value: {why}") from None
    except Exception:  # noqa: BLE001 - PyYAML's constructors fail in many ways on bad tags
        raise MissionError(
            source, line, path or TOP, f"cannot read this value as {_tag(node)}"
        ) from None


def _tag(node: yaml.Node) -> str:
    return node.tag.replace("tag:yaml.org,2002:", "!!")


def _scalar(
    node: yaml.ScalarNode,
    path: str,
    source: str,
    loader: yaml.SafeLoader,
    explicit: set[tuple[int, int]],
) -> Any:
    """The Python value of a scalar node: a plain scalar, readable text, finite numbers;
    ``explicit``: where the scalars with a tag written out start (``!!str 7`` stays text)."""
    line = node.start_mark.line + 1
    tagged = (node.start_mark.line, node.start_mark.column) in explicit
    if node.tag in (_MERGE_TAG, _VALUE_TAG):
        what = "merge keys (<<)" if node.tag == _MERGE_TAG else "value keys (=)"
        raise MissionError(
            source, line, path or TOP, f"YAML {what} are not allowed in a mission file"
        )
    plain = not node.style  # plain: None, libyaml ""
    if plain and not tagged and node.tag == _STR_TAG and _YAML12_NUMBER.fullmatch(node.value):
        value: Any = float(node.value)
        if not math.isfinite(value):
            raise MissionError(source, line, path or TOP, f"{shown(node.value)} is too large")
        return value
    if plain and (
        (node.tag == _INT_TAG and not _PLAIN_INT.fullmatch(node.value))
        or (node.tag == _FLOAT_TAG and not _PLAIN_FLOAT.fullmatch(node.value))
    ):
        raise MissionError(
            source,
            line,
            path or TOP,
            f"{shown(node.value)}: write numbers in decimal (YAML 1.1 reads a leading 0 as "
            "octal, 0x as hex, 1:30 as 90 and drops _)",
        )
    value = _construct(node, path, source, loader)
    if isinstance(value, int) and not isinstance(value, bool):
        if value.bit_length() > MAX_INT_BITS:
            raise MissionError(source, line, path or TOP, "an integer too large for a mission file")
    if not isinstance(value, _SCALAR_TYPES):
        raise MissionError(
            source,
            line,
            path or TOP,
            f"a {type_name(value)} ({_tag(node)}) is not a value a mission file may hold",
        )
    if isinstance(value, str) and (bad := _NOT_TEXT.search(value)) is not None:
        raise MissionError(
            source,
            line,
            path or TOP,
            f"contains U+{ord(bad.group()):04X}, not printable text",
        )
    if isinstance(value, float) and not math.isfinite(value):
        raise MissionError(source, line, path or TOP, f"must be a finite number, not {value}")
    return value


def _walk(
    node: yaml.Node,
    path: str,
    source: str,
    loader: yaml.SafeLoader,
    explicit: set[tuple[int, int]],
) -> Node:
    line = node.start_mark.line + 1
    if isinstance(node, yaml.CollectionNode) and node.tag not in _COLLECTION_TAGS:
        raise MissionError(
            source, line, path or TOP, f"the tag {_tag(node)} is not allowed in a mission file"
        )
    if isinstance(node, yaml.MappingNode):
        children: dict[str, Node] = {}
        for key_node, value_node in node.value:
            key_line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                raise MissionError(source, key_line, path or TOP, "keys must be names")
            _scalar(key_node, path, source, loader, explicit)  # its tag, its characters
            key = key_node.value  # the text: "yes:" is the key "yes", not True
            if not key.strip():
                raise MissionError(source, key_line, path or TOP, "an empty key")
            if key in children:
                raise MissionError(source, key_line, join_path(path, key), "duplicate key")
            child = _walk(value_node, join_path(path, key), source, loader, explicit)
            child.line = key_line if child.kind != "scalar" else child.line
            children[key] = child
        return Node("map", line, path, source, items=children)
    if isinstance(node, yaml.SequenceNode):
        elements = [
            _walk(item, f"{path}[{index}]", source, loader, explicit)
            for index, item in enumerate(node.value)
        ]
        return Node("seq", line, path, source, items=elements)
    return Node("scalar", line, path, source, value=_scalar(node, path, source, loader, explicit))
