"""The per-link sender: commands in order, the latest setpoint only, a stalled link that holds up
nobody else, and the non-blocking fast path's packet equal to cflib's own."""

from __future__ import annotations

import math
import threading
import time

import pytest
from cflib.crazyflie.commander import Commander

from rrtapf_flight.link.commands import EmergencyStop, FullState, Land, Pause, Takeoff
from rrtapf_flight.link.crazyflie_link import full_state_packet
from rrtapf_flight.link.sender import LinkSender


class Recorder:
    """A link that records what it is told, and can be made to block (as a radio without
    ACKs blocks cflib's send_packet)."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []
        self.gate = threading.Event()
        self.gate.set()
        self.inline = True

    def _record(self, *call: object) -> None:
        self.gate.wait()
        self.calls.append(call)

    def try_send_full_state_setpoint(
        self, position_m, velocity_mps, acceleration_mps2, yaw_rad
    ) -> bool:
        if not self.inline or not self.gate.is_set():
            return False
        self.calls.append(("inline", position_m))
        return True

    def send_full_state_setpoint(self, position_m, velocity_mps, acceleration_mps2, yaw_rad):
        self._record("setpoint", position_m)

    def notify_setpoint_stop(self, remain_valid_ms=0):
        self._record("notify")

    def takeoff(self, height_m, duration_s, yaw_rad=None):
        self._record("takeoff", height_m)

    def land(self, height_m, duration_s, yaw_rad=None):
        self._record("land")

    def emergency_stop(self):
        self.calls.append(("estop",))


def setpoint(x: float) -> FullState:
    return FullState((x, 0.0, 0.5), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)


def drain(sender: LinkSender) -> None:
    assert sender.close(2.0)


def test_that_commands_and_setpoints_leave_in_the_order_they_were_posted():
    link = Recorder()
    link.inline = False
    link.gate.clear()  # hold everything until all is posted
    sender = LinkSender(link, "t")
    sender.post(Takeoff(0.5, 2.0))
    sender.post_setpoint(setpoint(1.0))
    sender.post_setpoint(setpoint(2.0))  # replaces 1.0: only the latest setpoint leaves
    sender.post(Land(2.5))
    link.gate.set()
    drain(sender)
    assert link.calls == [
        ("notify",),
        ("takeoff", 0.5),
        ("setpoint", (2.0, 0.0, 0.5)),
        ("notify",),
        ("land",),
    ]
    assert sender.stats().setpoints_replaced >= 1


def test_that_an_emergency_stop_goes_before_everything_pending_and_ends_a_pause():
    link = Recorder()
    link.inline = False
    sender = LinkSender(link, "t")
    sender.post(Pause(30.0))
    sender.post(Land(2.5))
    time.sleep(0.05)
    sender.post(EmergencyStop(), urgent=True)
    deadline = time.monotonic() + 5.0
    while ("estop",) not in link.calls and time.monotonic() < deadline:
        time.sleep(0.01)
    assert link.calls[0] == ("estop",)  # not 30 s later
    drain(sender)


def test_that_an_emergency_stop_drops_the_setpoint_waiting_to_be_sent():
    link = Recorder()
    link.inline = False
    link.gate.clear()  # the link is busy with the takeoff; the setpoint waits behind it
    sender = LinkSender(link, "t")
    sender.post(Takeoff(0.5, 2.0))
    sender.post_setpoint(setpoint(1.0))
    sender.post(EmergencyStop(), urgent=True)
    link.gate.set()
    drain(sender)
    assert ("estop",) in link.calls
    after = link.calls[link.calls.index(("estop",)) :]
    assert not [c for c in after if c[0] in ("setpoint", "inline")], link.calls


def test_that_a_blocked_link_keeps_only_the_latest_setpoint_and_never_blocks_the_poster():
    link = Recorder()
    sender = LinkSender(link, "t")
    link.gate.clear()  # the radio stops acknowledging
    sender.post(Takeoff(0.5, 2.0))  # the sender thread blocks in it
    deadline = time.monotonic() + 5.0
    while sender.blocked_for_s() == 0.0 and time.monotonic() < deadline:
        time.sleep(0.001)
    posted = 0
    for k in range(50):  # a second of 50 Hz posts: none may wait
        sender.post_setpoint(setpoint(float(k)))
        posted += 1
    assert posted == 50 and sender.blocked_for_s() > 0.0
    link.gate.set()
    drain(sender)
    sent = [c for c in link.calls if c[0] == "setpoint"]
    assert sent == [("setpoint", (49.0, 0.0, 0.5))]  # the freshest, no backlog


def test_that_an_idle_link_takes_a_setpoint_at_once_on_the_posters_thread():
    link = Recorder()
    sender = LinkSender(link, "t")
    sender.post_setpoint(setpoint(3.0))
    assert link.calls == [("inline", (3.0, 0.0, 0.5))]  # before post_setpoint returned
    assert sender.stats().setpoints_inline == 1
    drain(sender)


class Capture:
    """What cflib's Commander hands to ``send_packet``."""

    def __init__(self) -> None:
        self.packets = []

    def send_packet(self, pk) -> None:
        self.packets.append(pk)


@pytest.mark.parametrize("yaw_rad", [0.0, 0.7, -2.5])
def test_that_the_fast_path_packet_is_cflibs_full_state_packet_byte_for_byte(yaw_rad):
    position, velocity, accel = (1.234, -0.5, 0.75), (0.3, -0.25, 0.0), (1.0, 0.0, -0.5)
    capture = Capture()
    half = yaw_rad / 2
    Commander(capture).send_full_state_setpoint(
        position, velocity, accel, (0.0, 0.0, math.sin(half), math.cos(half)), 0.0, 0.0, 0.0
    )
    ours = full_state_packet(position, velocity, accel, yaw_rad)
    theirs = capture.packets[0]
    assert (ours.header, bytes(ours.data)) == (theirs.header, bytes(theirs.data))
