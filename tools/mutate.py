"""Mutation testing of the safety-relevant code: does any test notice a planted bug?

    python tools/mutate.py [--only runner/monitors.py ...] [--list] [--max N] [--seed S]

For each target file (:data:`TARGETS`, relative to ``rrtapf_flight/``), every mutation point of
its AST is tried in turn: a comparison flipped (``<`` / ``<=`` / ``>`` / ``>=``, ``==`` /
``!=``), ``and`` / ``or`` swapped, ``+`` / ``-`` and ``*`` / ``/`` swapped, a ``not`` dropped, a
number changed by one (or 0 to 1), ``True`` / ``False`` swapped, an ``if`` condition negated. The
mutated file replaces the original, the file's tests run (``pytest -x -q``, with a timeout), and
the original comes back. A mutant the tests do not fail on *survived*: a test is missing, or
the mutant is equivalent (it changes nothing observable; say why in the report).

Prints one line per survivor (file, line, what changed) and the counts per file. Exit status 0
when nothing survived. The source is restored even on Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import argparse
import ast
import copy
import random
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "rrtapf_flight"
TARGETS = {
    "runner/monitors.py": ["tests/test_monitors.py"],
    "controller/reference.py": ["tests/test_reference.py", "tests/test_navigator.py"],
    "planning/world.py": [
        "tests/planning/test_planning_world.py",
        "tests/planning/test_planning_broadphase.py",
    ],
    "mission/yamlnodes.py": ["tests/test_mission.py", "tests/test_fuzz_inputs.py"],
    "apf/forces.py": ["tests/apf"],
    "apf/scalar.py": ["tests/apf"],
    "flightlog/scan.py": [  # the reader's tests, not the real flight's (20 s per mutant)
        "tests/flightlog/test_flightlog_truncation.py",
        "tests/flightlog/test_flightlog_roundtrip.py",
        "tests/flightlog/test_flightlog_mcap_conformance.py",
    ],
    "runner/footprints.py": ["tests/test_crew.py", "tests/test_footprints.py"],
}
"""Mutated file -> the test files run against each of its mutants."""
TIMEOUT_S = 120.0

_COMPARE_SWAPS = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
    ast.Is: ast.IsNot,
    ast.IsNot: ast.Is,
    ast.In: ast.NotIn,
    ast.NotIn: ast.In,
}
_BINOP_SWAPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
EQUIVALENT_KEYWORDS = {
    "strict",
    "frozen",
    "slots",
    "kw_only",
    "exist_ok",
    "flush",
    "eq",
    "init",
    "repr",
    "daemon",
    "stacklevel",
}
"""Keyword arguments whose value changes nothing a test can see: ``zip(..., strict=True)`` on
equal lengths, dataclass options, logging and thread flags. Their constants are not mutated."""


def _equivalent_constants(tree: ast.AST) -> set[int]:
    """ids of constant nodes that are values of :data:`EQUIVALENT_KEYWORDS`."""
    return {
        id(k.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        for k in node.keywords
        if k.arg in EQUIVALENT_KEYWORDS
    }


@dataclass(frozen=True)
class Mutant:
    path: str
    index: int
    """The mutation point's position in the file's walk order."""
    line: int
    column: int
    """1-based, so that two mutants of one line can be told apart."""
    what: str


def _points(tree: ast.AST) -> Iterator[tuple[ast.AST, str, str]]:
    """(node, field or kind, description) of every mutation point, in walk order."""
    equivalent = _equivalent_constants(tree)
    for node in ast.walk(tree):
        if id(node) in equivalent:
            continue
        if isinstance(node, ast.Compare):
            for k, op in enumerate(node.ops):
                if type(op) in _COMPARE_SWAPS:
                    new = _COMPARE_SWAPS[type(op)].__name__
                    yield node, f"compare:{k}", f"{type(op).__name__} -> {new}"
        elif isinstance(node, ast.BoolOp):
            yield (
                node,
                "boolop",
                f"{type(node.op).__name__} -> " + ("Or" if isinstance(node.op, ast.And) else "And"),
            )
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINOP_SWAPS:
            yield (
                node,
                "binop",
                f"{type(node.op).__name__} -> " + (_BINOP_SWAPS[type(node.op)].__name__),
            )
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            yield node, "not", "drop not"
        elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
            yield node, "bool", f"{node.value} -> {not node.value}"
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, int | float)
            and not isinstance(node.value, bool)
        ):
            yield node, "number", f"{node.value!r} -> {_bumped(node.value)!r}"
        elif isinstance(node, ast.If | ast.While | ast.IfExp):
            yield node, "negate", "negate the condition"


def _bumped(value: float) -> float:
    if value == 0:
        return 1
    return value + 1 if isinstance(value, int) else value * 1.5


def mutate(source: str, index: int) -> tuple[str, int, str]:
    """The source with mutation point ``index`` applied; its line and description."""
    tree = ast.parse(source)
    for k, (node, kind, what) in enumerate(_points(tree)):
        if k != index:
            continue
        if kind.startswith("compare:"):
            j = int(kind.split(":")[1])
            node.ops[j] = _COMPARE_SWAPS[type(node.ops[j])]()
        elif kind == "boolop":
            node.op = ast.Or() if isinstance(node.op, ast.And) else ast.And()
        elif kind == "binop":
            node.op = _BINOP_SWAPS[type(node.op)]()
        elif kind == "not":
            _replace(tree, node, node.operand)
        elif kind == "bool":
            node.value = not node.value
        elif kind == "number":
            node.value = _bumped(node.value)
        elif kind == "negate":
            node.test = ast.UnaryOp(op=ast.Not(), operand=node.test)
        ast.fix_missing_locations(tree)
        return ast.unparse(tree), getattr(node, "lineno", 0), what
    raise IndexError(index)


def _replace(tree: ast.AST, old: ast.AST, new: ast.AST) -> None:
    for parent in ast.walk(tree):
        for field, value in ast.iter_fields(parent):
            if value is old:
                setattr(parent, field, new)
            elif isinstance(value, list):
                for k, item in enumerate(value):
                    if item is old:
                        value[k] = new


def mutants(rel: str) -> list[Mutant]:
    source = (PACKAGE / rel).read_text()
    tree = ast.parse(source)
    out = []
    for k, (node, _kind, what) in enumerate(_points(copy.deepcopy(tree))):
        out.append(
            Mutant(rel, k, getattr(node, "lineno", 0), getattr(node, "col_offset", -1) + 1, what)
        )
    return out


def _docstring_lines(source: str) -> set[int]:
    """Lines of docstrings (numbers in them are not code)."""
    lines: set[int] = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if (
            isinstance(body, list)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(getattr(body[0], "value", None), ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    return lines


def run_tests(tests: list[str]) -> bool:
    """True when the tests fail (the mutant is killed)."""
    try:
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "pytest",
                "-x",
                "-q",
                "-p",
                "no:cacheprovider",
                "-o",
                "addopts=",
                *tests,
            ],
            cwd=ROOT,
            capture_output=True,
            timeout=TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        return True  # a hang is noticed too
    return done.returncode != 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/mutate.py", description=__doc__)
    parser.add_argument("--only", nargs="+", default=list(TARGETS), choices=list(TARGETS))
    parser.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    parser.add_argument("--max", type=int, default=None, help="at most N mutants per file")
    parser.add_argument("--seed", type=int, default=0, help="which N, with --max")
    args = parser.parse_args(argv)
    # SIGTERM (a `timeout`, a CI cancel) unwinds like Ctrl-C, so the source is restored
    signal.signal(signal.SIGTERM, lambda signum, _frame: sys.exit(128 + signum))
    survivors = 0
    for rel in args.only:
        path = PACKAGE / rel
        original = path.read_text()
        skip = _docstring_lines(original)
        todo = [m for m in mutants(rel) if m.line not in skip]
        if args.max is not None and len(todo) > args.max:
            todo = sorted(random.Random(args.seed).sample(todo, args.max), key=lambda m: m.index)
        if args.list:
            for m in todo:
                print(f"{rel}:{m.line}:{m.column}: {m.what}")
            continue
        started, killed, alive = time.monotonic(), 0, []
        try:
            for m in todo:
                mutated, _, _ = mutate(original, m.index)
                path.write_text(mutated)
                if run_tests(TARGETS[rel]):
                    killed += 1
                else:
                    alive.append(m)
                    code = original.splitlines()[m.line - 1].strip() if m.line else ""
                    print(f"SURVIVED {rel}:{m.line}:{m.column}: {m.what}: {code}", flush=True)
        finally:
            path.write_text(original)
        survivors += len(alive)
        print(
            f"{rel}: {len(todo)} mutants, {killed} killed, {len(alive)} survived "
            f"({time.monotonic() - started:.0f} s)",
            flush=True,
        )
    return 0 if survivors == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
