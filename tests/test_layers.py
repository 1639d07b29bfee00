"""The packages import each other in one direction only: a package imports only packages of
its own layer or below (:data:`LAYERS`, lowest first), so the pure core never reaches up into
links, the runner or the commands."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "rrtapf_flight"
LAYERS = (
    ("errors", "params", "closing", "child"),
    ("mission",),
    ("planning",),
    ("apf",),
    ("metrics",),
    ("controller",),
    ("flightlog",),
    ("sim",),
    ("link",),
    ("runner",),
    ("replay", "papersim"),
    ("plots",),
    ("rehearsal", "bench"),
    ("commands",),
    ("cli",),
)
"""Layers, lowest first (the data flows mission -> planning -> apf -> controller -> link/runner
-> flightlog -> replay; the runner writes the log, so the log's package sits below it)."""
PURE = ("params", "mission", "planning", "apf", "metrics", "controller")
"""The deterministic core: no cflib, no sockets, no threads, no clocks."""
MEASURES_ITSELF = {"planning/plan.py": "time"}
"""The one exception: the planner reports its own compute time (UavPlan.planning_time_s, the
only field of a plan that is not a function of the inputs and the seed)."""


def _layer(name: str) -> int:
    for index, names in enumerate(LAYERS):
        if name in names:
            return index
    raise AssertionError(f"rrtapf_flight.{name} is in no layer of tests/test_layers.py")


def _imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
        elif isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
    return names


def _package(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def test_that_no_package_imports_a_higher_layer():
    wrong = []
    for path in PACKAGE.rglob("*.py"):
        own = _package(path)
        if own == "__init__":
            continue
        for name in _imports(path):
            parts = name.split(".")
            if parts[0] != "rrtapf_flight" or len(parts) < 2:
                continue
            if _layer(parts[1]) > _layer(own):
                wrong.append(f"{path.relative_to(PACKAGE)} imports {name}")
    assert wrong == []


def test_that_the_core_imports_no_cflib_socket_thread_or_clock():
    banned = ("cflib", "socket", "threading", "time", "subprocess", "multiprocessing")
    wrong = [
        f"{path.relative_to(PACKAGE)} imports {name}"
        for path in PACKAGE.rglob("*.py")
        if _package(path) in PURE
        for name in _imports(path)
        if name.split(".")[0] in banned
        and MEASURES_ITSELF.get(str(path.relative_to(PACKAGE))) != name
    ]
    assert wrong == []
