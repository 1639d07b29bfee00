"""All UAVs of a mission at once: open every link in parallel, preflight in parallel, close all.

Opening is all or nothing: if any UAV does not answer (or refuses, or its URI is malformed)
within the timeout, every link that did open is closed again and one :class:`LinkError` names
each UAV that failed and why, before anything has taken off.

Each open link gets its own :class:`~rrtapf_flight.link.sender.LinkSender` (``swarm.senders``,
in the same order): commands in flight are posted there, so that a link whose sends block never
holds up another. Closing drains every sender (bounded) before the links close.

With ``link_workers=K`` the cflib links live in K worker processes
(:mod:`rrtapf_flight.link.workerpool`): ``swarm.links`` are then
:class:`~rrtapf_flight.link.workerpool.WorkerLink` proxies and ``swarm.senders`` their
mailboxes, with the same interfaces, and :meth:`SwarmLinks.board` is the telemetry the
workers write into shared memory. Nothing above this module needs to know which it got.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor

from rrtapf_flight.closing import ClosedOnExit
from rrtapf_flight.errors import LinkError, RrtapfError
from rrtapf_flight.link.board import TelemetryBoard
from rrtapf_flight.link.crazyflie_link import CrazyflieLink
from rrtapf_flight.link.observer import ObserverLink, run_observer_preflight
from rrtapf_flight.link.preflight import PreflightParams, PreflightResult, run_preflight
from rrtapf_flight.link.protocol import Link
from rrtapf_flight.link.realtime import DEFAULT_PRIORITY, Scheduling
from rrtapf_flight.link.sender import LinkSender
from rrtapf_flight.link.uri import parse_uri
from rrtapf_flight.link.workerpool import LinkWorkerPool
from rrtapf_flight.mission.model import Box


def _parallel(fn: Callable, items: Sequence, name: str) -> list:
    """``fn(item)`` for every item on its own thread; results (or the exception) in order."""
    if not items:
        return []
    with ThreadPoolExecutor(max_workers=len(items), thread_name_prefix=name) as pool:
        futures = [pool.submit(fn, item) for item in items]
        out = []
        for future in futures:
            err = future.exception()
            out.append(err if err is not None else future.result())
        return out


class SwarmLinks(ClosedOnExit):
    """The open links of a mission, in mission order. Use :meth:`open` (or ``with``)."""

    SENDER_DRAIN_S = 1.0
    """Closing waits at most this long for the senders to send what is pending."""

    def __init__(
        self, links: Sequence[Link], pool: LinkWorkerPool | None = None, observers: int = 0
    ) -> None:
        every = tuple(links)
        count = len(every) - observers
        self._all = every
        self.links: tuple[Link, ...] = every[:count]
        self.observers: tuple[ObserverLink, ...] = tuple(
            ObserverLink(link) for link in every[count:]
        )
        """The tracked obstacles' links (the last ``observers`` opened): read-only."""
        self.pool = pool
        """The worker processes that own the links (None: they live in this process)."""
        self.senders: tuple = (
            tuple(pool.senders[:count])
            if pool is not None
            else tuple(LinkSender(link, link.uav_id) for link in self.links)
        )
        self.connect_duration_s: float | None = None
        """Wall time of the parallel open (all links fully connected, telemetry started)."""
        self._board: TelemetryBoard | None = None
        self._observer_board: TelemetryBoard | None = None

    @classmethod
    def open(
        cls,
        uavs: Iterable[tuple[str, str]],
        *,
        timeout_s: float = 10.0,
        start_telemetry: bool = True,
        pose_period_ms: int = 10,
        status_period_ms: int = 100,
        silence_timeout_s: float = 1.0,
        toc_cache_dir: str | None = None,
        clock: Callable[[], float] = time.monotonic,
        link_factory: Callable[..., Link] = CrazyflieLink,
        link_workers: int = 0,
        observers: Iterable[tuple[str, str]] = (),
        pump_priority: int = DEFAULT_PRIORITY,
    ) -> SwarmLinks:
        """Open one link per ``(uav_id, uri)`` in parallel, each within ``timeout_s``, and start
        their telemetry. Raises :class:`LinkError` naming every UAV that failed.

        ``link_factory(uav_id, uri, open_timeout_s=, silence_timeout_s=, toc_cache_dir=,
        clock=)`` builds each link: :class:`CrazyflieLink` (the default) or a stand-in such as
        :class:`~rrtapf_flight.link.kinematic.KinematicLink` in tests. ``link_workers`` > 0:
        ``CrazyflieLink`` links in that many worker processes (the clock is then
        ``time.monotonic``, the one clock all processes share).

        ``observers``: ``(obstacle_id, uri)`` of tracked obstacles, opened the same way (in the
        same worker as the UAVs of their Crazyradio) and offered only as read-only
        :class:`ObserverLink` (``swarm.observers``), without a sender.

        ``pump_priority``: the ``SCHED_FIFO`` priority each link worker asks for the thread
        that releases its setpoints (0: normal scheduling; :mod:`rrtapf_flight.link.realtime`)."""
        tracked = list(observers)
        pairs = list(uavs) + tracked
        ids = [uav_id for uav_id, _ in pairs]
        duplicates = sorted({i for i in ids if ids.count(i) > 1})
        if duplicates:
            raise LinkError(f"duplicate UAV ids: {', '.join(duplicates)}")
        if link_workers and (link_factory is not CrazyflieLink or clock is not time.monotonic):
            raise ValueError("link workers run CrazyflieLink on time.monotonic only")
        link_options = {
            "open_timeout_s": timeout_s,
            "silence_timeout_s": silence_timeout_s,
            "toc_cache_dir": toc_cache_dir,
        }
        links = _build_links(pairs, link_factory if not link_workers else None, link_options, clock)
        pool = None
        if link_workers:
            pool = LinkWorkerPool(pairs, link_workers, pump_priority=pump_priority, **link_options)
            links = list(pool.links)

        def open_one(link: Link) -> None:
            link.open(timeout_s)
            if start_telemetry:
                try:
                    link.start_telemetry(pose_period_ms, status_period_ms)
                except BaseException:
                    link.close()
                    raise

        started_s = clock()
        _connect_all(links, pool, open_one)
        swarm = cls(links, pool, observers=len(tracked))
        swarm.connect_duration_s = clock() - started_s
        return swarm

    def board(self) -> TelemetryBoard:
        """The latest telemetry of every UAV, in mission order (one board per swarm)."""
        if self._board is None:
            self._board = self._make_board(self.links, 0)
        return self._board

    def observer_board(self) -> TelemetryBoard:
        """The latest poses of the tracked obstacles (a :class:`TrackSource`)."""
        if self._observer_board is None:
            self._observer_board = self._make_board(self._all[len(self.links) :], len(self.links))
        return self._observer_board

    def _make_board(self, links: Sequence[Link], first: int) -> TelemetryBoard:
        if self.pool is not None:
            return self.pool.board(first, first + len(links))
        board = TelemetryBoard(len(links))
        for index, link in enumerate(links):
            link.add_pose_listener(board.pose_listener(index))
            link.add_status_listener(board.status_listener(index))
        return board

    def pump_scheduling(self) -> list[tuple[list[str], Scheduling]]:
        """Per link worker with UAVs: their ids and how its setpoint pump is scheduled (none
        without workers: the loop's thread sends; a worker of tracked obstacles sends none)."""
        if self.pool is None:
            return []
        uavs = {link.uav_id for link in self.links}
        answers = []
        for ids, scheduling in self.pool.pump_scheduling():
            ours = [uav_id for uav_id in ids if uav_id in uavs]
            if ours:
                answers.append((ours, scheduling))
        return answers

    def __getitem__(self, uav_id: str) -> Link:
        for link in self.links:
            if link.uav_id == uav_id:
                return link
        raise KeyError(uav_id)

    def __iter__(self):
        return iter(self.links)

    def __len__(self) -> int:
        return len(self.links)

    def preflight(
        self,
        expected_starts_m: Mapping[str, Sequence[float]],
        zone: Box,
        params: PreflightParams | None = None,
    ) -> dict[str, list[PreflightResult]]:
        """:func:`run_preflight` on every link in parallel; results per UAV id, mission order.
        A check that raises unexpectedly becomes a failed result, never a silent gap."""

        def one(link: Link) -> list[PreflightResult]:
            return run_preflight(
                link, expected_start_m=expected_starts_m[link.uav_id], zone=zone, params=params
            )

        def observe(observer: ObserverLink) -> list[PreflightResult]:
            return run_observer_preflight(observer, params)

        outcomes = _parallel(one, self.links, "rrtapf-preflight")
        outcomes += _parallel(observe, self.observers, "rrtapf-preflight")
        names = [link.uav_id for link in self.links] + [o.obstacle_id for o in self.observers]
        results: dict[str, list[PreflightResult]] = {}
        for name, outcome in zip(names, outcomes, strict=True):
            if isinstance(outcome, BaseException):
                outcome = [
                    PreflightResult(
                        name,
                        "preflight",
                        False,
                        None,
                        f"preflight raised {type(outcome).__name__}: {outcome}",
                    )
                ]
            results[name] = outcome
        return results

    def close(self) -> None:
        """Send what the senders still hold (at most ``SENDER_DRAIN_S``), then close every
        link in parallel (see :meth:`Link.close`: nothing is landed)."""
        for sender in self.senders:
            sender.stop()
        deadline = time.monotonic() + self.SENDER_DRAIN_S
        for sender in self.senders:
            sender.join(max(0.0, deadline - time.monotonic()))
        _parallel(lambda link: link.close(), self._all, "rrtapf-close")
        if self.pool is not None:
            self.pool.close()

    def __enter__(self) -> SwarmLinks:
        return self


