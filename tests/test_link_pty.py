"""The Link over a real pseudo-terminal pair, with a small device written here.

The link opens the pty's slave by path, exactly like /dev/ttyACM0; the device thread owns the
master side, answers commands as docs/protocol.md says (HELLO_REPLY then ACK, duplicates of a
retransmitted seq answered without acting again) and can drop frames, stream or hang up.
"""

from __future__ import annotations

import logging
import os
import select
import sys
import threading
import tty

import pytest

from eyes_of_gui.protocol import framing, gathering
from eyes_of_gui.protocol import link as link_module
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.link import Link, RetryPolicy
from eyes_of_gui.protocol.ports import PortInfo
from message_factories import stereo_frame

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="needs os.openpty")

WAIT_S = 5.0
HELLO_REPLY = m.HelloReply(1, 0, "0.9.1", 18, 18, 6, 2, 0x7F, 1024, "pty device")


class PtyDevice:
    """The device side of a pty pair, run by a thread named eyes-of-test-device."""

    def __init__(self) -> None:
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.path = os.ttyname(self._slave)
        self.decoder = framing.StreamDecoder()
        self.commands: list[tuple[int, int, m.Message]] = []
        self.executed: list[m.Message] = []
        self.drop_next: set[int] = set()
        """Command type ids whose next transmission is ignored (a lost frame)."""
        self.streaming = threading.Event()
        self._stop = threading.Event()
        self._seq = 0
        self._last: tuple[int, list[m.Message]] | None = None
        self._write_lock = threading.Lock()
        self._changed = threading.Condition()
        self._thread = threading.Thread(target=self._run, name="eyes-of-test-device")
        self._thread.start()

    def release_slave(self) -> None:
        """Close our slave fd once the link has the port open (it keeps its own)."""
        if self._slave >= 0:
            os.close(self._slave)
            self._slave = -1

    def write(self, message: m.Message) -> None:
        with self._write_lock:
            os.write(self.master, framing.encode(message, self._seq))
            self._seq = (self._seq + 1) & 0xFFFF

    def wait_commands(self, count: int) -> list[tuple[int, int, m.Message]]:
        with self._changed:
            assert self._changed.wait_for(lambda: len(self.commands) >= count, WAIT_S)
            return list(self.commands)

    def hang_up(self) -> None:
        """Stop the device and close the master: the slave side sees the line drop."""
        self._stop.set()
        self._thread.join(WAIT_S)
        os.close(self.master)
        self.release_slave()

    def _run(self) -> None:
        frame_id = 0
        while not self._stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.01)
            if ready:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    # EIO while no slave fd is open: the host closed the port; wait for it.
                    self._stop.wait(0.01)
                    continue
                for decoded in self.decoder.feed(data):
                    self._handle(decoded)
            if self.streaming.is_set():
                frame_id += 1
                self.write(m.Attitude(frame_id * 10_000, 1.0, 0.0, 0.0, 0.0, 0, 0, frame_id,
                                      (0, 0, 0), (0, 0, 16384)))

    def _handle(self, decoded: framing.Decoded) -> None:
        command = decoded.message
        with self._changed:
            self.commands.append((decoded.seq, decoded.flags, command))
            self._changed.notify_all()
        if command.TYPE_ID in self.drop_next:
            self.drop_next.discard(command.TYPE_ID)
            return
        retransmit = decoded.flags & framing.FLAG_RETRANSMIT
        if retransmit and self._last is not None and self._last[0] == decoded.seq:
            answers = self._last[1]
        else:
            self.executed.append(command)
            answers = [m.Ack(decoded.seq, command.TYPE_ID)]
            if isinstance(command, m.Hello):
                answers.insert(0, HELLO_REPLY)
            elif isinstance(command, m.Start):
                self.streaming.set()
        self._last = (decoded.seq, answers)
        for answer in answers:
            self.write(answer)


