"""Replay mode of the window: recorded frames, step/seek/speed, bad files, export, analysis."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from PySide6.QtWidgets import QFileDialog, QInputDialog, QMessageBox

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.telemetry import TelemetryStore
from eyes_of_gui.app.record_replay import export_control
from eyes_of_gui.app.session.bridge import LinkState
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol.messages import FlowReport, Start, StereoFrame
from eyes_of_gui.recording.export_csv import export_csv, read_csv_table
from eyes_of_gui.recording.export_npz import load_npz
from eyes_of_gui.recording.urlhandler.protocol_replay import replay_url
from folder_snapshot import snapshot
from recorded_session import record_session

EMULATOR = "emulator://?seed=5&timing=fast&fps=60&scene=walker"
REPORTS = 40


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A recorded emulator session with flow reports, and its decoded frames."""
    path = tmp_path_factory.mktemp("replay") / "session.eofrec"
    frames: list[StereoFrame] = []
    done = threading.Event()
    reports = [0]

    def collect(message):
        if isinstance(message, StereoFrame):
            frames.append(message)
        elif isinstance(message, FlowReport):
            reports[0] += 1
            if reports[0] >= REPORTS:
                done.set()

    record_session(path, EMULATOR, collect, done)
    return path, frames


@pytest.fixture(scope="module")
def recording(recorded):
    return recorded[0]


@pytest.fixture(scope="module")
def frames(recorded):
    return recorded[1]


@pytest.fixture
def window(qtbot, settings) -> MainWindow:
    """A window with nothing open."""
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    return window


def _replay(qtbot, settings, path, *, indexed: bool = True) -> MainWindow:
    window = MainWindow(WindowOptions(demo=False, replay=path), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.REPLAYING, timeout=5000)
    if indexed:
        qtbot.waitUntil(lambda: window.replay.index is not None, timeout=10_000)
    return window


def _pixels_match_a_frame(window: MainWindow, frames: list[StereoFrame]) -> StereoFrame | None:
    shown = window.left_view.pixels
    if shown is None:
        return None
    frame_id = window.display.metrics.last_frame_id
    for frame in frames:
        if frame.frame_id == frame_id and np.array_equal(frame.left.pixels, shown):
            assert np.array_equal(frame.right.pixels, window.right_view.pixels)
            return frame
    return None


def test_replay_shows_the_recorded_frames_with_commands_off(qtbot, settings, recording, frames):
    window = _replay(qtbot, settings, recording)
    qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= 3, timeout=10_000)
    assert _pixels_match_a_frame(window, frames) is not None
    assert f"replay: {recording.name}" in window.windowTitle()
    assert window.replay.bar.isVisible()
    c = window.controls
    for button in (c.start_button, c.stop_button, c.reference_button, c.calibrate_button,
                   c.tracking_button, *c.direction_buttons.values()):
        assert not button.isEnabled()
    assert not any(axis.send.isEnabled() for axis in window.pid.axes.values())
    assert not window.menu_actions["recordAction"].isEnabled()
    with qtbot.waitSignal(window.bridge.command_finished, timeout=2000) as blocker:
        window.send_command(Start())
    assert blocker.args[0].outcome == "closed"
    assert window.replay.bar.slider.isEnabled()
    assert window.replay.note == ""


def _shows(qtbot, window: MainWindow, frame_id: int) -> None:
    """Wait until ``frame_id`` is on screen (a frame read just before it may come first)."""
    qtbot.waitUntil(lambda: window.display.metrics.last_frame_id == frame_id, timeout=5000)


def _paused_on_the_first_frame(qtbot, settings, path) -> tuple[MainWindow, list[int]]:
    """The window replaying ``path``, paused and showing its first frame; the frame ids."""
    window = _replay(qtbot, settings, path)
    window.replay.play(False)
    ids = window.replay.index.frame_ids().tolist()
    window.replay.seek(0.0)
    _shows(qtbot, window, ids[0])
    return window, ids


def test_step_moves_exactly_one_frame_and_back(qtbot, settings, recording):
    window, ids = _paused_on_the_first_frame(qtbot, settings, recording)
    replay = window.replay
    assert replay.frame_number == 1
    for n, expected in enumerate(ids[1:4], start=2):
        window.replay.bar.step_button.click()
        assert replay.source.is_paused
        assert replay.frame_number == n
        _shows(qtbot, window, expected)
    window.replay.bar.step_back_button.click()
    assert replay.frame_number == 3
    _shows(qtbot, window, ids[2])
    replay.tick()
    assert f"frame 3/{len(ids)}" in replay.bar.position_label.text()
    assert not replay.bar.play_button.isChecked()


