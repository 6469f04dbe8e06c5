"""Recording from the GUI: File > Record and --record against the emulator, indicator, errors."""

from __future__ import annotations

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.record_replay import recording_control
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol.messages import Hello, HelloReply, StereoFrame
from eyes_of_gui.recording import MessageStream, RecordingReader
from small_disk import SmallDisk

FAST = "emulator://?seed=4&timing=fast&fps=60&scene=walker"


def _window(qtbot, settings, **options) -> MainWindow:
    window = MainWindow(WindowOptions(demo=False, **options), settings=settings)
    qtbot.addWidget(window)
    window.show()
    return window


def _connect(qtbot, window: MainWindow) -> None:
    with qtbot.waitSignal(window.bridge.connected, timeout=10_000):
        window.open_target(StartTarget(FAST, "test", True))


def _frames_shown(qtbot, window: MainWindow, count: int) -> None:
    shown = window.display.metrics.frames_shown
    qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= shown + count, timeout=10_000)


def _decoded(path):
    return [m.message for m in MessageStream(RecordingReader(path))]


def test_file_record_writes_a_recording_of_the_live_link(qtbot, settings, tmp_path, monkeypatch):
    window = _window(qtbot, settings)
    _connect(qtbot, window)
    target = tmp_path / "chosen"
    asked = {}

    def save_name(_parent, _title, default, _filter):
        asked["default"] = default
        return str(target), ""

    monkeypatch.setattr(recording_control.QFileDialog, "getSaveFileName", save_name)
    with qtbot.waitSignal(window.recording.started, timeout=2000):
        window.menu_actions["recordAction"].trigger()
    assert asked["default"].endswith(".eofrec") and "eyes-of-" in asked["default"]
    assert window.recording.path == target.with_suffix(".eofrec")
    assert not window.menu_actions["recordAction"].isEnabled()
    assert window.menu_actions["stopRecordingAction"].isEnabled()
    # The first frame shown after the start may have been read before the tap began recording.
    _frames_shown(qtbot, window, 6)
    qtbot.waitUntil(lambda: window.recording.indicator.text().startswith("● REC"), timeout=2000)
    assert window.recording.indicator.isVisible()
    assert "kB" in window.recording.indicator.text() or "MB" in window.recording.indicator.text()
    with qtbot.waitSignal(window.recording.stopped, timeout=2000) as blocker:
        window.menu_actions["stopRecordingAction"].trigger()
    summary = blocker.args[0]
    assert summary.error is None and summary.records > 0
    assert "Recorded" in window.statusBar().currentMessage()
    qtbot.waitUntil(lambda: not window.recording.indicator.isVisible(), timeout=2000)
    header = RecordingReader(summary.path).header
    assert header.port == FAST
    assert header.handshake is not None and header.handshake["sensor_width"] == 18
    frames = [m for m in _decoded(summary.path) if isinstance(m, StereoFrame)]
    assert len(frames) >= 5
    assert settings.value(recording_control.FOLDER_KEY) == str(tmp_path)


def test_record_at_connect_holds_the_handshake(qtbot, settings, tmp_path):
    path = tmp_path / "from-start.eofrec"
    window = _window(qtbot, settings, record=path, start=StartTarget(FAST, "test", True))
    qtbot.waitUntil(lambda: window.bridge.is_connected, timeout=10_000)
    assert window.recording.is_recording
    _frames_shown(qtbot, window, 3)
    summary = window.recording.stop()
    assert summary is not None
    messages = _decoded(path)
    kinds = [type(m) for m in messages]
    assert Hello in kinds and HelloReply in kinds
    assert kinds.index(Hello) < kinds.index(HelloReply)
    assert any(isinstance(m, StereoFrame) for m in messages)
    assert RecordingReader(path).header.handshake is None


def test_connecting_elsewhere_ends_the_recording(qtbot, settings, tmp_path):
    window = _window(qtbot, settings)
    _connect(qtbot, window)
    assert window.recording.start(tmp_path / "a.eofrec")
    with (qtbot.waitSignal(window.recording.stopped, timeout=2000),
          qtbot.waitSignal(window.bridge.connected, timeout=10_000)):
        window.connect_to(FAST, 921600)
    assert not window.recording.is_recording


def test_a_failing_disk_is_said_plainly(qtbot, settings, tmp_path, monkeypatch):
    window = _window(qtbot, settings)
    _connect(qtbot, window)
    SmallDisk(capacity=20_000).install(monkeypatch)
    assert window.recording.start(tmp_path / "full.eofrec")
    qtbot.waitUntil(lambda: "No space left" in window.recording.indicator.text(), timeout=5000)
    assert window.recording.message_box is not None
    assert "No space left" in window.recording.message_box.text()
    assert window.menu_actions["recordAction"].isEnabled()
    assert window.bridge.is_connected
    _frames_shown(qtbot, window, 2)


def test_an_existing_file_is_not_replaced_and_disconnected_cannot_record(
    qtbot, settings, tmp_path
):
    window = _window(qtbot, settings)
    window.recording.ask_start()
    assert "Connect" in window.recording.message_box.text()
    _connect(qtbot, window)
    existing = tmp_path / "kept.eofrec"
    existing.write_bytes(b"precious")
    assert not window.recording.start(existing)
    assert "already exists" in window.recording.message_box.text()
    assert existing.read_bytes() == b"precious"


def test_a_recording_carries_on_across_an_unplug(qtbot, settings, tmp_path):
    url = "emulator://?seed=5&timing=fast&fps=60&scene=walker&unplug_after=1.0&replug_after=0.3"
    path = tmp_path / "unplug.eofrec"
    window = _window(qtbot, settings, record=path, start=StartTarget(url, "test", True))
    with qtbot.waitSignal(window.bridge.lost, timeout=10_000):
        pass
    with qtbot.waitSignal(window.bridge.connected, timeout=10_000) as blocker:
        pass
    assert blocker.args[0].reconnected
    assert window.recording.is_recording
    _frames_shown(qtbot, window, 3)
    window.recording.stop()
    stream = MessageStream(RecordingReader(path))
    times = [m.t_ns for m in stream if isinstance(m.message, StereoFrame)]
    events = {e.event: e.t_ns for e in stream.events}
    assert "lost" in events and "reopened" in events
    assert any(t < events["lost"] for t in times) and any(t > events["reopened"] for t in times)