@pytest.fixture
def device():
    dev = PtyDevice()
    yield dev
    if not dev._stop.is_set():
        dev.hang_up()


class Inbox:
    def __init__(self) -> None:
        self.messages: list[m.Message] = []
        self.lost: list[str] = []
        self.changed = threading.Condition()

    def on_message(self, message: m.Message) -> None:
        with self.changed:
            self.messages.append(message)
            self.changed.notify_all()

    def on_lost(self, reason: str) -> None:
        with self.changed:
            self.lost.append(reason)
            self.changed.notify_all()

    def wait(self, predicate) -> None:
        with self.changed:
            assert self.changed.wait_for(predicate, WAIT_S)


def _open(device: PtyDevice, inbox: Inbox, **kwargs) -> Link:
    link = Link(device.path, on_message=inbox.on_message, on_lost=inbox.on_lost,
                baudrate=115_200, **kwargs)
    link.open()
    device.release_slave()
    return link


def test_handshake_and_commands_over_a_pty(device):
    inbox = Inbox()
    link = _open(device, inbox, retry=RetryPolicy(ack_timeout_s=2.0, max_attempts=2))
    try:
        assert link.device_info == HELLO_REPLY
        result = link.request(m.Move(m.Direction.E, 150))
        assert (result.outcome, result.attempts) == ("ack", 1)
        hello_seq, _, hello = device.commands[0]
        assert hello == m.Hello(1, 0, "eyes-of-gui")
        assert device.commands[1][0] == (hello_seq + 1) & 0xFFFF
    finally:
        link.close()


def test_lost_command_is_retransmitted_with_the_same_seq(device):
    inbox = Inbox()
    link = _open(device, inbox, handshake=False,
                 retry=RetryPolicy(ack_timeout_s=0.25, max_attempts=3))
    try:
        device.drop_next.add(m.MessageType.CALIBRATE)
        result = link.request(m.Calibrate())
        assert (result.outcome, result.attempts) == ("ack", 2)
        (first_seq, first_flags, _), (again_seq, again_flags, _) = device.wait_commands(2)
        assert first_seq == again_seq
        assert (first_flags, again_flags) == (0, framing.FLAG_RETRANSMIT)
        assert device.executed == [m.Calibrate()]
        assert link.stats.retransmits == 1
    finally:
        link.close()


def test_frames_stream_and_hang_up_is_reported_as_link_loss(device, caplog):
    inbox = Inbox()
    link = _open(device, inbox, handshake=False)
    try:
        assert link.request(m.Start()).ok
        inbox.wait(lambda: sum(isinstance(x, m.Attitude) for x in inbox.messages) >= 20)
        with caplog.at_level(logging.WARNING):
            device.hang_up()
            inbox.wait(lambda: inbox.lost)
        assert len(inbox.lost) == 1
        assert "device unplugged or closed" in inbox.lost[0]
        assert device.path in inbox.lost[0]
        assert not link.is_open
        assert link.send(m.Ping()).result(timeout=WAIT_S).outcome == "closed"
        assert not [r for r in caplog.records if r.exc_info]
        attitudes = [x for x in inbox.messages if isinstance(x, m.Attitude)]
        assert [a.yaw_cdeg for a in attitudes] == list(range(1, len(attitudes) + 1))
    finally:
        link.close()
    assert link.stats.decoder.crc_errors == 0


def test_reopen_finds_the_same_usb_device_at_its_new_path(device, monkeypatch):
    inbox = Inbox()
    link = _open(device, inbox)
    usb = PortInfo(device.path, "STM32 STLink", 0x0483, 0x374B, "066DFF", True)
    link._port_info = usb
    device.hang_up()
    inbox.wait(lambda: inbox.lost)
    replugged = PtyDevice()
    try:
        moved = PortInfo(replugged.path, "STM32 STLink", 0x0483, 0x374B, "066DFF", True)
        monkeypatch.setattr(link_module, "find_same_device", lambda known: moved)
        monkeypatch.setattr(link_module, "find_port", lambda path: moved)
        assert link.reopen() == HELLO_REPLY
        replugged.release_slave()
        assert link.port_info == moved
        assert link.request(m.Ping()).ok
    finally:
        link.close()
        replugged.hang_up()