def test_seek_goes_to_the_frame_at_that_time(qtbot, settings, recording, frames):
    window = _replay(qtbot, settings, recording)
    replay = window.replay
    replay.play(False)
    times = replay.index.frame_times_s()
    ids = replay.index.frame_ids()
    source = replay.source
    middle = len(times) // 2
    t_s = (times[middle] + times[middle + 1]) / 2 - source.start_s
    replay.bar.slider.setValue(round(t_s * 1000))
    assert math.isclose(source.position_s, times[middle], abs_tol=1e-6)
    assert replay.frame_number == middle + 1
    _shows(qtbot, window, int(ids[middle]))
    shown = _pixels_match_a_frame(window, frames)
    assert shown is not None and shown.frame_id == ids[middle]
    replay.tick()
    assert replay.bar.slider.value() == round((times[middle] - source.start_s) * 1000)


def test_the_first_frame_shown_after_a_seek_is_the_one_sought(qtbot, settings, recording,
                                                             monkeypatch):
    """A frame read before the seek but not yet shown must not flash up before the target."""
    gate = threading.Event()
    gate.set()
    real_put = TelemetryStore.put

    def gated_put(store, message):
        gate.wait(10)
        real_put(store, message)

    monkeypatch.setattr(TelemetryStore, "put", gated_put)
    window, ids = _paused_on_the_first_frame(qtbot, settings, recording)
    replay, store = window.replay, window.bridge.store
    times = replay.index.frame_times_s()
    window.display.stop()
    frames_before = store.total_frames
    replay.step(+1)
    qtbot.waitUntil(lambda: store.total_frames > frames_before, timeout=5000)
    target = len(ids) // 2
    shown: list[int] = []
    window.display.frame_shown.connect(shown.append)
    gate.clear()
    try:
        replay.seek(times[target] - replay.source.start_s)
        window.display.tick(force=True)
    finally:
        gate.set()
    window.display.start()
    _shows(qtbot, window, ids[target])
    assert shown[0] == ids[target], f"frame {shown[0]} was shown before the one sought"


def test_the_first_frame_shown_after_a_step_back_is_the_one_before(qtbot, settings, recording,
                                                                   monkeypatch):
    """A frame read just before a step back must not flash up before the frame stepped to."""
    permits, finished = threading.Semaphore(0), threading.Semaphore(0)
    holding = threading.Event()
    real_put = TelemetryStore.put

    def one_at_a_time(store, message):
        if holding.is_set():
            permits.acquire(timeout=10)
            real_put(store, message)
            finished.release()
        else:
            real_put(store, message)

    monkeypatch.setattr(TelemetryStore, "put", one_at_a_time)
    window, ids = _paused_on_the_first_frame(qtbot, settings, recording)
    replay = window.replay
    for n in range(1, 4):
        replay.step(+1)
        _shows(qtbot, window, ids[n])
    window.display.stop()
    shown: list[int] = []
    window.display.frame_shown.connect(shown.append)
    holding.set()
    try:
        replay.step(+1)  # frame 5 and what precedes it are read, and wait in put...
        replay.step(-1)  # ...then the step back asks for frame 4 again
        for _ in range(200):
            permits.release()
            assert finished.acquire(timeout=5), "the reader stopped delivering"
            window.display.tick(force=True)
            if shown:
                break
    finally:
        holding.clear()
        permits.release(1000)
    window.display.start()
    assert shown[0] == ids[3], f"frame {shown[0]} was shown before the one stepped back to"


def test_speed_max_plays_to_the_end_and_play_starts_again(qtbot, settings, recording):
    window, _ = _paused_on_the_first_frame(qtbot, settings, recording)
    replay = window.replay
    replay.set_speed(0.25)
    assert replay.source.speed == 0.25
    replay.set_speed(math.inf)
    assert replay.bar.speed_combo.currentText() == "max"
    replay.play(True)
    qtbot.waitUntil(lambda: replay.source.finished, timeout=10_000)
    frames = replay.index.frame_rows.shape[0]
    qtbot.waitUntil(lambda: replay.frame_number == frames, timeout=2000)
    qtbot.waitUntil(lambda: not replay.bar.play_button.isChecked(), timeout=2000)
    assert math.isclose(replay.source.position_s, replay.source.end_s)
    replay.set_speed(1.0)
    replay.bar.play_button.click()
    qtbot.waitUntil(lambda: replay.frame_number < frames, timeout=2000)
    assert not replay.source.finished


