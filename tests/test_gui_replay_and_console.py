"""Replay and console as good as the tools users know (issue 24, items 11-12), in a shown
window: a click on the timeline goes to the moment clicked; Space plays and pauses, Left and
Right step; Play/Pause keeps its width; the title says replay, not disconnected; one time
cursor across the time plots with the values under it; a plot's picture and numbers saved
from its menu; the console keeps commands apart from streams, searches, saves, and gives a
replay's recorded times. Run under Xvfb too (``pytest-xvfb``)."""

from __future__ import annotations

import csv
import threading
import time

import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QImage

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.message_text import RX, TX
from eyes_of_gui.app.session.bridge import LinkState
from eyes_of_gui.app.session.message_log import MessageLog
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol.messages import Attitude, FlowReport, Move
from eyes_of_gui.recording import RecordingReader
from recorded_session import record_session

EMULATOR = "emulator://?seed=7&timing=fast&fps=60&scene=walker"
FLOWING = "emulator://?seed=8&timing=fast&fps=60&mode=flow&scene=walker"
REPORTS = 120
WAIT_MS = 10_000


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A recorded emulator session of a couple of seconds with flow reports."""
    path = tmp_path_factory.mktemp("replay") / "session.eofrec"
    done = threading.Event()
    reports = [0]

    def collect(message):
        if isinstance(message, FlowReport):
            reports[0] += 1
            if reports[0] >= REPORTS:
                done.set()

    record_session(path, EMULATOR, collect, done)
    return path


def _replay(qtbot, settings, path) -> MainWindow:
    window = MainWindow(WindowOptions(demo=False, replay=path), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.REPLAYING, timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.replay.index is not None, timeout=WAIT_MS)
    return window


@pytest.fixture
def replaying(qtbot, settings, recording):
    window = _replay(qtbot, settings, recording)
    yield window
    window.close()


def _position_s(window) -> float:
    source = window.replay.source
    return source.position_s - source.start_s


def test_a_click_on_the_timeline_goes_to_the_moment_clicked(qtbot, replaying):
    """Item 11: it jumped a page (~3 s) towards the click."""
    window = replaying
    bar = window.replay.bar
    qtbot.mouseClick(bar.play_button, Qt.MouseButton.LeftButton)  # pause
    slider = bar.slider
    at = QPoint(slider.width() * 3 // 4, slider.height() // 2)
    qtbot.mouseClick(slider, Qt.MouseButton.LeftButton, pos=at)
    wanted_s = slider.maximum() / 1000 * 0.75
    assert slider.value() / 1000 == pytest.approx(wanted_s, abs=0.08 * slider.maximum() / 1000)
    qtbot.waitUntil(lambda: abs(_position_s(window) - wanted_s) < 0.3, timeout=WAIT_MS)


def test_space_plays_and_pauses_and_the_arrows_step_frames(qtbot, replaying):
    """Item 11."""
    window = replaying
    bar = window.replay.bar
    window.activateWindow()
    window.left_view.graphics.setFocus()
    qtbot.waitUntil(window.isActiveWindow, timeout=WAIT_MS)
    width = bar.play_button.width()
    assert bar.play_button.isChecked()
    qtbot.keyClick(window.left_view.graphics, Qt.Key.Key_Space)
    qtbot.waitUntil(lambda: window.replay.source.is_paused, timeout=WAIT_MS)
    assert not bar.play_button.isChecked() and bar.play_button.width() == width
    frame = window.replay.frame_number
    qtbot.keyClick(window.left_view.graphics, Qt.Key.Key_Right)
    qtbot.waitUntil(lambda: window.replay.frame_number == frame + 1, timeout=WAIT_MS)
    qtbot.keyClick(window.left_view.graphics, Qt.Key.Key_Left)
    qtbot.waitUntil(lambda: window.replay.frame_number == frame, timeout=WAIT_MS)
    qtbot.keyClick(window.left_view.graphics, Qt.Key.Key_Space)
    qtbot.waitUntil(lambda: not window.replay.source.is_paused, timeout=WAIT_MS)
    assert bar.play_button.width() == width


def test_the_title_says_replay_and_not_disconnected(replaying, recording):
    """Item 11."""
    title = replaying.windowTitle()
    assert f"replay: {recording.name}" in title
    assert "disconnected" not in title


def _live(qtbot, settings) -> MainWindow:
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    window.connection.port_combo.setEditText(FLOWING)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.connection.connect_button.click()
    plots = window.plots
    qtbot.waitUntil(lambda: len(plots.flow) > 60 and len(plots.attitude) > 60,
                    timeout=WAIT_MS)
    return window


@pytest.fixture
def live(qtbot, settings):
    window = _live(qtbot, settings)
    yield window
    window.close()


def test_one_time_cursor_across_the_time_plots_with_the_values_under_it(qtbot, live):
    """Item 11: PlotJuggler's cursor."""
    plots = live.plots
    plots.set_paused(True)
    widget = plots.dx_widget
    view_box = widget.getPlotItem().vb
    point = view_box.mapViewToScene(QPointF(-0.5, 0.0))
    qtbot.mouseMove(widget.viewport(), widget.mapFromScene(point))
    qtbot.waitUntil(lambda: plots.cursor.t_device_s is not None, timeout=WAIT_MS)
    cursor = plots.cursor
    for name in ("flowDxPlot", "flowDyPlot", "attitudePlot"):
        assert cursor.lines[name].isVisible(), name
    assert cursor.lines["flowDxPlot"].value() == pytest.approx(-0.5, abs=0.05)
    assert cursor.lines["flowDyPlot"].value() == cursor.lines["flowDxPlot"].value()
    assert "left" in cursor.text("flowDxPlot") and "fused" in cursor.text("flowDxPlot")
    assert "pitch" in cursor.text("attitudePlot") and "yaw" in cursor.text("attitudePlot")
    qtbot.mouseMove(live.readout, live.readout.rect().center())
    qtbot.waitUntil(lambda: not cursor.lines["flowDxPlot"].isVisible(), timeout=WAIT_MS)


