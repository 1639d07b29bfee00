"""Log replay (issue 5): what a flight log says happened, and a re-run of the controller.

::

    log = read_flight_log("logs/table3.mcap")
    series = flight_series(log)            # per-tick channels aligned by tick number
    report = build_report(log)             # the report of `rrtapf replay LOG --json`
    print(format_report(report))
    result = rerun(log)                    # today's Navigator on the recorded inputs
    result.matches, result.first_divergent_tick, result.uavs[0].max_difference
    export_csv(log, "out/")                # one CSV per channel

docs/replay.md defines every number of the report.
"""

from rrtapf_flight.replay.export import export_csv
from rrtapf_flight.replay.report import ReplayOptions, build_report, format_report
from rrtapf_flight.replay.rerun import RerunResult, UavRerun, format_rerun, rerun
from rrtapf_flight.replay.series import FlightSeries, flight_series

__all__ = [
    "FlightSeries",
    "ReplayOptions",
    "RerunResult",
    "UavRerun",
    "build_report",
    "export_csv",
    "flight_series",
    "format_report",
    "format_rerun",
    "rerun",
]