def test_cut_off_recording_plays_and_says_so(qtbot, settings, recording, frames, tmp_path):
    cut = tmp_path / "cut.eofrec"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3 + 7])
    window = _replay(qtbot, settings, cut)
    assert "cut off" in window.replay.note
    assert "cut off" in window.replay.bar.note_label.text()
    window.replay.set_speed(math.inf)
    qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= 1, timeout=10_000)
    qtbot.waitUntil(lambda: window.replay.source.finished, timeout=10_000)
    window.display.tick(force=True)
    assert _pixels_match_a_frame(window, frames) is not None


def test_damaged_recording_skips_the_damage_and_plays(qtbot, settings, recording, frames, tmp_path):
    damaged = tmp_path / "damaged.eofrec"
    data = bytearray(recording.read_bytes())
    middle = len(data) // 2
    data[middle: middle + 64] = bytes(64)
    damaged.write_bytes(bytes(data))
    window = _replay(qtbot, settings, damaged)
    assert "damaged" in window.replay.note
    window.replay.set_speed(math.inf)
    # The last frame is shown (the reader may still hand it on once every byte has been read).
    qtbot.waitUntil(lambda: window.replay.source.finished, timeout=10_000)
    qtbot.waitUntil(lambda: window.display.metrics.last_frame_id == frames[-1].frame_id,
                    timeout=5000)
    assert _pixels_match_a_frame(window, frames) is not None


@pytest.mark.parametrize(
    ("content", "message"),
    [(b"frame,dx\n1,2\n", "not an Eyes OF recording"),
     (b"\x89EOFREC\n\x09\x00\x00\x00" + bytes(8), "newer")],
)
def test_a_file_that_is_no_recording_is_refused_plainly(window, tmp_path, content, message):
    bad = tmp_path / "bad.eofrec"
    bad.write_bytes(content)
    assert not window.replay.open(bad)
    assert message in window.replay.message_box.text()
    assert not window.replay.active
    assert not window.replay.bar.isVisible()


def test_close_recording_and_connecting_leave_replay_mode(qtbot, settings, recording):
    window = _replay(qtbot, settings, recording, indexed=False)
    window.menu_actions["closeRecordingAction"].trigger()
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.DISCONNECTED, timeout=2000)
    assert not window.replay.active and not window.replay.bar.isVisible()
    assert "replay" not in window.windowTitle()
    assert not window.analysis_dock.isVisible()
    assert window.replay.open(recording)
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.REPLAYING, timeout=5000)
    with qtbot.waitSignal(window.bridge.connected, timeout=10_000):
        window.connect_to(EMULATOR, 921600)
    assert not window.replay.active
    assert window.controls.start_button.isEnabled()
    assert window.menu_actions["recordAction"].isEnabled()


def test_a_replay_url_given_as_the_port_opens_replay_mode(qtbot, window, recording):
    window.show()
    window.connect_to(replay_url(recording, speed=2.0), 921600)
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.REPLAYING, timeout=5000)
    assert window.replay.active and window.replay.bar.isVisible()
    qtbot.waitUntil(lambda: window.replay.source is not None, timeout=5000)
    assert window.replay.source.speed == 2.0


def test_connection_panel_says_what_is_open_and_closes_the_recording(qtbot, settings,
                                                                    recording):
    settings.setValue("connection/url", "/dev/ttyACM7")
    window = _replay(qtbot, settings, recording, indexed=False)
    panel = window.connection
    assert panel.replay_label.isVisible()
    assert panel.replay_label.text() == f"replay: {recording.name}"
    assert not panel.port_combo.isVisible()
    assert panel.connect_button.text() == "Close recording"
    assert not panel.refresh_button.isEnabled() and not panel.baud_combo.isEnabled()
    panel.connect_button.click()
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.DISCONNECTED, timeout=2000)
    assert not window.replay.active and not window.replay.bar.isVisible()
    assert not panel.replay_label.isVisible()
    assert panel.port_combo.isVisible() and panel.target() == "/dev/ttyACM7"
    assert panel.connect_button.text() == "Connect"
    assert panel.refresh_button.isEnabled() and panel.port_combo.isEnabled()