def test_a_plots_picture_and_numbers_are_saved_from_its_menu(qtbot, live, tmp_path):
    """Item 11."""
    plots = live.plots
    plots.set_paused(True)
    menu = plots.attitude_widget.getPlotItem().vb.menu
    names = {action.objectName() for action in menu.actions()}
    assert {"attitudePlotPngAction", "attitudePlotCsvAction"} <= names
    png, table = tmp_path / "attitude.png", tmp_path / "attitude.csv"
    assert plots.save_png("attitudePlot", png)
    assert not QImage(str(png)).isNull()
    assert plots.save_csv("attitudePlot", table)
    with table.open(encoding="utf-8") as rows:
        read = list(csv.reader(rows))
    assert read[0] == ["device_time_s", "t_before_newest_s", "pitch_deg", "roll_deg", "yaw_deg"]
    assert len(read) - 1 == plots.rows_of("attitudePlot").shape[0] > 60
    assert float(read[-1][1]) == 0.0
    assert "Saved" in live.statusBar().currentMessage()


def _attitude(i: int) -> bytes:
    return framing.encode(Attitude(i * 1000, 1.0, 0.0, 0.0, 0.0, i, 0, 0, (0, 0, 0),
                                   (0, 0, 1)), i).strip(b"\x00")


def test_commands_and_events_outlive_a_flood_of_streams():
    """Item 12: 5000 entries shared with the 100 Hz attitude held about 40 s."""
    log = MessageLog()
    log.note("connected to /dev/ttyACM0")
    log.add_frames(TX, [framing.encode(Move(1, 200), 3).strip(b"\x00")])
    for start in range(0, 60_000, 1000):  # ten minutes of attitude at 100 Hz
        log.add_frames(RX, [_attitude(i) for i in range(start, start + 1000)])
    kept = log.since(0)[0]
    assert kept[0][2] == "connected to /dev/ttyACM0"
    assert kept[1][1] == TX
    assert len(kept) == 2 + log.stream_capacity


def _open_console(qtbot, window):
    window.console_dock.show()
    window.console_dock.raise_()
    qtbot.waitUntil(window.console.on_screen, timeout=WAIT_MS)
    return window.console


def test_the_console_searches_text_and_regex_and_saves_to_a_file(qtbot, live, tmp_path):
    """Item 12."""
    console = _open_console(qtbot, live)
    qtbot.waitUntil(lambda: console.tick(force=True) >= 0 and console.model.rowCount() > 50,
                    timeout=WAIT_MS)
    qtbot.keyClicks(console.search_edit, "handshake")
    lines = console.model.lines()
    assert lines and all("handshake" in text.lower() for text in lines)
    console.set_search(r"#\s*\d+\s+(ACK|HELLO)\b", regex=True)
    lines = console.model.lines()
    assert lines and all(("ACK" in text or "HELLO" in text) for text in lines)
    console.set_search("[unclosed", regex=True)
    assert "Not a regular expression" in console.search_edit.toolTip()
    console.set_search("")
    assert console.model.rowCount() > 50
    console.set_search("ATTITUDE")
    path = tmp_path / "console.txt"
    assert console.save(path)
    saved = path.read_text(encoding="utf-8").splitlines()
    assert saved == console.model.lines()
    assert saved and all("attitude" in text.lower() for text in saved)


def test_a_replay_console_gives_the_recorded_times(qtbot, replaying, recording):
    """Item 12: it gave today's clock. The recording lasts over 2 s (120 flow reports at 60
    frames/s), so its first frames were recorded seconds before they are replayed."""
    console = _open_console(qtbot, replaying)
    qtbot.waitUntil(lambda: console.tick(force=True) >= 0 and any(
        "STEREO_FRAME" in text for text in console.model.lines()), timeout=WAIT_MS)
    start_s = RecordingReader(recording).header.start_unix_ns / 1e9
    first = next(text for text in console.model.lines() if "STEREO_FRAME" in text).split()[0]
    after_start_s = (_seconds(first) - _seconds_of_day(start_s)) % 86400
    assert after_start_s < 1.0, (first, start_s)
    assert time.time() - start_s > 2.0


def _seconds_of_day(t_s: float) -> float:
    local = time.localtime(t_s)
    return local.tm_hour * 3600 + local.tm_min * 60 + local.tm_sec + t_s % 1


def _seconds(clock: str) -> float:
    hours, minutes, seconds = clock.split(":")
    return int(hours) * 3600 + int(minutes) * 60 + float(seconds)
