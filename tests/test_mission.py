"""Mission files: loading, unit conversion, and one test per kind of mistake."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
import yaml

from rrtapf_flight.errors import MissionError
from rrtapf_flight.mission import load_mission
from rrtapf_flight.mission.yamlnodes import _syntax_error

REPO = Path(__file__).resolve().parents[1]

VALID = """\
name: test
units: cm
seed: 3
flight_zone: {x: [0, 200], y: [0, 200], z: [0, 150]}
goal: [170, 170]
safe_zone: {x: [145, 195], y: [145, 195]}
uavs:
  - {id: cf1, uri: radio://0/80/2M/E7E7E7E701, start: [18, 42, 20]}
  - {id: cf2, uri: radio://0/80/2M/E7E7E7E702, start: [14, 10, 50]}
obstacles:
  - {center: [80, 80], radius: 10, height: 150}
  - {center: [100, 120], radius: 10}
planner: {step: 5, max_iterations: 800, clearance: 8}
control: {max_speed: 30}
"""


def write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "mission.yaml"
    path.write_text(text)
    return str(path)


def load_error(tmp_path: Path, text: str) -> MissionError:
    path = write(tmp_path, text)
    with pytest.raises(MissionError) as caught:
        load_mission(path)
    error = caught.value
    assert str(error).startswith(f"{path}:"), str(error)
    assert "\n" not in str(error)
    return error


def test_that_a_valid_mission_is_converted_to_si_units(tmp_path):
    mission = load_mission(write(tmp_path, VALID))
    assert mission.name == "test" and mission.units == "cm" and mission.seed == 3
    assert mission.zone.x_max_m == pytest.approx(2.0) and mission.zone.z_max_m == pytest.approx(1.5)
    assert mission.goal_m == pytest.approx((1.7, 1.7))
    assert mission.uavs[1].start_m == pytest.approx((0.14, 0.10, 0.50))
    assert mission.obstacles[0].radius_m == pytest.approx(0.10)
    assert mission.obstacles[0].height_m == pytest.approx(1.5)
    assert mission.obstacles[1].height_m is None
    assert mission.planner.step_m == pytest.approx(0.05)
    assert mission.planner.max_iterations == 800
    assert mission.planner.clearance_m == pytest.approx(0.08)
    assert mission.control.max_speed_mps == pytest.approx(0.30)
    assert mission.control.rate_hz == 50.0  # default kept


def test_that_the_shipped_missions_load():
    for name in ("table3", "paper-low", "paper-high"):
        mission = load_mission(str(REPO / "missions" / f"{name}.yaml"))
        assert mission.name == name


def test_that_table3_matches_the_paper():
    mission = load_mission(str(REPO / "missions" / "table3.yaml"))
    assert [u.start_m for u in mission.uavs] == [
        pytest.approx(p) for p in [(0.18, 0.42, 0.20), (0.14, 0.10, 0.50), (0.44, 0.10, 0.70)]
    ]
    assert [o.center_m for o in mission.obstacles] == [
        pytest.approx(p) for p in [(0.8, 0.8), (1.0, 1.2), (1.3, 1.0)]
    ]
    assert mission.goal_m == pytest.approx((1.7, 1.7))
    assert mission.zone.x_max_m - mission.zone.x_min_m == pytest.approx(2.0)


# (description, old text, new text, expected line, expected field, words in the message)
MISTAKES = [
    ("syntax", "goal: [170, 170]", "goal: [170, 170", 5, "(top level)", "YAML syntax error: while parsing a flow sequence: expected ',' or ']', but got ':' (noticed on line 6)"),
    ("syntax on one line", "seed: 3", "seed: [3", 3, "(top level)", "YAML syntax error"),
    ("null for a mapping", "control: {max_speed: 30}", "control: null", 14, "control", "must be a mapping, not null"),
    ("boolean for an integer", "seed: 3", "seed: true", 3, "seed", "must be an integer, not boolean True"),
    ("list for a string", "name: test", "name: [a]", 1, "name", "not a list"),
    ("number for a unit", "units: cm", "units: 5", 2, "units", "not number 5"),
    ("string for a number", "seed: 3", "seed: three", 3, "seed", "must be an integer, not string 'three'"),
    ("block list under its key", "control: {max_speed: 30}", "control:\n  - 30", 14, "control", "must be a mapping"),
    ("scalar under its key", "seed: 3", "seed:\n  3.5", 4, "seed", "must be an integer"),
    ("NUL character", "seed: 3", "seed: 3\x00", 3, "(top level)", "character #x0000 is not allowed"),
    ("unknown top key", "seed: 3", "sede: 3", 3, "sede", "unknown key"),
    ("missing key", "goal: [170, 170]\n", "", 1, "goal", "missing required key"),
    (
        "unknown nested key",
        "radius: 10}",
        "radius: 10, colour: red}",
        12,
        "obstacles[1].colour",
        "unknown key",
    ),
    (
        "wrong type",
        "max_iterations: 800",
        "max_iterations: many",
        13,
        "planner.max_iterations",
        "must be an integer",
    ),
    (
        "boolean is not a number",
        "radius: 10, height",
        "radius: yes, height",
        11,
        "obstacles[0].radius",
        "must be a number",
    ),
    ("nan", "step: 5", "step: .nan", 13, "planner.step", "finite"),
    (
        "negative radius",
        "radius: 10, height",
        "radius: -3, height",
        11,
        "obstacles[0].radius",
        "must be > 0",
    ),
    ("zero radius", "radius: 10}", "radius: 0}", 12, "obstacles[1].radius", "must be > 0"),
    ("negative parameter", "max_speed: 30", "max_speed: -30", 14, "control.max_speed", "> 0"),
    ("parameter too large", "max_speed: 30", "max_speed: 3000", 14, "control.max_speed", "must be <= 500"),
    ("iteration budget", "max_iterations: 800", "max_iterations: 999999999", 13, "planner.max_iterations", "must be <= 100000"),
    ("margin leaves no zone", "control: {max_speed: 30}", "control: {max_speed: 30, zone_margin: 75}", 14, "control", "leaves no flight zone"),
    ("zone too large", "x: [0, 200], y: [0, 200]", "x: [0, 200000], y: [0, 200]", 4, "flight_zone", "at most 100000 cm across"),
    ("unknown unit", "units: cm", "units: inch", 2, "units", "must be one of m, cm, mm"),
    (
        "wrong point length",
        "start: [18, 42, 20]",
        "start: [18, 42]",
        8,
        "uavs[0].start",
        "3 elements",
    ),
    ("empty zone", "x: [0, 200], y", "x: [200, 200], y", 4, "flight_zone.x", "low < high"),
    ("reversed zone", "x: [0, 200], y", "x: [200, 0], y", 4, "flight_zone.x", "low <= high"),
    (
        "start outside zone",
        "start: [18, 42, 20]",
        "start: [218, 42, 20]",
        8,
        "uavs[0].start",
        "outside the flight zone",
    ),
    (
        "start too high",
        "start: [18, 42, 20]",
        "start: [18, 42, 200]",
        8,
        "uavs[0].start",
        "outside the flight zone",
    ),
    (
        "goal outside zone",
        "goal: [170, 170]",
        "goal: [270, 170]",
        5,
        "goal",
        "outside the flight zone",
    ),
    (
        "start inside obstacle",
        "start: [18, 42, 20]",
        "start: [82, 78, 20]",
        8,
        "uavs[0].start",
        "inside the obstacle",
    ),
    (
        "start near obstacle",
        "start: [18, 42, 20]",
        "start: [80, 65, 20]",
        8,
        "uavs[0].start",
        "within planner.clearance",
    ),
    (
        "goal inside obstacle",
        "center: [100, 120]",
        "center: [165, 165]",
        12,
        "obstacles[1]",
        "goal",
    ),
    (
        "overlapping starts",
        "start: [14, 10, 50]",
        "start: [18, 42, 25]",
        9,
        "uavs[1].start",
        "overlaps",
    ),
    ("duplicate id", "id: cf2", "id: cf1", 9, "uavs[1].id", "duplicate UAV id"),
    ("duplicate uri", "E7E7E7E702", "E7E7E7E701", 9, "uavs[1].uri", "reaches the same Crazyflie as"),
    ("same crazyflie, other spelling", "radio://0/80/2M/E7E7E7E702", "radio://0/080/2M/e7e7e7e701/", 9, "uavs[1].uri", "reaches the same Crazyflie as 'radio://0/80/2M/E7E7E7E701' (line 8)"),
    ("same crazyflie, other dongle", "radio://0/80/2M/E7E7E7E702", "radio://1/80/2M/E7E7E7E701", 9, "uavs[1].uri", "reaches the same Crazyflie"),
    ("uri non-ascii digit", "radio://0/80/2M/E7E7E7E701", "radio://\uff10/80/2M/E7E7E7E701", 8, "uavs[0].uri", "neither a number"),
    ("uri fragment", "radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E701#x", 8, "uavs[0].uri", "fragment"),
    ("uri option twice", "radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E701?rate_limit=1&rate_limit=2", 8, "uavs[0].uri", "given more than once"),
    ("uri zero rate limit", "radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E701?rate_limit=0", 8, "uavs[0].uri", "positive integer"),
    ("uri unclosed ipv6", "radio://0/80/2M/E7E7E7E701", "'udp://[::1:1234'", 8, "uavs[0].uri", "Invalid IPv6 URL"),
    ("uri user", "radio://0/80/2M/E7E7E7E701", "udp://user:pw@h:1234", 8, "uavs[0].uri", "no user or password"),
    ("goal near obstacle", "center: [100, 120]", "center: [170, 155]", 12, "obstacles[1]", "within planner.clearance of this obstacle"),
    ("goal inside the braking keep-out", "center: [100, 120]", "center: [170, 150]", 12, "obstacles[1]", "is 10 cm from this obstacle, closer than the braking keep-out (12.5 cm"),
    (
        "unknown uri scheme",
        "radio://0/80/2M/E7E7E7E701",
        "bluetooth://cf1",
        8,
        "uavs[0].uri",
        "unknown scheme 'bluetooth'",
    ),
    ("radio data rate", "radio://0/80/2M/E7E7E7E701", "radio://0/80/3M/E7E7E7E701", 8, "uavs[0].uri", "data rate '3M'"),
    ("udp port", "radio://0/80/2M/E7E7E7E701", "udp://127.0.0.1:99999", 8, "uavs[0].uri", "port must be"),
    ("start on the floor", "start: [18, 42, 20]", "start: [18, 42, 0]", 8, "uavs[0].start", "below safety.min_altitude"),
    ("start under the margin", "start: [18, 42, 20]}\n", "start: [18, 42, 5]}\n", 8, "uavs[0].start", "below safety.min_altitude"),
    ("start above the margin", "start: [14, 10, 50]", "start: [14, 10, 145]", 9, "uavs[1].start", "minus control.zone_margin"),
    ("yaw without its unit", "start: [18, 42, 20]}", "start: [18, 42, 20], yaw: 90}", 8, "uavs[0].yaw", "unknown key (did you mean yaw_deg? known: id, start, uri, yaw_deg)"),
    ("yaw out of range", "start: [18, 42, 20]}", "start: [18, 42, 20], yaw_deg: 270}", 8, "uavs[0].yaw_deg", "must be <= 180"),
    ("anchor", "start: [18, 42, 20]}", "start: &s [18, 42, 20]}", 8, "uavs[0].start", "anchors and aliases"),
    ("alias", "start: [14, 10, 50]", "start: *s", 9, "uavs[1].start", "anchors and aliases"),
    ("recursive alias", "seed: 3", "seed: &a [*a, *a]", 3, "seed", "anchors and aliases"),
    ("deep nesting", "seed: 3", "seed: " + "[" * 40 + "]" * 40, 3, "seed" + "[0]" * 12 + "...", "nested more than 32"),
    ("huge integer", "seed: 3", "seed: " + "9" * 5000, 3, "seed", "too many digits"),
    ("seed too large", "seed: 3", "seed: " + str(2**63), 3, "seed", "must be <= 9223372036854775807"),
    ("python tag", "seed: 3", "seed: !!python/object:os.system ls", 3, "seed", "cannot read this value"),
    ("timestamp tag", "seed: 3", "seed: !!timestamp abc", 3, "seed", "cannot read this value as !!timestamp"),
    ("bool tag", "seed: 3", "seed: !!bool maybe", 3, "seed", "cannot read this value as !!bool"),
    ("empty int tag", "seed: 3", "seed: !!int ''", 3, "seed", "cannot read this value as !!int"),
    ("empty float tag", "radius: 10, height: 150}\n  - {center: [100", "radius: !!float '', height: 150}\n  - {center: [100", 11, "obstacles[0].radius", "cannot read this value as !!float"),
    ("seq tag on a scalar", "goal: [170, 170]", "goal: !!seq abc", 5, "goal", "a list (!!seq) is not a value"),
    ("a date", "seed: 3", "seed: 2026-12-17", 3, "seed", "a date (!!timestamp) is not a value"),
    ("binary", "seed: 3", "seed: !!binary aGVsbG8=", 3, "seed", "a bytes (!!binary) is not a value"),
    ("integer too large for a float", "radius: 10, height", "radius: 1" + "0" * 400 + ", height", 11, "obstacles[0].radius", "an integer too large for a mission file"),
    ("exponent number", "radius: 10, height", "radius: 1e1, height", None, None, None),
    ("an explicit string stays text", "id: cf1", "id: !!str 7", None, None, None),
    ("a leading-zero id stays text", "id: cf1", "id: 09", None, None, None),
    ("an explicit float of an integer", "clearance: 8", "clearance: !!float 8", None, None, None),
    ("an explicit octal integer", "seed: 3", "seed: !!int 010", 3, "seed", "write numbers in decimal"),
    ("signed bare fraction", "radius: 10, height", "radius: +.5e1, height", None, None, None),
    ("octal integer", "radius: 10, height", "radius: 010, height", 11, "obstacles[0].radius", "write numbers in decimal"),
    ("hex integer", "seed: 3", "seed: 0x" + "f" * 5000, 3, "seed", "write numbers in decimal"),
    ("sexagesimal integer", "seed: 3", "seed: 1:30", 3, "seed", "write numbers in decimal"),
    ("underscored integer", "seed: 3", "seed: 1_000", 3, "seed", "write numbers in decimal"),
    ("hex in a tag", "seed: 3", "seed: !!int 0x" + "f" * 5000, 3, "seed", "write numbers in decimal"),
    ("a tag on a mapping", "safe_zone: {x", "safe_zone: !zone {x", 6, "safe_zone", "the tag !zone is not allowed"),
    ("a boolean key", "seed: 3\n", "seed: 3\nyes: 1\n", 4, "yes", "unknown key"),
    ("escape beyond unicode", "name: test", 'name: "\\UFFFFFFFF"', 1, "(top level)", "YAML syntax error"),
    ("spline too fine", "control: {max_speed: 30}", "control: {max_speed: 30}\nsmoothing: {control_spacing: 0.001}", 15, "smoothing", "too fine for this zone"),
    ("length unit absurd", "control: {max_speed: 30}", "control: {max_speed: 30}\napf: {length_unit: 1e-300}", 15, "apf.length_unit", "must be >= 0.1"),
    ("dongle beyond any machine", "radio://0/80/2M/E7E7E7E701", "radio://99999999999999999999/80/2M/E7E7E7E701", 8, "uavs[0].uri", "dongle"),
    ("same udp drone by name", "radio://0/80/2M/E7E7E7E701, start: [18, 42, 20]}\n  - {id: cf2, uri: radio://0/80/2M/E7E7E7E702", "udp://localhost:19850, start: [18, 42, 20]}\n  - {id: cf2, uri: udp://127.0.0.1:19850", 9, "uavs[1].uri", "reaches the same Crazyflie"),
    ("a name of two lines", "name: test", 'name: "a\\nb"', 1, "name", "must be one line without tabs"),
    ("a long value", "units: cm", "units: " + "c" * 500000, 2, "units", "must be one of m, cm, mm, not 'ccccc"),
    ("exponent number too large", "radius: 10, height", "radius: 1e400, height", 11, "obstacles[0].radius", "'1e400' is too large"),
    ("control character", "name: test", 'name: "a\\0b"', 1, "name", "contains U+0000, not printable text"),
    ("merge key", "seed: 3\n", "seed: 3\ncontrol: {<<: {max_speed: 30}}\n", 4, "control", "merge keys (<<) are not allowed"),
    ("value key", "seed: 3\n", "seed: 3\ncontrol: {=: 30}\n", 4, "control", "value keys (=) are not allowed"),
    ("empty key", "seed: 3\n", "seed: 3\n'': 1\n", 4, "(top level)", "an empty key"),
    ("second document", "control: {max_speed: 30}\n", "control: {max_speed: 30}\n---\nname: x\n", 15, "(top level)", "second YAML document"),
    (
        "goal outside safe zone",
        "x: [145, 195], y",
        "x: [100, 150], y",
        6,
        "safe_zone",
        "contain the goal",
    ),
    ("duplicate key", "seed: 3\n", "seed: 3\nseed: 4\n", 4, "seed", "duplicate key"),
    (
        "list instead of mapping",
        "control: {max_speed: 30}",
        "control: [30]",
        14,
        "control",
        "must be a mapping",
    ),
    ("top level not a mapping", VALID, "- just\n- a list\n", 1, "(top level)", "must be a mapping"),
    ("empty file", VALID, "", 1, "(top level)", "empty"),
    ("only a comment", VALID, "# nothing here\n", 1, "(top level)", "empty"),
    ("bad literal", "seed: 3", "seed: 3.5", 3, "seed", "must be an integer"),
]


@pytest.mark.parametrize(
    "old,new,line,field,words", [m[1:] for m in MISTAKES], ids=[m[0] for m in MISTAKES]
)
def test_that_each_mistake_names_file_line_and_field(tmp_path, old, new, line, field, words):
    assert old in VALID
    if line is None:  # not a mistake: the file loads
        path = tmp_path / "mission.yaml"
        path.write_text(VALID.replace(old, new, 1))
        load_mission(str(path))
        return
    error = load_error(tmp_path, VALID.replace(old, new, 1))
    assert error.line == line, str(error)
    assert error.field == field, str(error)
    assert words in error.message, str(error)


@pytest.mark.parametrize(("text", "line", "message"), [
    ("a: 1\nb: c: d\n", 2, "YAML syntax error: mapping values are not allowed here"),
    ('a: 1\nb: "\\q"\n', 2, "YAML syntax error: while scanning a double-quoted scalar: found "
     "unknown escape character 'q'"),
    ("a: 1\nb: [1, 2\n", 2, "YAML syntax error: while parsing a flow sequence: expected ',' or "
     "']', but got '<stream end>' (noticed on line 3)"),
])
def test_that_a_syntax_error_names_where_the_construct_began(tmp_path, text, line, message):
    error = load_error(tmp_path, text)
    assert (error.line, error.field, error.message) == (line, "(top level)", message)


@pytest.mark.parametrize(("data", "line"), [(b"\n\xff", 2), (b"a: 1\n\nb: \xc3(", 3)])
def test_that_a_bad_byte_after_blank_lines_names_its_own_line(tmp_path, data, line):
    path = tmp_path / "bad.yaml"
    path.write_bytes(data)
    with pytest.raises(MissionError) as caught:
        load_mission(str(path))
    assert (caught.value.line, caught.value.field) == (line, "(file)")


def test_that_a_character_yaml_refuses_after_a_blank_first_line_names_its_line(tmp_path):
    error = load_error(tmp_path, "\nname: x\x01\n")
    assert (error.line, error.message) == (2, "character #x0001 is not allowed in YAML")


def test_that_a_yaml_error_without_a_position_names_the_first_line():
    error = _syntax_error("m.yaml", yaml.YAMLError("the stream ended"), "a: 1\nb: 2\n")
    assert (error.line, error.field, error.message) == (
        1, "(top level)", "YAML syntax error: the stream ended")


def test_that_a_lone_surrogate_is_refused_on_its_line(tmp_path):
    """libyaml refuses the escape as a syntax error, PyYAML's parser reads it and the loader
    refuses the string (printing it would fail)."""
    error = load_error(tmp_path, VALID.replace("name: test", 'name: "\\ud800"'))
    assert error.line == 1, str(error)
    assert "U+D800" in error.message or "invalid Unicode character escape" in error.message


def test_that_a_pipe_or_a_directory_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)  # open() would block until a writer came
    with pytest.raises(MissionError) as caught:
        load_mission(str(fifo))
    assert (caught.value.line, caught.value.field) == (1, "(file)")
    assert "not a regular file" in caught.value.message
    with pytest.raises(MissionError) as caught:
        load_mission(str(tmp_path))
    assert "is a directory" in caught.value.message


def test_that_a_file_of_too_many_values_is_refused_at_the_first_one_over(tmp_path):
    from rrtapf_flight.mission.yamlnodes import MAX_VALUES

    error = load_error(tmp_path, "bogus: [" + ",".join(["1"] * MAX_VALUES) + "]\n")
    assert (error.line, error.field) == (1, "(top level)")
    assert f"more than {MAX_VALUES} values" in error.message


def test_that_too_many_uavs_or_obstacles_are_refused_before_they_are_checked(tmp_path):
    from rrtapf_flight.mission.loader import MAX_UAVS
    from rrtapf_flight.mission.obstacles import MAX_OBSTACLES

    uav = "  - {id: cf1, uri: radio://0/80/2M/E7E7E7E701, start: [18, 42, 20]}\n"
    many = VALID.replace(uav, uav * (MAX_UAVS + 1))
    error = load_error(tmp_path, many)
    assert (error.line, error.field) == (7, "uavs"), str(error)
    assert f"a mission flies at most {MAX_UAVS}" in error.message
    pole = "  - {center: [80, 80], radius: 10, height: 150}\n"
    error = load_error(tmp_path, VALID.replace(pole, pole * (MAX_OBSTACLES + 1)))
    assert error.field == "obstacles" and f"at most {MAX_OBSTACLES}" in error.message


def test_that_the_planning_budget_of_a_whole_swarm_is_bounded(tmp_path):
    from rrtapf_flight.mission.loader import MAX_TOTAL_ITERATIONS

    uavs = "".join(
        f"  - {{id: cf{k}, uri: radio://0/80/2M/E7E7E7E7{k:02d}, start: [{20 + 25 * k}, 42, 20]}}\n"
        for k in range(6)
    )
    text = (
        VALID.split("uavs:\n")[0] + "uavs:\n" + uavs + "obstacles:" + VALID.split("obstacles:")[1]
    )
    per_uav = MAX_TOTAL_ITERATIONS // 6 + 1
    error = load_error(tmp_path, text.replace("max_iterations: 800", f"max_iterations: {per_uav}"))
    assert error.field == "planner" and f"at most {MAX_TOTAL_ITERATIONS}" in error.message
    path = tmp_path / "ok.yaml"
    path.write_text(text.replace("max_iterations: 800", f"max_iterations: {per_uav - 1}"))
    assert load_mission(str(path)).planner.max_iterations == per_uav - 1


def test_that_a_missing_file_is_a_mission_error(tmp_path):
    with pytest.raises(MissionError) as caught:
        load_mission(str(tmp_path / "nope.yaml"))
    assert "cannot read" in str(caught.value)
    assert (caught.value.line, caught.value.field) == (1, "(file)")


def test_that_binary_garbage_names_the_line_of_the_first_bad_byte(tmp_path):
    path = tmp_path / "garbage.yaml"
    path.write_bytes(b"name: x\nunits: cm\n" + bytes(range(128, 256)))
    with pytest.raises(MissionError) as caught:
        load_mission(str(path))
    assert (caught.value.line, caught.value.field) == (3, "(file)")
    assert "not a text file" in caught.value.message


def test_that_an_alias_bomb_is_refused_at_once_and_small(tmp_path):
    """Nine nested aliases of nine: 9**9 strings if expanded (gigabytes). Refused unexpanded."""
    import resource
    import time

    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi", strict=True):
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    started = time.process_time()
    error = load_error(tmp_path, "\n".join(lines) + "\n")
    assert "anchors and aliases" in error.message and error.line == 1
    assert time.process_time() - started < 1.0  # CPU time of the refusal, not wall time
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 100_000  # KiB


def test_that_a_file_too_large_is_refused_unread(tmp_path):
    from rrtapf_flight.mission.yamlnodes import MAX_FILE_BYTES

    path = tmp_path / "large.yaml"
    path.write_text("# " + "x" * (MAX_FILE_BYTES - 3) + "\n")  # exactly the limit: read
    assert path.stat().st_size == MAX_FILE_BYTES
    with pytest.raises(MissionError) as caught:
        load_mission(str(path))
    assert "the file is empty" in caught.value.message
    path.write_text("# " + "x" * (MAX_FILE_BYTES - 2) + "\n")  # one byte more: refused
    with pytest.raises(MissionError) as caught:
        load_mission(str(path))
    assert "larger than 1024 KiB" in caught.value.message
    assert (caught.value.line, caught.value.field) == (1, "(file)")


def test_that_nesting_exactly_as_deep_as_allowed_gets_past_the_depth_check(tmp_path):
    from rrtapf_flight.mission.yamlnodes import MAX_DEPTH

    deep = VALID.replace("seed: 3", "seed: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1))
    error = load_error(tmp_path, deep)  # the mapping itself is level 1
    assert "nested more than" not in error.message and error.field == "seed"
    deeper = VALID.replace("seed: 3", "seed: " + "[" * MAX_DEPTH + "]" * MAX_DEPTH)
    assert "nested more than" in load_error(tmp_path, deeper).message


def test_that_a_yaw_is_read_in_degrees_and_held_in_radians(tmp_path):
    mission = load_mission(write(tmp_path, VALID.replace("start: [18, 42, 20]}",
                                                         "start: [18, 42, 20], yaw_deg: 90}")))
    assert mission.uavs[0].yaw_rad == pytest.approx(math.pi / 2)
    assert mission.uavs[1].yaw_rad is None


def test_that_a_low_start_is_accepted_with_an_explicit_lower_minimum(tmp_path):
    text = VALID.replace("start: [18, 42, 20]", "start: [18, 42, 12]") + (
        "safety: {min_altitude: 10}\n")
    assert load_mission(write(tmp_path, text)).uavs[0].start_m[2] == pytest.approx(0.12)


def test_that_metres_and_centimetres_give_the_same_mission(tmp_path):
    in_m = VALID.replace("units: cm", "units: m")
    centimetres = load_mission(write(tmp_path, VALID))
    metres_text = (
        in_m.replace("[0, 200]", "[0, 2]")
        .replace("[0, 150]", "[0, 1.5]")
        .replace("[170, 170]", "[1.7, 1.7]")
        .replace("[145, 195]", "[1.45, 1.95]")
        .replace("[18, 42, 20]", "[0.18, 0.42, 0.2]")
        .replace("[14, 10, 50]", "[0.14, 0.1, 0.5]")
        .replace("[80, 80], radius: 10, height: 150", "[0.8, 0.8], radius: 0.1, height: 1.5")
        .replace("[100, 120], radius: 10", "[1.0, 1.2], radius: 0.1")
        .replace("step: 5", "step: 0.05")
        .replace("clearance: 8", "clearance: 0.08")
        .replace("max_speed: 30", "max_speed: 0.3")
    )
    metres = load_mission(write(tmp_path, metres_text))
    assert math.isclose(metres.planner.step_m, centimetres.planner.step_m)
    assert metres.uavs[0].start_m == pytest.approx(centimetres.uavs[0].start_m)
    assert metres.obstacles[1].center_m == pytest.approx(centimetres.obstacles[1].center_m)
    assert metres.control.max_speed_mps == pytest.approx(centimetres.control.max_speed_mps)
