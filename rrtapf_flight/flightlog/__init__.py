"""Flight logs: an MCAP file per flight, JSON messages, one channel per kind of record.

Write (the flight runner)::

    with FlightLogWriter("logs/run.mcap", run_info={"command": "fly", "sim": True}) as log:
        log.mission(mission, seed=7)
        log.plan("cf1", raw_path_m, smooth_path_m, iterations=312, nodes=290)
        log.preflight("cf1", "battery", True, 4.05, "4.05 V >= 3.7 V")
        log.phase("navigate")
        log.pose(t_ns, "cf1", x, y, z, vx, vy, vz, yaw_rad, estimator_ts_ms)   # any thread
        log.tick_input(t_ns, tick, ids, positions, velocities, yaws, receive_ns, est_ms, active)
        log.apf_forces(t_ns, tick, ids, apf_forces)          # or log.forces(...arrays)
        log.references(t_ns, tick, ids, ref_position_m, ref_velocity_mps)   # (N, 3) each
        log.setpoints(t_ns, tick, ids, setpoint_m)                        # (N, 3)
        log.loop(t_ns, tick, period_s, compute_s, overrun)
        log.monitor_event(t_ns, event)                     # or log.event(t_ns, kind, ...)
        log.outcome("success", "all UAVs landed", duration_s=41.2)

Read (replay)::

    flight = read_flight_log("logs/run.mcap")      # FlightLogError on a bad file
    flight.truncated, flight.format_version, flight.run_info, flight.channels()
    flight.messages("/rrtapf/setpoint")            # list of dicts, each with log_time_ns
    flight.poses("cf1").position_m                 # (K, 3) numpy array
    flight.tick_inputs().position_m                # (T, N, 3): what the controller read
    flight.mission()                               # the Mission dataclass, rebuilt

Log times are integer nanoseconds on the runner's clock. docs/flightlog.md lists every channel
with its fields, units and rate; :data:`CHANNELS` is the same table in code.
"""

from rrtapf_flight.flightlog.channels import CHANNELS, FORMAT_VERSION, ChannelSpec, Field
from rrtapf_flight.flightlog.reader import (
    FlightLog,
    ObstacleScenes,
    PoseTrack,
    TickInputs,
    TruthTrack,
    parse_flight_log,
    read_flight_log,
)
from rrtapf_flight.flightlog.writer import FlightLogWriter, default_log_path

__all__ = [
    "CHANNELS",
    "FORMAT_VERSION",
    "ChannelSpec",
    "Field",
    "FlightLog",
    "FlightLogWriter",
    "PoseTrack",
    "ObstacleScenes",
    "TickInputs",
    "TruthTrack",
    "default_log_path",
    "parse_flight_log",
    "read_flight_log",
]
