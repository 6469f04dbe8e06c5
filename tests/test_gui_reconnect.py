"""Reconnecting after an unplug: to the device that was lost, or to a stranger on its port.

The emulator's cable is pulled (``unplug_after``) and plugged in again (``replug_after``); a
stranger is the same emulator answering HELLO with another firmware version after the replug.
What the window resumes after a reconnect is what the lost device was doing (STATUS flags:
streaming, flow, tracking); a stranger gets none of it.
"""

from __future__ import annotations

import pytest
from PySide6.QtCore import QTimer

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.session.bridge import LinkBridge
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.messages import SetReference, SetTracking, Start, StatusFlags
from eyes_of_gui.recording import MessageStream, RecordingReader
from eyes_of_gui.sim.device import binding as firmware

UNPLUGGED = "emulator://?seed=7&timing=fast&fps=60&scene=walker&unplug_after=1.5&replug_after=0.5"
WAIT_MS = 10_000
LOST = f"Eyes OF emulator firmware {firmware.FIRMWARE_VERSION}"
STRANGER_FIRMWARE = "eyes-of-emulator 2.0"
FLOW_AND_TRACKING = StatusFlags.FLOW_ON | StatusFlags.TRACKING_ON


@pytest.fixture
def bridge():
    bridge = LinkBridge()
    yield bridge
    bridge.shutdown()


def _reconnect(qtbot, bridge: LinkBridge):
    """Wait for the unplug and the reconnection; the reconnection's ``ConnectionInfo``."""
    with qtbot.waitSignal(bridge.lost, timeout=WAIT_MS):
        pass
    with qtbot.waitSignal(bridge.connected, timeout=WAIT_MS) as blocker:
        pass
    return blocker.args[0]


def test_the_same_device_back_is_no_different_device(qtbot, bridge):
    with qtbot.waitSignal(bridge.connected, timeout=WAIT_MS) as first:
        bridge.connect_to(UNPLUGGED)
    assert first.args[0].different_device is None
    info = _reconnect(qtbot, bridge)
    assert info.reconnected
    assert info.different_device is None


def test_a_stranger_on_the_port_is_named_with_the_device_lost(qtbot, bridge, monkeypatch,
                                                              tmp_path):
    """The reconnection says which device answered and which was lost; a recording under way
    notes it, with the stranger's handshake."""
    with qtbot.waitSignal(bridge.connected, timeout=WAIT_MS):
        bridge.connect_to(UNPLUGGED)
    bridge.recorder.start(tmp_path / "stranger.eofrec", port=UNPLUGGED)
    monkeypatch.setattr(firmware, "FIRMWARE_VERSION", STRANGER_FIRMWARE)
    info = _reconnect(qtbot, bridge)
    assert info.reconnected
    assert info.device_info.firmware_version == STRANGER_FIRMWARE
    assert info.different_device == f"Eyes OF emulator firmware {STRANGER_FIRMWARE} (was {LOST})"
    bridge.recorder.stop()
    stream = MessageStream(RecordingReader(tmp_path / "stranger.eofrec"))
    frames = [item for item in stream if isinstance(item.message, m.StereoFrame)]
    events = stream.events
    assert frames
    assert [(e.event, e.fields) for e in events if e.event == "reopened"] == [
        ("reopened", {"different_device": info.different_device})
    ]
    handshakes = [e.fields["handshake"] for e in events if e.event == "handshake"]
    assert [h["firmware_version"] for h in handshakes] == [STRANGER_FIRMWARE]


class SentCommands:
    """Every command the window sends (through its ``eyes-of-send`` thread), in order."""

    def __init__(self, window: MainWindow) -> None:
        self.commands: list = []
        self._submit = window.sender.submit
        window.sender.submit = self.submit

    def submit(self, command) -> None:
        self.commands.append(command)
        self._submit(command)

    def resumed(self, since: int) -> list:
        """The resume commands among those sent after the first ``since``."""
        return [c for c in self.commands[since:] if isinstance(c, (Start, SetReference,
                                                                   SetTracking))]


def _flags(window) -> int:
    status = window.display.status
    return status.flags if status is not None else 0


def _demo_window(qtbot, settings) -> tuple[MainWindow, SentCommands]:
    """A window that ran the demo (flow and tracking on) on an emulator that will be unplugged."""
    window = MainWindow(WindowOptions(demo=True), settings=settings)
    qtbot.addWidget(window)
    window.show()
    sent = SentCommands(window)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.open_target(StartTarget(UNPLUGGED, "test", True))
    qtbot.waitUntil(lambda: _flags(window) & FLOW_AND_TRACKING == FLOW_AND_TRACKING,
                    timeout=WAIT_MS)
    return window, sent


def _wait_for_rebooted_status(qtbot, window, lost_t_us: int) -> None:
    """Wait until the window has looked at a STATUS of the device that answered the reconnect,
    which is when it decides what to resume. The window forgets the lost device's STATUS on
    reconnecting, so any it has is the new boot's (whose clock restarted: not the last one)."""
    qtbot.waitUntil(lambda: window.display.status is not None
                    and window.display.status.t_us != lost_t_us, timeout=WAIT_MS)
    with qtbot.waitSignal(window.findChild(QTimer, "stallTimer").timeout, timeout=WAIT_MS):
        pass


def test_the_same_device_back_gets_its_flow_and_tracking_again(qtbot, settings):
    window, sent = _demo_window(qtbot, settings)
    lost_t_us = window.display.status.t_us
    _reconnect(qtbot, window.bridge)
    since = len(sent.commands)
    _wait_for_rebooted_status(qtbot, window, lost_t_us)
    qtbot.waitUntil(lambda: _flags(window) & FLOW_AND_TRACKING == FLOW_AND_TRACKING,
                    timeout=WAIT_MS)
    assert sent.resumed(since) == [SetReference(), SetTracking(True)]
    assert window.connection.state_label.text().startswith("reconnected to emulator://")


def test_a_stranger_gets_nothing_of_the_lost_devices_state(qtbot, settings, monkeypatch):
    window, sent = _demo_window(qtbot, settings)
    lost_t_us = window.display.status.t_us
    monkeypatch.setattr(firmware, "FIRMWARE_VERSION", STRANGER_FIRMWARE)
    _reconnect(qtbot, window.bridge)
    since = len(sent.commands)
    _wait_for_rebooted_status(qtbot, window, lost_t_us)
    assert sent.resumed(since) == []
    assert not _flags(window) & FLOW_AND_TRACKING
    line = (f"reconnected to a different device: Eyes OF emulator firmware {STRANGER_FIRMWARE} "
            f"(was {LOST})")
    assert window.connection.state_label.text() == line
    assert window.statusBar().currentMessage().startswith(line)
    assert "different device" in window.connection_indicator.text()
