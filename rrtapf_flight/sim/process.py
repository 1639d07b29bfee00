"""The simulator in a child process, with the same API as :class:`SimServer`.

``rrtapf fly --sim`` uses it so that the simulated drones do not compete with the flight loop
for the Python interpreter lock: the loop's timing in a dry run is then what it is beside real
drones (cflib's own threads remain, as in a real flight). The child ignores SIGINT, so a Ctrl-C
in the terminal reaches only the runner, which lands the simulated drones as it would real
ones; the child stops when told to, or when its parent goes away (the pipe closes).

Requests travel over a :func:`multiprocessing.Pipe`: ``ground_truth``, ``inject``,
``clear_faults``, ``time_s``, ``stats`` and ``cpu_time_s`` are round trips of a few tens of
microseconds.
"""

from __future__ import annotations

import multiprocessing
import signal
import threading
from collections.abc import Sequence
from types import TracebackType
from typing import Any

from rrtapf_flight.errors import RrtapfError
from rrtapf_flight.sim.faults import Fault
from rrtapf_flight.sim.specs import CylinderSpec, DroneTruth, SimDroneSpec

REQUESTS = ("ground_truth", "inject", "clear_faults", "time_s", "stats", "cpu_time_s")
"""The SimServer methods a parent may call."""
START_TIMEOUT_S = 30.0
"""A fresh interpreter imports numpy and binds the sockets well within this."""


class SimProcess:
    """:class:`SimServer` run in a spawned child process; start with ``with`` or :meth:`start`."""

    def __init__(self, drones: Sequence[SimDroneSpec], obstacles: Sequence[CylinderSpec] = (),
                 **options: Any) -> None:
        self._args = (list(drones), list(obstacles), dict(options))
        self._conn: Any = None
        self._process: Any = None
        self._lock = threading.Lock()
        self.uris: list[str] = []

    @classmethod
    def from_mission(cls, mission: Any, **options: Any) -> SimProcess:
        drones = [SimDroneSpec(start_m=tuple(u.start_m)) for u in mission.uavs]
        obstacles = [CylinderSpec(center_m=tuple(o.center_m), radius_m=o.radius_m,
                                  height_m=o.height_m) for o in mission.obstacles]
        return cls(drones, obstacles, **options)

    def start(self) -> SimProcess:
        context = multiprocessing.get_context("spawn")
        parent, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(child, *self._args),
                                         name="rrtapf-sim", daemon=True)
        self._process.start()
        child.close()
        self._conn = parent
        if not parent.poll(START_TIMEOUT_S):
            self.stop()
            raise RrtapfError(f"the simulator process did not start within {START_TIMEOUT_S} s")
        status, value = parent.recv()
        if status != "ok":
            self.stop()
            raise RrtapfError(f"the simulator process failed to start: {value}")
        self.uris = list(value)
        return self

    def _call(self, *request: Any) -> Any:
        with self._lock:
            if self._conn is None:
                raise RrtapfError("the simulator process is not running")
            self._conn.send(request)
            status, value = self._conn.recv()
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

    def stats(self) -> list[dict[str, int]]:
        return self._call("stats")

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
            process.join(5.0)
            if process.is_alive():
                process.terminate()
                process.join(2.0)
        self._process = None

    def __enter__(self) -> SimProcess:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()


def _serve(conn: Any, drones: list, obstacles: list, options: dict) -> None:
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
