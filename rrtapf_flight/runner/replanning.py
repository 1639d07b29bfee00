"""Re-planning in flight, the runner's side: triggers, the worker process, the swap, the log.

Each tick :meth:`ReplanControl.apply` first swaps in every new path that has arrived (at the
tick boundary, before the navigator's tick, so a tick uses one path per UAV from start to end);
after the tick :meth:`ReplanControl.check` looks for UAVs to re-plan:

- ``blocked``: a tracked obstacle, where it is now (grown while stale) or where its velocity
  takes it within ``replan.predict``, lies within ``replan.block_fraction`` of
  ``planner.clearance`` of the next ``replan.horizon`` of the UAV's remaining path (the new
  path avoids that sweep too, with the whole clearance);
- ``stalled``: the UAV's progress along its path has not advanced for ``replan.stall_time``,
  away from the goal (a local minimum of the potential); time its reference is held (a stale
  pose, a blind UAV coming down) does not count.

A request holds everything the plan depends on (:class:`ReplanRequest`); it goes to the worker
process (:mod:`rrtapf_flight.runner.replan_worker`) without waiting, and the APF flies on
meanwhile. Every outcome is one ``/rrtapf/replan`` record at the tick it happened: ``applied``
(with the new path, so ``replay --rerun`` swaps it in at the same tick), ``failed`` (no path),
``late`` (no answer by ``replan.deadline``) or ``lost`` (the worker process died: re-planning
is off for the rest of the flight). A UAV is re-planned at most once per
``replan.min_interval``; a failed or late re-plan is tried again after it.
"""

from __future__ import annotations

import queue
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from rrtapf_flight.child import start_child
from rrtapf_flight.controller.navigator import Navigator, NavigatorTick
from rrtapf_flight.controller.obstacles import ObstacleScene
from rrtapf_flight.planning.replan import ReplanRequest, ReplanResult, blocking_obstacle

CHECK_EVERY = 5
"""Ticks between two looks for blocked paths (10 Hz at 50 Hz)."""
WORKER_START_S = 3.0
"""What a worker started for a request may take to start (an interpreter, numpy, scipy)."""


class ReplanWorker:
    """The worker process and the threads that talk to it (the loop never waits on a pipe)."""

    def __init__(self, rrt: Any, smoothing: Any) -> None:
        self.process, self.conn = start_child(
            "rrtapf_flight.runner.replan_worker", new_session=True
        )
        self.answers: queue.SimpleQueue = queue.SimpleQueue()
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()
        self._outbox.put((rrt, smoothing))
        self.alive = True
        threading.Thread(target=self._write, daemon=True, name="rrtapf-replan-out").start()
        threading.Thread(target=self._read, daemon=True, name="rrtapf-replan-in").start()

    def submit(self, request: ReplanRequest) -> None:
        self._outbox.put(request)

    def _write(self) -> None:
        while True:
            message = self._outbox.get()
            if message is None:
                return
            try:
                self.conn.send(message)
            except (OSError, ValueError):
                return

    def _read(self) -> None:
        while True:
            try:
                self.answers.put(self.conn.recv())
            except (EOFError, OSError, ValueError):
                self.alive = False
                return

    def close(self) -> None:
        """Stop the worker at once (it holds nothing worth keeping) and never wait for it: the
        landing that follows must not wait on a planner."""
        self.alive = False
        self._outbox.put(None)
        try:
            self.process.kill()
        except OSError:
            pass
        threading.Thread(target=self.process.wait, daemon=True, name="rrtapf-replan-reap").start()


@dataclass
class _Pending:
    request: ReplanRequest
    sent_s: float
    allowance_s: float = 0.0
    """Extra time to answer: a request sent while the worker starts waits for its start."""


