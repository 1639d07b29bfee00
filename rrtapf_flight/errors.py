"""One exception root for everything the project raises on purpose.

The CLI turns any :class:`RrtapfError` into one line on stderr and exit status 2 (bad input)
or 1 (a failure at run time), never a traceback.
"""

from __future__ import annotations


class RrtapfError(Exception):
    """Root of all errors raised by rrtapf_flight."""

    exit_status = 1


class MissionError(RrtapfError):
    """A mission file is malformed: names the file, the line and the field."""

    exit_status = 2

    def __init__(self, path: str, line: int | None, field: str, message: str) -> None:
        self.path = path
        self.line = line
        self.field = field
        self.message = message
        where = f"{path}:{line}" if line is not None else path
        super().__init__(f"{where}: {field}: {message}" if field else f"{where}: {message}")


class UsageError(RrtapfError):
    """A command-line argument is wrong."""

    exit_status = 2


class PlanningError(RrtapfError):
    """No path could be planned; the message names the UAV."""

    exit_status = 1


class LinkError(RrtapfError):
    """A Crazyflie link could not be opened or was lost."""


class PreflightError(RrtapfError):
    """A preflight check failed; the message names the UAV and the reason."""

    def __init__(self, uav_id: str, reason: str) -> None:
        self.uav_id = uav_id
        self.reason = reason
        super().__init__(f"preflight {uav_id}: {reason}")


class FlightLogError(RrtapfError):
    """A file is not a readable flight log (or is from a newer format version)."""

    exit_status = 2
