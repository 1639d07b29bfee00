"""``simradio://HOST:PORT``: a simulated drone reached the way a Crazyradio reaches a real one.

cflib's UDP driver sends and forgets; a Crazyradio does not. Every packet it sends waits for the
drone's acknowledgement and is sent again until it comes (cflib ``radiodriver.py``: the radio
thread resends the same packet, and after 100 unacknowledged attempts reports "Too many packets
lost", which closes the link), and ``send_packet`` puts into an out-queue of one packet, waiting
up to 2 s while it is full. So on a radio a drone that stops acknowledging blocks the sending
thread. This driver gives a simulated drone exactly that uplink, so the runner can be tested
against sends that block:

- uplink: one frame in flight, ``[FRAME, seq, CRTP header, payload...]``; the simulator answers
  ``[FRAME, seq]`` (an ACK) and ignores a repeated ``seq`` (it was already handled: the radio's
  "safelink" toggle bit); no ACK within ``ack_timeout_ms`` means the same frame again, and
  ``retries`` unacknowledged attempts in a row are a link error;
- downlink: plain CRTP datagrams, as on ``udp://`` (the radio's ACK payloads and its polling
  are not modelled, nor the bandwidth one dongle shares among its drones);
- URI options: ``ack_timeout_ms`` (default 10: 100 attempts give up after 1 s; a Crazyradio's
  attempt takes about 2-3 ms with cflib's ARC of 3) and ``retries`` (default 100, cflib's).

``FRAME`` has the two reserved header bits clear, which cflib never sends, so the simulator
tells these frames from plain UDP datagrams on the same port.
"""

from __future__ import annotations

import queue
import socket
import threading
from urllib.parse import urlsplit

from cflib.crtp.crtpstack import CRTPPacket
from cflib.crtp.exceptions import WrongUriType
from cflib.crtp.udpdriver import UdpDriver

from rrtapf_flight.mission.uris import (
    SIMRADIO_ACK_TIMEOUT_MS,
    SIMRADIO_RETRIES,
    simradio_options,
)

FRAME = 0xA3
"""First byte of an uplink frame and of its ACK (port 10, channel 3, reserved bits clear)."""
SEND_QUEUE_TIMEOUT_S = 2.0
"""cflib's RadioDriver.send_packet waits this long for room in its one-packet queue."""


class SimRadioDriver(UdpDriver):
    """A cflib link driver (``simradio://``) with the Crazyradio's acknowledged uplink."""

    def __init__(self) -> None:
        super().__init__()
        self.needs_resending = False  # the driver resends until acknowledged, like safelink
        self.out_queue: queue.Queue[CRTPPacket] = queue.Queue(1)
        self._ack = threading.Condition()
        self._acked: int | None = None
        self._stop = threading.Event()
        self._sender: threading.Thread | None = None
        self._receiver: threading.Thread | None = None
        self._ack_timeout_s = SIMRADIO_ACK_TIMEOUT_MS / 1000.0
        self._retries = SIMRADIO_RETRIES
        self.failed_attempts = 0
        """Unacknowledged attempts so far (all of them, for statistics)."""

    def connect(self, uri, radio_link_statistics_callback, link_error_callback) -> None:
        if not uri.startswith("simradio://"):
            raise WrongUriType("Not a simradio URI")
        if self.socket is not None:
            raise Exception("Link already open!")
        self._ack_timeout_s, self._retries = simradio_options(uri)
        parts = urlsplit(uri)
        self.uri = uri
        self.link_error_callback = link_error_callback
        self.in_queue = queue.Queue()
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.addr = (parts.hostname, parts.port)
        self.socket.connect(self.addr)
        self._stop.clear()
        self._start_threads()

    def _start_threads(self) -> None:
        self._receiver = threading.Thread(target=self._receive, name="SimRadioReceive", daemon=True)
        self._sender = threading.Thread(target=self._send, name="SimRadioSend", daemon=True)
        self._receiver.start()
        self._sender.start()

    def send_packet(self, pk: CRTPPacket) -> bool:
        """Queue ``pk``; blocks while the one-packet queue is full (at most 2 s), as cflib's
        radio driver does, then reports a link error."""
        try:
            self.out_queue.put(pk, True, SEND_QUEUE_TIMEOUT_S)
            return True
        except queue.Full:
            self._error("SimRadioDriver: Could not send packet to copter")
            return False

    def _error(self, message: str) -> None:
        callback = self.link_error_callback
        if callback is not None:
            callback(message)

    def _send(self) -> None:
        seq = 0
        failures = 0
        while not self._stop.is_set():
            try:
                pk = self.out_queue.get(True, 0.1)
            except queue.Empty:
                continue
            seq ^= 1
            frame = bytes((FRAME, seq, pk.header)) + bytes(pk.data)
            while not self._stop.is_set():
                try:
                    self.socket.send(frame)
                except OSError as exc:
                    self._error(f"SimRadioDriver: could not send: {exc}")
                    return
                if self._wait_ack(seq):
                    failures = 0
                    break
                failures += 1
                self.failed_attempts += 1
                if failures >= self._retries:
                    self._error("Too many packets lost")
                    return

    def _wait_ack(self, seq: int) -> bool:
        with self._ack:
            return (
                self._ack.wait_for(
                    lambda: self._acked == seq or self._stop.is_set(), self._ack_timeout_s
                )
                and self._acked == seq
            )

    def _receive(self) -> None:
        sock = self.socket
        sock.settimeout(0.2)
        while not self._stop.is_set():
            try:
                data = sock.recv(1024)
            except TimeoutError:
                continue
            except OSError as exc:
                if not self._stop.is_set():
                    self._error(f"SimRadioDriver: Error communicating with the Crazyflie: {exc}")
                return
            if len(data) >= 2 and data[0] == FRAME:
                with self._ack:
                    self._acked = data[1]
                    self._ack.notify_all()
            elif data:
                self.in_queue.put(CRTPPacket(header=data[0], data=data[1:]))

    def _join(self) -> None:
        self._stop.set()
        with self._ack:
            self._ack.notify_all()
        for thread in (self._sender, self._receiver):
            if thread is not None and thread is not threading.current_thread():
                thread.join(1.0)
        self._sender = self._receiver = None

    def pause(self) -> None:
        self._join()

    def restart(self) -> None:
        if self._sender is None and self.socket is not None:
            self._stop.clear()
            self._start_threads()

    def close(self) -> None:
        self._join()
        try:
            if self.socket is not None:
                self.socket.close()
        except OSError:
            pass
        self.socket = None
        self.link_error_callback = None
        while not self.out_queue.empty():
            self.out_queue.get()

    def get_name(self) -> str:
        return "simradio"

    def scan_interface(self, address=None) -> list:
        return []