class ReplanControl:
    """The re-planning of one navigation phase (see the module docstring)."""

    def __init__(
        self,
        mission: Any,
        navigator: Navigator,
        seed: int,
        log: Any,
        worker: ReplanWorker | None = None,
    ) -> None:
        self.mission, self.navigator, self.seed, self.log = mission, navigator, seed, log
        self.params = mission.replan
        self.tracked = np.array(mission.tracked_indices(), dtype=int)
        self.worker = worker
        self.pending: dict[int, _Pending] = {}
        self.last_s: dict[int, float] = {}
        """When each UAV was last re-planned (asked)."""
        n = len(mission.uavs)
        self.progress = np.full(n, -1)
        self.progress_s = np.zeros(n)
        self.count = 0
        self.latencies_s: list[float] = []
        """Trigger to new path, per applied re-plan."""
        self.lost = False
        zone = mission.zone
        self._zone = (zone.x_min_m, zone.x_max_m, zone.y_min_m, zone.y_max_m)
        self.block_clearance_m = mission.planner.clearance_m * self.params.block_fraction
        self._worker_started_s = -np.inf

    @classmethod
    def start(cls, mission: Any, navigator: Navigator, seed: int, log: Any) -> ReplanControl | None:
        """The re-planning of a mission (None when ``replan.enabled`` is off). With tracked
        obstacles the worker starts now, warm before takeoff; without, only at the first
        stall (its start costs a second of CPU that most flights never need)."""
        if not mission.replan.enabled:
            return None
        control = cls(mission, navigator, seed, log)
        if mission.tracked_indices():
            control.worker = control._new_worker()  # warm by the navigation: no allowance
        return control

    def _new_worker(self) -> ReplanWorker:
        return ReplanWorker(self.mission.planner, self.mission.smoothing)

    # ---- at the start of a tick

    def apply(self, tick: int, now_s: float, t_ns: int) -> None:
        """Swap in the paths that arrived; give up on late ones."""
        worker = self.worker
        if worker is None:
            return
        while True:
            try:
                result, planning_s = worker.answers.get_nowait()
            except queue.Empty:
                break
            self._answered(result, planning_s, tick, now_s, t_ns)
        for index, pending in list(self.pending.items()):
            if now_s - pending.sent_s > self.params.deadline_s + pending.allowance_s:
                del self.pending[index]
                self._record(
                    t_ns,
                    tick,
                    pending.request,
                    "late",
                    now_s - pending.sent_s,
                    None,
                    None,
                    f"no answer within {self.params.deadline_s:g} s",
                )
        if not worker.alive and not self.lost:
            self.lost = True
            self.log.event(
                t_ns,
                "replan_lost",
                None,
                "the re-planning worker process ended: "
                "no more re-plans in this flight (the APF flies on)",
                "none",
            )

    def _answered(
        self, result: ReplanResult, planning_s: float, tick: int, now_s: float, t_ns: int
    ) -> None:
        request = result.request
        pending = self.pending.get(request.uav_index)
        if pending is None or pending.request.number != request.number:
            return  # given up on as late: a newer request may be under way
        del self.pending[request.uav_index]
        latency = now_s - pending.sent_s
        if result.path_m is None:
            self._record(t_ns, tick, request, "failed", latency, planning_s, result, result.message)
            return
        self.navigator.replace_path(request.uav_index, result.path_m)
        self.progress[request.uav_index] = -1
        self.latencies_s.append(latency)
        self._record(t_ns, tick, request, "applied", latency, planning_s, result, "")

    # ---- after a tick

    def check(
        self, tick: int, now_s: float, out: NavigatorTick, scene: ObstacleScene, flying: np.ndarray
    ) -> None:
        """Ask for a re-plan of every flying UAV that needs one (and may have one now)."""
        if self.lost:
            return
        indices = self.navigator.follower.indices
        advanced = (indices != self.progress) | np.asarray(out.references.waiting, dtype=bool)
        self.progress_s[advanced] = now_s  # a reference held on purpose is not stalled
        self.progress = indices.copy()
        look = tick % CHECK_EVERY == 0 and len(self.tracked) > 0
        centers, radii = scene.swept(self.tracked, self.params.predict_s)
        moving = np.concatenate([self.tracked, np.arange(len(scene.radii_m), len(radii))])
        for i in np.flatnonzero(flying).tolist():
            recent = now_s - self.last_s.get(i, -np.inf) < self.params.min_interval_s
            if i in self.pending or recent:
                continue
            trigger = None
            if (
                now_s - self.progress_s[i] > self.params.stall_time_s
                and not out.at_goal[i]
                and not out.in_safe_zone[i]
            ):
                trigger = "stalled"
            elif (
                look
                and not out.in_safe_zone[i]
                and blocking_obstacle(
                    self.navigator.paths_m[i],
                    int(indices[i]),
                    self.params.horizon_m,
                    centers,
                    radii,
                    self.block_clearance_m,
                    moving,
                )
                is not None
            ):
                trigger = "blocked"
            if trigger is not None:
                self._ask(int(i), tick, now_s, trigger, out, centers, radii, moving)

    def _ask(
        self,
        index: int,
        tick: int,
        now_s: float,
        trigger: str,
        out: NavigatorTick,
        centers: np.ndarray,
        radii: np.ndarray,
        moving: np.ndarray,
    ) -> None:
        self.count += 1
        radii = np.array(radii, dtype=float)
        radii[moving] += self.params.obstacle_margin_m
        x, y = (float(v) for v in out.references.position_m[index])
        request = ReplanRequest(
            index,
            self.mission.uavs[index].id,
            self.count,
            tick,
            trigger,
            (x, y),
            tuple(self.mission.goal_m),
            self._zone,
            np.array(centers, dtype=float),
            radii,
            self.seed,
        )
        pending = self.pending[index] = _Pending(request, now_s)
        self.last_s[index] = now_s
        if self.worker is None:
            self.worker = self._new_worker()
            self._worker_started_s = now_s
        # requests sent while the worker starts wait for its start
        pending.allowance_s = max(0.0, self._worker_started_s + WORKER_START_S - now_s)
        self.worker.submit(request)

    def _record(
        self,
        t_ns: int,
        tick: int,
        request: ReplanRequest,
        status: str,
        latency_s: float,
        planning_s: float | None,
        result: ReplanResult | None,
        message: str,
    ) -> None:
        path = result.path_m if result is not None and result.path_m is not None else None
        self.log.replan(
            t_ns,
            tick,
            request.uav_id,
            number=request.number,
            trigger=request.trigger,
            status=status,
            requested_tick=request.tick,
            start_m=request.start_m,
            latency_s=latency_s,
            planning_time_s=planning_s,
            iterations=result.iterations if result is not None else None,
            path_m=path,
            message=message,
        )

    def close(self) -> None:
        if self.worker is not None:
            self.worker.close()
