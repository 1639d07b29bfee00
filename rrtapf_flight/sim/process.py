"""The simulator in a child process, with the same API as :class:`SimServer`.

``rrtapf fly --sim`` uses it so that the simulated drones do not compete with the flight loop
for the Python interpreter lock: the loop's timing in a dry run is then what it is beside real
drones (cflib's own threads remain, as in a real flight). The child ignores SIGINT, so a Ctrl-C
in the terminal reaches only the runner, which lands the simulated drones as it would real
ones; the child stops when told to, or when its parent goes away (the pipe closes).

The child is a fresh interpreter (``python -m rrtapf_flight.sim.child FD``), not a
:mod:`multiprocessing` spawn, so a user's script needs no ``if __name__ == "__main__"`` guard.
Requests travel as pickles over a socket pair (:class:`multiprocessing.connection.Connection`):
``ground_truth``, ``inject``, ``clear_faults``, ``time_s``, ``stats`` and ``cpu_time_s`` are
round trips of a few tens of microseconds.
"""

from __future__ import annotations

import signal
import subprocess
import threading
from collections.abc import Sequence
from types import TracebackType
from typing import Any

from rrtapf_flight.child import start_child
from rrtapf_flight.errors import RrtapfError
from rrtapf_flight.sim.faults import Fault
from rrtapf_flight.sim.server import mission_world
from rrtapf_flight.sim.specs import CylinderSpec, DroneTruth, SimDroneSpec

REQUESTS = (
    "ground_truth",
    "inject",
    "clear_faults",
    "time_s",
    "stats",
    "cpu_time_s",
    "start_motion",
    "obstacle_truth",
    "setpoint_arrivals",
    "radio_ack_delays_s",
)
"""The SimServer methods a parent may call."""
START_TIMEOUT_S = 30.0
"""A fresh interpreter imports numpy and binds the sockets well within this."""


class SimProcess:
    """:class:`SimServer` run in a spawned child process; start with ``with`` or :meth:`start`."""

    def __init__(
        self, drones: Sequence[SimDroneSpec], obstacles: Sequence[CylinderSpec] = (), **options: Any
    ) -> None:
        self._args = (list(drones), list(obstacles), dict(options))
        self._conn: Any = None
        self._process: Any = None
        self._lock = threading.Lock()
        self.uris: list[str] = []

    @classmethod
    def from_mission(cls, mission: Any, **options: Any) -> SimProcess:
        return cls(*mission_world(mission), **options)

    def start(self) -> SimProcess:
        self._process, self._conn = start_child("rrtapf_flight.sim.child")
        try:
            self._conn.send(self._args)
            ready = self._conn.poll(START_TIMEOUT_S)
            status, value = self._conn.recv() if ready else ("error", "no answer")
        except (EOFError, OSError) as exc:
            status, value = "error", f"the process ended ({exc or 'no answer'})"
        if status != "ok":
            self.stop()
            raise RrtapfError(f"the simulator process did not start: {value}")
        self.uris = list(value)
        return self

    @property
    def pid(self) -> int | None:
        """The child's process id while it runs."""
        return self._process.pid if self._process is not None else None

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def _call(self, *request: Any) -> Any:
        with self._lock:
            if self._conn is None:
                raise RrtapfError("the simulator process is not running")
            try:
                self._conn.send(request)
                status, value = self._conn.recv()
            except (EOFError, OSError) as exc:
                raise RrtapfError(f"the simulator process is gone ({exc})") from None
        if status != "ok":
            raise RrtapfError(f"simulator: {value}")
        return value

    def ground_truth(self) -> list[DroneTruth]:
        return self._call("ground_truth")

    def inject(self, index: int, fault: Fault) -> None:
        self._call("inject", index, fault)

    def clear_faults(self, index: int) -> None:
        self._call("clear_faults", index)

    def time_s(self) -> float:
        return self._call("time_s")

    def start_motion(self) -> None:
        self._call("start_motion")

    def obstacle_truth(self) -> list[tuple[float, float]]:
        return self._call("obstacle_truth")

    def stats(self) -> list[dict[str, int]]:
        return self._call("stats")

    def setpoint_arrivals(self, index: int) -> list[float]:
        return self._call("setpoint_arrivals", index)

    def radio_ack_delays_s(self, index: int) -> list[tuple[float, float]]:
        return self._call("radio_ack_delays_s", index)

    def cpu_time_s(self) -> float:
        return self._call("cpu_time_s")

    def stop(self) -> None:
        conn, process = self._conn, self._process
        self._conn = None
        if conn is not None:
            try:
                with self._lock:
                    conn.send(("stop",))
                    conn.poll(5.0)
            except (OSError, EOFError):
                pass
            conn.close()
        if process is not None:
            try:
                process.wait(5.0)
            except subprocess.TimeoutExpired:
                process.terminate()
                process.wait(2.0)
        self._process = None

    def __enter__(self) -> SimProcess:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()


def serve(conn: Any, drones: list, obstacles: list, options: dict) -> None:
    """The child: run a SimServer and answer requests until told to stop or orphaned."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from rrtapf_flight.sim.server import SimServer

    try:
        server = SimServer(drones, obstacles, **options).start()
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ok", server.uris))
    try:
        while True:
            try:
                request = conn.recv()
            except (EOFError, OSError):
                break
            name, args = request[0], request[1:]
            if name == "stop":
                conn.send(("ok", None))
                break
            if name not in REQUESTS:
                conn.send(("error", f"unknown request {name!r}"))
                continue
            try:
                conn.send(("ok", getattr(server, name)(*args)))
            except Exception as exc:  # noqa: BLE001 - one bad request must not stop the drones
                conn.send(("error", f"{name}: {type(exc).__name__}: {exc}"))
    finally:
        server.stop()