def _build_links(
    pairs: list[tuple[str, str]],
    link_factory: Callable[..., Link] | None,
    link_options: dict,
    clock: Callable[[], float],
) -> list[Link]:
    """Every link, unopened (``link_factory`` None: only the URIs checked, for the workers).
    Raises :class:`LinkError` naming every bad URI: nothing is opened for a typo."""
    links: list[Link] = []
    problems: list[str] = []
    for uav_id, uri in pairs:
        try:
            if link_factory is None:
                parse_uri(uri, uav_id)
            else:
                links.append(link_factory(uav_id, uri, clock=clock, **link_options))
        except LinkError as err:
            problems.append(str(err))
    if problems:
        raise LinkError("; ".join(problems))
    return links


def _connect_all(
    links: list[Link], pool: LinkWorkerPool | None, open_one: Callable[[Link], None]
) -> None:
    """Open every link in parallel; on any failure, or a signal meanwhile, close them all (and
    the workers) and raise :class:`LinkError` naming every UAV that did not connect."""

    def close_all() -> None:
        _parallel(lambda link: link.close(), links, "rrtapf-close")
        if pool is not None:
            pool.close()

    try:
        outcomes = _parallel(open_one, links, "rrtapf-open")
    except BaseException:  # a signal while connecting: leave nothing open behind
        close_all()
        raise
    failed = [
        (link, err)
        for link, err in zip(links, outcomes, strict=True)
        if isinstance(err, BaseException)
    ]
    if not failed:
        return
    close_all()
    for _, err in failed:
        if not isinstance(err, RrtapfError):
            raise err
    names = ", ".join(link.uav_id for link, _ in failed)
    details = "; ".join(str(err) for _, err in failed)
    raise LinkError(f"{len(failed)} of {len(links)} UAVs did not connect ({names}): {details}")
