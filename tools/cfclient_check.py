"""Connect the Crazyflie PC client (cfclient) to ``rrtapf sim`` and report what it shows.

    pip install cfclient          # in a venv of its own: it brings PyQt6
    rrtapf sim --count 1 &        # udp://127.0.0.1:19850
    QT_QPA_PLATFORM=offscreen python tools/cfclient_check.py [--uri udp://127.0.0.1:19850]

Runs cfclient's own main window (its tabs, its connect path) headless, connects through its
interface list, waits, shows every tab, and with ``--fly`` presses the flight tab's own arm,
take-off and land buttons; it prints: every traceback and every warning or error the client logged,
the battery and pose it received, and whether its log and parameter TOCs, memories and assist
modes filled. Exit 1 if anything went wrong. Not part of the test suite (cfclient is not a
dependency of this project); the README says what it found.
"""

from __future__ import annotations

import argparse
import logging
import sys
import threading
import traceback


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.records: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(f"{record.levelname} {record.name}: {record.getMessage()}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--uri", default="udp://127.0.0.1:19850")
    parser.add_argument("--seconds", type=float, default=8.0, help="how long to stay connected")
    parser.add_argument(
        "--fly",
        action="store_true",
        help="take off to 0.5 m and land with the client's high-level commander",
    )
    ns = parser.parse_args(argv)

    from PyQt6.QtWidgets import QApplication

    errors: list[str] = []
    sys.excepthook = lambda *exc: errors.append("".join(traceback.format_exception(*exc)))
    threading.excepthook = lambda a: errors.append(
        "".join(traceback.format_exception(a.exc_type, a.exc_value, a.exc_traceback))
    )
    collect = _Collect()
    logging.getLogger().addHandler(collect)

    app = QApplication(sys.argv)
    app.setStyle("Fusion")
    from cfclient.ui.main import MainUI
    from PyQt6.QtCore import QTimer

    window = MainUI()
    window.show()
    window.set_default_theme()
    connected = threading.Event()
    window.cf.connected.add_callback(lambda uri: connected.set())
    battery: list[float] = []
    window.batteryUpdatedSignal.connect(lambda ts, data, conf: battery.append(data["pm.vbat"]))
    facts: dict[str, object] = {}
    cf = window.cf

    def connect() -> None:
        window._connectivity_manager.set_interfaces([ns.uri], 0)
        window._connect()

    def show_tabs(index: int = 0) -> None:
        tabs = window.tab_widget
        if index < tabs.count():
            tabs.setCurrentIndex(index)
            QTimer.singleShot(300, lambda: show_tabs(index + 1))

    def inspect() -> None:
        facts["connected"] = connected.is_set()
        if not connected.is_set():
            return
        facts["log variables"] = sum(len(g) for g in cf.log.toc.toc.values())
        facts["parameters"] = sum(len(g) for g in cf.param.toc.toc.values())
        facts["memories"] = len(cf.mem.mems)
        flight_tab = next(
            (t for t in window.loaded_tab_toolboxes.values() if type(t).__name__ == "FlightTab"),
            None,
        )
        if flight_tab is not None:
            combo = flight_tab._assist_mode_combo
            facts["assist modes"] = [
                combo.itemText(i) for i in range(combo.count()) if combo.model().item(i).isEnabled()
            ]

    heights: list[float] = []

    def take_off() -> None:
        if ns.fly and connected.is_set():
            from cflib.crazyflie.log import LogConfig

            block = LogConfig("check", 100)
            block.add_variable("stateEstimate.z", "float")
            cf.log.add_config(block)
            block.data_received_cb.add_callback(
                lambda ts, data, conf: heights.append(data["stateEstimate.z"])
            )
            block.start()
            flight = window.loaded_tab_toolboxes["Flight Control"]
            window.tab_widget.setCurrentWidget(flight)
            facts["arm button enabled"] = flight.armButton.isEnabled()
            flight.armButton.click()  # the flight tab's own arm, take-off and land buttons

            def press_take_off() -> None:
                facts["take-off button enabled"] = flight.commanderTakeOffButton.isEnabled()
                flight.commanderTakeOffButton.click()

            QTimer.singleShot(800, press_take_off)

    def land() -> None:
        if ns.fly and connected.is_set():
            flight = window.loaded_tab_toolboxes["Flight Control"]
            facts["land button enabled"] = flight.commanderLandButton.isEnabled()
            flight.commanderLandButton.click()

    def finish() -> None:
        if ns.fly:
            facts["highest z after takeoff (estimate), m"] = max(heights, default=None)
            facts["last z (estimate), m"] = heights[-1] if heights else None
        facts["battery readings"] = len(battery)
        facts["last battery V"] = battery[-1] if battery else None
        cf.close_link()
        QTimer.singleShot(1000, app.quit)

    stay_ms = int(ns.seconds * 1000)
    for at_ms, step in (
        (1000, connect),
        (6000, show_tabs),
        (10000, inspect),
        (10500, take_off),
        (14000, land),
        (17000 + stay_ms, finish),
    ):
        QTimer.singleShot(at_ms, step)
    app.exec()
    out = sys.__stdout__  # the client's console tab takes sys.stdout over
    for key, value in facts.items():
        print(f"{key}: {value}", file=out)
    for line in collect.records:
        print(line, file=out)
    for text in errors:
        print(text, file=out)
    ok = (
        connected.is_set()
        and not errors
        and not any(r.startswith(("ERROR", "CRITICAL")) for r in collect.records)
    )
    print("clean" if ok else "NOT clean", file=out)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
