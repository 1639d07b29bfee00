"""Our simulated TOC against the stock firmware's variables (rrtapf_flight.sim.firmware_toc):
every firmware variable of the listed groups is simulated with the firmware's type, or named
as not simulated with a reason; nothing we simulate in those groups is invented.  Run with
``-s`` to see the gap."""

from __future__ import annotations

from rrtapf_flight.sim.firmware_toc import FIRMWARE_LOG, FIRMWARE_PARAMS, NOT_SIMULATED, SOURCES
from rrtapf_flight.sim.toc import LOG_VARS, PARAMS

OUR_DEFAULTS_DIFFER = {
    "stabilizer.estimator": "the firmware's 0 (auto) resolves to the Kalman filter (2) on a "
    "Lighthouse drone; we report what it resolves to",
    "stabilizer.controller": "likewise 0 (auto) resolves to PID (1)",
}


def _ours(kind: str) -> dict[str, tuple[int, float | None]]:
    if kind == "log":
        return {f"{v.group}.{v.name}": (v.type_code, None) for v in LOG_VARS}
    return {f"{p.group}.{p.name}": (p.type_byte, p.default) for p in PARAMS}


def _compare(kind: str, firmware: tuple) -> list[str]:
    ours = _ours(kind)
    groups = {v.group for v in firmware}
    reference = {v.full_name: v for v in firmware}
    problems = []
    for name, var in reference.items():
        if name not in ours:
            if name not in NOT_SIMULATED:
                problems.append(
                    f"{kind} {name}: in the firmware ({SOURCES[var.group]}), "
                    "neither simulated nor named as left out"
                )
            continue
        type_byte, default = ours[name]
        if type_byte != var.type_byte:
            problems.append(
                f"{kind} {name}: type 0x{type_byte:02x}, firmware 0x{var.type_byte:02x}"
            )
        if default is not None and default != var.default and name not in OUR_DEFAULTS_DIFFER:
            problems.append(f"{kind} {name}: default {default}, firmware {var.default}")
    for name in ours:
        if name.split(".")[0] in groups and name not in reference:
            problems.append(f"{kind} {name}: not a firmware variable of its group")
    return problems


def test_that_every_firmware_log_variable_is_simulated_or_named_as_left_out():
    assert _compare("log", FIRMWARE_LOG) == []


def test_that_every_firmware_parameter_is_simulated_with_its_type_and_default():
    assert _compare("param", FIRMWARE_PARAMS) == []


def test_that_what_is_left_out_is_in_the_firmware_and_not_simulated():
    firmware = {v.full_name for v in FIRMWARE_LOG + FIRMWARE_PARAMS}
    ours = set(_ours("log")) | set(_ours("param"))
    assert set(NOT_SIMULATED) <= firmware
    assert not set(NOT_SIMULATED) & ours
    print("\nfirmware variables not simulated:")
    for name, why in sorted(NOT_SIMULATED.items()):
        print(f"  {name}: {why}")
