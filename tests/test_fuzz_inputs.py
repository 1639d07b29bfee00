"""Fuzzing the inputs: mutated mission files and random command lines never give a traceback,
never hang, and fail with one line and exit status 2.

Seeded generators (reproducible: a failure prints the seed and the input): mutations of the
shipped missions (bytes flipped, lines dropped, doubled or swapped, hostile YAML spliced in:
anchors, aliases, deep nesting, huge numbers, tags, odd types), and command lines of every
command with random, mostly invalid, values. The process's CPU time per case is bounded as a
hang detector (not a timing figure).
"""

from __future__ import annotations

import contextlib
import io
import random
import re
import time
from pathlib import Path

import pytest

from rrtapf_flight import cli
from rrtapf_flight.errors import MissionError
from rrtapf_flight.mission import load_mission

REPO = Path(__file__).resolve().parents[1]
MISSIONS = sorted((REPO / "missions").glob("*.yaml"))
ERROR_LINE = re.compile(r"^.+:\d+: \S.*: .+$")
"""``FILE:LINE: field.path: message``."""
CPU_LIMIT_S = 2.0
"""CPU seconds one case may take: far above a real rejection, far below a hang."""

HOSTILE = [
    "&a [1, 2]",
    "*a",
    "&a [*a, *a]",
    "[" * 50 + "]" * 50,
    "9" * 5000,
    "-9" * 2000,
    "!!python/object:os.system ls",
    "!!binary aGVsbG8=",
    "2026-12-15",
    "~",
    "{}",
    "[]",
    "{a: {b: {c: {d: {e: 1}}}}}",
    "1e400",
    "-.inf",
    ".nan",
    "'\u202e\u0000'",
    "\t",
    "%YAML 1.1",
    "---",
    "...",
    "? [a]: b",
    "!!set {a, b}",
    "0x7fffffffffffffffff",
    "yes",
    "[18, 42, 0]",
    "[18, 42]",
    "[18, 42, 20, 1]",
    "radio://0/80/9M/E7",
    "udp://x:0",
    "[0, 1e9]",
    "[5, 5]",
    "-1",
    "0",
    "1e-12",
    "1000000000",
    "!!timestamp abc",
    "!!bool maybe",
    "!!int ''",
    "!!float ''",
    "1" + "0" * 400,
    "!!seq abc",
    "!!map x",
    "'udp://[::1:1234'",
    '"\\ud800"',
    '"a\\0b"',
    "{<<: {a: 1}}",
    "=",
    "1e9",
    "''",
]


def mutate(text: str, rng: random.Random) -> str:
    """One random mutation of a mission file's text."""
    lines = text.splitlines()
    choice = rng.randrange(7)
    k = rng.randrange(len(lines))
    if choice == 0:  # flip bytes
        data = bytearray(text.encode())
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return data.decode("utf-8", errors="replace")
    if choice == 1:
        del lines[k]
    elif choice == 2:
        lines.insert(k, lines[rng.randrange(len(lines))])
    elif choice == 3:
        j = rng.randrange(len(lines))
        lines[k], lines[j] = lines[j], lines[k]
    elif choice in (4, 5):  # a value replaced by something hostile
        line = lines[k]
        if ":" in line:
            key = line.split(":", 1)[0]
            lines[k] = f"{key}: {rng.choice(HOSTILE)}"
        else:
            lines[k] = rng.choice(HOSTILE)
    else:  # a number in the line scaled wildly
        lines[k] = re.sub(
            r"\d+",
            lambda m: str(int(m.group()) * rng.choice([0, -1, 1000, 10**9, 10**30])),
            lines[k],
            count=1,
        )
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("seed", range(1000))
def test_that_a_mutated_mission_loads_or_is_one_line_naming_file_line_and_field(tmp_path, seed):
    rng = random.Random(seed)
    source = MISSIONS[seed % len(MISSIONS)]
    text = source.read_text()
    for _ in range(rng.randint(1, 3)):
        text = mutate(text, rng)
    path = tmp_path / "fuzz.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    started = time.process_time()
    try:
        load_mission(path)
    except MissionError as err:
        message = str(err)
        assert "\n" not in message, message
        assert ERROR_LINE.match(message), message
        assert message.startswith(f"{path}:"), message
        assert err.exit_status == 2
    assert time.process_time() - started < CPU_LIMIT_S, (seed, text)


def _value(rng: random.Random) -> str:
    return rng.choice(
        [
            "-1",
            "0",
            "1",
            "nan",
            "inf",
            "-inf",
            "1e308",
            "x",
            "",
            "3.5",
            "99999",
            "0:drop@nan",
            "0:loss=2",
            "9:drop",
            "0:stall=0",
            "0:melt",
            "1:drop@1e9",
            "0:latency=nan",
            "cf1=bluetooth://x",
            "cf9=udp://1.2.3.4:5",
            "/nonexistent_dir/x.mcap",
            "-5",
            "2:lighthouse-loss=-1@2",
            "10" * 30,
        ]
    )