def test_export_from_the_window_writes_csv_and_npz(qtbot, settings, recording, frames, tmp_path):
    window = _replay(qtbot, settings, recording, indexed=False)
    with qtbot.waitSignal(window.exporter.finished, timeout=20_000) as blocker:
        assert window.exporter.start_export(recording, "npz", tmp_path / "out.npz")
    summary = blocker.args[0]
    assert summary.rows["frames"] == len(frames)
    data = load_npz(tmp_path / "out.npz")
    assert np.array_equal(data["frames/left"], np.stack([f.left.pixels for f in frames]))
    assert "wrote" in window.exporter.message_box.text()
    with qtbot.waitSignal(window.exporter.finished, timeout=20_000):
        assert window.exporter.start_export(recording, "csv", tmp_path / "out_csv")
    header, rows = read_csv_table(tmp_path / "out_csv" / "frames.csv")
    assert "t_rx_s" in header and len(rows) == len(frames)
    assert window.exporter.progress_dialog is None


def test_export_can_be_cancelled_leaving_nothing(qtbot, window, recording, tmp_path, monkeypatch):
    gate = threading.Event()
    real = export_control.export_npz

    def held(*args, **kwargs):
        gate.wait(10)
        return real(*args, **kwargs)

    monkeypatch.setattr(export_control, "export_npz", held)
    out = tmp_path / "never.npz"
    assert window.exporter.start_export(recording, "npz", out)
    assert window.exporter.progress_dialog is not None
    window.exporter.progress_dialog.canceled.emit()
    gate.set()
    qtbot.waitUntil(lambda: not window.exporter.running, timeout=10_000)
    assert window.exporter.message_box.text().startswith("Export of session.eofrec cancelled")
    assert not out.exists()
    assert not list(tmp_path.glob("*.partial"))


def _answer_export_dialogs(monkeypatch, recording, out, replace):
    """File > Export's dialogs answered: ``recording``, CSV, ``out``; the questions asked."""
    asked: list[str] = []
    csv = export_control.FORMATS["csv"]

    def question(parent, title, text, *args, **kwargs):
        asked.append(text)
        return QMessageBox.StandardButton.Yes if replace else QMessageBox.StandardButton.No

    monkeypatch.setattr(QFileDialog, "getOpenFileName", lambda *_a, **_k: (str(recording), ""))
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *_a, **_k: (str(out), ""))
    monkeypatch.setattr(QInputDialog, "getItem", lambda *_a, **_k: (csv, True))
    monkeypatch.setattr(QMessageBox, "question", question)
    return asked


def test_file_export_refuses_a_folder_that_is_not_an_export(qtbot, window, recording, tmp_path,
                                                            monkeypatch):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("precious")
    before = snapshot(folder)
    asked = _answer_export_dialogs(monkeypatch, recording, folder, replace=True)
    window.exporter.ask_export()
    qtbot.waitUntil(lambda: not window.exporter.running, timeout=20_000)
    assert snapshot(folder) == before and asked == []
    text = window.exporter.message_box.text()
    assert "is not an earlier CSV export (it holds notes.txt" in text and "\n" not in text


def test_file_export_asks_before_replacing_an_earlier_export(qtbot, window, recording, tmp_path,
                                                             monkeypatch):
    (tmp_path / "exports").mkdir()
    out = export_csv(recording, tmp_path / "exports" / "session_csv").out
    inode = out.stat().st_ino
    asked = _answer_export_dialogs(monkeypatch, recording, out, replace=False)
    window.exporter.ask_export()
    qtbot.waitUntil(lambda: not window.exporter.running, timeout=20_000)
    assert asked == ["session_csv is an earlier export. Replace it?"]
    assert out.stat().st_ino == inode
    asked = _answer_export_dialogs(monkeypatch, recording, out, replace=True)
    with qtbot.waitSignal(window.exporter.finished, timeout=20_000):
        window.exporter.ask_export()
    assert len(asked) == 1 and out.stat().st_ino != inode
    assert [p.name for p in out.parent.iterdir()] == ["session_csv"]


def test_analysis_panel_compares_the_flow(qtbot, settings, recording):
    window = _replay(qtbot, settings, recording, indexed=False)
    panel = window.analysis
    assert window.analysis_dock.isVisible() or window.analysis_dock.isVisibleTo(window)
    panel.method_combo.setCurrentIndex(panel.method_combo.findData("fixed"))
    with qtbot.waitSignal(panel.finished, timeout=30_000) as blocker:
        panel.run_button.click()
    comparison = blocker.args[0]
    assert panel.table.rowCount() == len(comparison.stats) == 7
    fused = next(s for s in comparison.stats if s.name == "fused_dx")
    assert fused.count > 0 and fused.max_abs_px == 0.0
    assert panel.table.item(4, 0).text() == str(fused.count)
    x, _ = panel.curves["pc_fused_dx"].getData()
    assert x is not None and len(x) == fused.count
    assert "flow reports" in panel.status_label.text()