def test_reopen_while_unplugged_is_a_one_line_error(device, monkeypatch):
    inbox = Inbox()
    link = _open(device, inbox, handshake=False)
    link._port_info = PortInfo(device.path, "STM32 STLink", 0x0483, 0x374B, "066DFF", True)
    device.hang_up()
    inbox.wait(lambda: inbox.lost)
    monkeypatch.setattr(link_module, "find_same_device", lambda known: None)
    with pytest.raises(OSError, match="not plugged in"):
        link.reopen()
    link.close()


def test_a_message_written_whole_is_not_held_back_for_gathering(device, monkeypatch):
    """A USB packet brings a whole message at once: after a quiet line the reader hands it on
    without waiting for more (gathering only delays what arrives after a read)."""
    monkeypatch.setattr(gathering, "GATHER_S", 3 * WAIT_S)
    inbox = Inbox()
    link = _open(device, inbox, handshake=False)
    try:
        device.write(m.Status(1, 1, 1, 0, 1, 0, 0, 211_300))
        inbox.wait(lambda: len(inbox.messages) == 1)
    finally:
        link.close()


QUIET_STATUS = m.Status(1, 1, 1, 0, 1, 0, 0, 211_300)


@pytest.fixture
def quiet(device, monkeypatch):
    """A link whose reader has just read a STATUS and gathers for ``QUIET_GATHER_S``, set far
    longer than any wait of these tests (and than the whole retry budget)."""
    monkeypatch.setattr(gathering, "GATHER_S", 0.0)
    monkeypatch.setattr(gathering, "QUIET_GATHER_S", 10 * WAIT_S)
    inbox = Inbox()
    link = _open(device, inbox, handshake=False)
    device.write(QUIET_STATUS)
    inbox.wait(lambda: len(inbox.messages) == 1)
    yield link, inbox
    link.close()


def test_routine_telemetry_is_gathered_for_the_quiet_wait(quiet, device):
    """After a read that brought only STATUS/ATTITUDE the reader waits ``QUIET_GATHER_S``:
    a second STATUS written right after the first is not read within the short wait."""
    _, inbox = quiet
    device.write(QUIET_STATUS)
    with inbox.changed:
        assert not inbox.changed.wait_for(lambda: len(inbox.messages) == 2, 0.5)


def test_a_command_cuts_the_quiet_wait_short(quiet, device):
    """A command sent while the reader gathers telemetry gets its ACK at once (first attempt);
    closing cuts the wait short too."""
    link, inbox = quiet
    result = link.request(m.Ping())
    assert (result.outcome, result.attempts) == ("ack", 1)
    device.write(QUIET_STATUS)
    inbox.wait(lambda: len(inbox.messages) == 2)
    reader = link._thread
    link.close()
    assert reader is not None and not reader.is_alive()


def test_what_follows_a_frame_is_not_held_back(device, monkeypatch):
    """A frame's FLOW report follows it: after a frame the reader waits only ``GATHER_S``."""
    monkeypatch.setattr(gathering, "QUIET_GATHER_S", 10 * WAIT_S)
    inbox = Inbox()
    link = _open(device, inbox, handshake=False)
    try:
        device.write(stereo_frame(7))
        inbox.wait(lambda: len(inbox.messages) == 1)
        flow = m.FlowReport(7, 7000, 1, 2, 3, 4, 5, 6, 7, 15, 8, 9, 10, 11)
        device.write(flow)
        inbox.wait(lambda: len(inbox.messages) == 2)
        assert inbox.messages[1] == flow
    finally:
        link.close()