INVALID = {
    "--seed": "-5",
    "--time-limit": "nan",
    "--connect-timeout": "-1",
    "--sim-fault": "0:drop@nan",
    "--uri": "cf1=bluetooth://x",
    "--log": "/nonexistent_dir/x.mcap",
    "--sim-link": "tcp",
    "--realtime-priority": "50",
    "--plot": "/nonexistent_dir/p.png",
    "--count": "0",
    "--base-port": "70000",
    "--fault": "0:melt",
    "--duration": "inf",
    "--seeds": "0",
    "--first-seed": "-1",
    "--workers": "0",
    "--max-epochs": "x",
    "--scenario": "medium",
    "--tolerance": "nan",
    "--collision-distance": "0",
    "--spacing": "-1",
    "--jobs": "0",
    "--preset": "mine",
    "--set": "goal_gradient=steep",
}
"""One value of each option that must be refused."""
COMMANDS = {
    "fly": [
        "--seed",
        "--time-limit",
        "--connect-timeout",
        "--sim-fault",
        "--uri",
        "--log",
        "--sim-link",
        "--realtime-priority",
    ],
    "plan": ["--seed", "--plot"],
    "sim": ["--count", "--base-port", "--seed", "--fault", "--duration"],
    "paper-sim": [
        "--seeds",
        "--first-seed",
        "--workers",
        "--max-epochs",
        "--scenario",
        "--preset",
        "--set",
    ],
    "replay": ["--tolerance", "--collision-distance", "--spacing"],
    "rehearse": ["--jobs"],
}


def assert_refused_in_one_line(argv: list[str], capsys) -> None:
    """``rrtapf ARGV`` runs nothing: exit 2, one line on stderr, no traceback, no hang."""
    started = time.process_time()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            status = cli.main(argv)
    except SystemExit as exit_:
        status = exit_.code
    err = capsys.readouterr().err
    assert status == 2, (argv, status, err)
    assert len(err.strip().splitlines()) == 1, (argv, err)
    assert "Traceback" not in err
    assert time.process_time() - started < CPU_LIMIT_S, argv


FOUND_BY_HAND = [
    ["sim", "--count", "2", "--base-port", "65535", "--duration", "1"],
    ["sim", "--count", "100000", "--duration", "1"],
    ["sim", "--count", "1", "--host", "::1", "--duration", "1"],
    ["sim", "--count", "-1"],
    ["fly", "MISSION", "--sim", "--log", "/dev/full"],
    ["fly", "MISSION", "--sim", "--log", "~nouser_rrtapf/x.mcap"],
    ["fly", "MISSION", "--sim", "--live", "256.256.256.256:80"],
    ["fly", "MISSION", "--sim", "--live", "nonexistent.invalid:8765"],
    ["fly", "MISSION", "--sim", "--seed", "\uff11"],
    ["fly", "MISSION", "--sim", "--seed", " 1"],
    ["fly", "MISSION", "--sim", "--seed", "1_0"],
    ["fly", "MISSION", "--sim", "--sim-fault", "0:drop="],
    ["fly", "MISSION", "--sim", "--sim-fault", "\uff10:drop"],
    ["fly", "MISSION", "--sim", "--sim-fault", "0 :drop"],
    ["fly", "MISSION", "--sim", "--time-limit", "0x10"],
    ["fly", "MISSION", "--uri", "cf1=udp://[::1:5"],
    ["fly", "MISSION", "--uri", "cf1=radio://0/80/2M/E7E7E7E702"],
    [
        "fly",
        "MISSION",
        "--uri",
        "cf1=radio://0/80/2M/E7E7E7E7AA",
        "--uri",
        "cf1=radio://0/80/2M/E7E7E7E7BB",
    ],
    ["plan", "MISSION", "--plot", "DIR"],
    ["replay", "README.md", "--plot", "/nonexistent_dir/d"],
    ["replay", "README.md", "--export", "csv", "/nonexistent_dir/d"],
    ["replay", "/dev/zero"],
    ["replay", "DIR"],
    ["rehearse", "MISSION", "--keep-logs", "/nonexistent_dir/d"],
    ["rehearse", "MISSION", "--keep-logs", "MISSION"],
    ["paper-sim", "--seeds", "1", "--plot", "MISSION"],
    ["paper-sim", "--seeds", "1", "--set", "k_att=1e400"],
    ["plan", "FIFO"],
    ["paper-sim", "--seeds", "1", "--plot", "/proc/self"],
    ["paper-sim", "--seeds", "999999999999"],
    ["paper-sim", "--seeds", "1", "--max-epochs", "999999999999"],
    ["sim", "--count", "1", "--duration", "1e300"],
    ["fly", "MISSION", "--sim", "--log", "MISSION"],
    ["fly", "MISSION", "--sim", "--link-workers", "1000"],
    ["plan", "MISSION", "--plot", "MISSION"],
    ["rehearse", "MISSION", "--jobs", "1000"],
]
"""Command lines a hostile probe found to give a traceback, hang, or run (each refused now)."""


@pytest.mark.parametrize("argv", FOUND_BY_HAND, ids=[" ".join(a) for a in FOUND_BY_HAND])
def test_that_each_bad_command_line_found_by_hand_is_one_line_with_exit_status_2(
    argv, tmp_path, capsys
):
    import os

    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    table3 = str(REPO / "missions" / "table3.yaml")
    names = {"MISSION": table3, "DIR": str(tmp_path), "FIFO": str(fifo)}
    argv = [names.get(a, a) for a in argv]
    assert_refused_in_one_line(argv, capsys)


@pytest.mark.parametrize("seed", range(400))
def test_that_a_random_bad_command_line_is_one_line_with_exit_status_2(seed, capsys):
    """Each command line has at least one invalid value, so nothing may run: exit 2, one line
    on stderr, no traceback."""
    rng = random.Random(seed)
    command = rng.choice(sorted(COMMANDS))
    argv = [command]
    if command in ("fly", "plan", "sim", "rehearse"):
        argv.append(str(MISSIONS[seed % len(MISSIONS)]))
    elif command == "replay":
        argv.append(str(REPO / "README.md"))
    options = COMMANDS[command]
    for _ in range(rng.randint(1, 3)):
        argv += [rng.choice(options), _value(rng)]
    bad = rng.choice(options)
    argv += [bad, INVALID[bad]]
    if command == "fly":
        argv.append("--sim")
    assert_refused_in_one_line(argv, capsys)
