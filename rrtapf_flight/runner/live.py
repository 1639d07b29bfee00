"""The live view: the flight log's channels served over foxglove-sdk's WebSocket server.

``rrtapf fly ... --live [HOST:]PORT`` starts the server on the flight log's foxglove-sdk context
(:attr:`FlightLogWriter.context`), so a viewer sees exactly the log's channels, the 3-D scene
included, as they are written (after the log's reorder window, about 0.1 s). The server is
foxglove-sdk's own (Rust, its own threads): logging a message only queues it for each client,
and a client that reads too slowly loses its oldest messages, so the 50 Hz loop never waits on a
viewer. It binds to loopback unless a host is given. A viewer that subscribes late gets the
once-only messages (static scene, UAV bodies, paths) again. At the end the log is closed first
(its last records, the outcome among them, leave the reorder window) and a subscribed viewer gets
``SEND_GRACE_S`` to receive them before the server stops.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from rrtapf_flight.errors import RrtapfError

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
SEND_GRACE_S = 0.3
"""How long a subscribed viewer gets, after the log's last records, before the server stops."""


def parse_address(text: str) -> tuple[str, int]:
    """``PORT``, ``HOST:PORT`` or ``HOST`` (port 8765); ValueError with a reason otherwise."""
    host, sep, port_text = text.rpartition(":")
    if not sep:
        host, port_text = (DEFAULT_HOST, text) if text.isdigit() else (text, str(DEFAULT_PORT))
    if not host:
        host = DEFAULT_HOST
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"port {port_text!r} is not a number") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"port {port} is not in 0..65535")
    return host, port


class LiveView:
    """foxglove-sdk's WebSocket server on ``log``'s channels; :meth:`close` stops it."""

    def __init__(self, log: Any, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> None:
        import foxglove
        from foxglove.websocket import ServerListener

        from rrtapf_flight.flightlog import scene

        latched = {scene.STATIC, scene.UAVS, scene.PATHS}
        subscriptions: set[tuple[int, int]] = set()
        lock = threading.Lock()
        self._subscriptions, self._lock = subscriptions, lock

        class _Listener(ServerListener):  # the other callbacks: its no-op defaults
            def on_subscribe(self, client: Any, channel: Any) -> None:
                with lock:
                    subscriptions.add((client.id, channel.id))
                if channel.topic in latched:
                    log.resend_latched(channel.topic)

            def on_unsubscribe(self, client: Any, channel: Any) -> None:
                with lock:
                    subscriptions.discard((client.id, channel.id))

        try:
            self._server = foxglove.start_server(
                name="rrtapf-flight",
                host=host,
                port=port,
                context=log.context,
                server_listener=_Listener(),
            )
        except Exception as exc:  # noqa: BLE001 - foxglove-sdk raises its own error types
            raise RrtapfError(f"live view: cannot serve on {host}:{port}: {exc}") from exc
        self.host = host
        self.port = int(self._server.port)

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host  # an IPv6 address
        return f"ws://{host}:{self.port}"

    def close(self, finish_log: Callable[[], None] | None = None) -> None:
        """Stop serving; ``finish_log`` first (it closes the log, which hands its last records
        to the server), then a subscribed viewer gets ``SEND_GRACE_S`` to receive them."""
        try:
            if finish_log is not None:
                finish_log()
                with self._lock:
                    watched = bool(self._subscriptions)
                if watched:
                    time.sleep(SEND_GRACE_S)
        finally:
            self._server.stop()
