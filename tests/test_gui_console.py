"""The message console: every message in and out with its time, seq and fields, the link's
events, the type filter, Pause, Copy, Clear, and its bounds.

Driven as a person does: the Console tab is clicked, the port typed and Connect clicked, the
platform's buttons pressed, the filter chosen from its menu, lines selected with the mouse and
copied with the buttons or Ctrl+C, in a shown window (offscreen, and on Xvfb with
``pytest-xvfb``). The message log and the tap under the link are checked on their own too:
frames cut across reads, a bad CRC, a ring that never grows past its capacity.
"""

from __future__ import annotations

import gc
import re

import numpy as np
import pytest
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QMenu, QTabBar, QToolButton

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.message_text import BAD_TYPE, DATA, RX, line, parse
from eyes_of_gui.app.session.message_log import MessageLog, MessageTap
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.conformance.frames import bad_crc
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol.messages import (
    Attitude,
    FlowReport,
    FlowValid,
    Move,
    SensorFrame,
    StereoFrame,
)

EMULATOR = "emulator://?seed=5&timing=fast&fps=60&scene=lab&mode=idle"
UNPLUGGED = "emulator://?seed=7&timing=fast&fps=60&scene=walker&unplug_after=1.5&replug_after=0.5"
WAIT_MS = 10_000


@pytest.fixture
def window(qtbot, settings):
    win = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(win)
    win.resize(1280, 800)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.close()


def _click_tab(qtbot, window: MainWindow, title: str) -> None:
    """Click the tab of a tabbed dock, as a person brings a panel to the front."""
    for bar in window.findChildren(QTabBar):
        for index in range(bar.count()):
            if bar.tabText(index) == title and bar.isVisible():
                qtbot.mouseClick(bar, Qt.MouseButton.LeftButton, pos=bar.tabRect(index).center())
                return
    raise AssertionError(f"no tab {title!r}")


def _open_console(qtbot, window: MainWindow):
    _click_tab(qtbot, window, "Console")
    qtbot.waitUntil(window.console.view.isVisible, timeout=WAIT_MS)
    return window.console


def _connect(qtbot, window: MainWindow, url: str = EMULATOR) -> None:
    """Type the URL into the port box and click Connect."""
    edit = window.connection.port_combo.lineEdit()
    edit.selectAll()
    qtbot.keyClicks(edit, url)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        qtbot.mouseClick(window.connection.connect_button, Qt.MouseButton.LeftButton)


def _lines(console) -> list[str]:
    return console.model.lines()


def _wait_line(qtbot, console, pattern: str) -> re.Match:
    """Wait for a line matching ``pattern``; the match."""
    found: list[re.Match] = []

    def seen() -> bool:
        found[:] = [m for m in map(re.compile(pattern).search, _lines(console)) if m][:1]
        return bool(found)

    qtbot.waitUntil(seen, timeout=WAIT_MS)
    return found[0]


def _choose(qtbot, button: QToolButton, action_name: str) -> None:
    """Open ``button``'s menu with a click and click the entry ``action_name`` in it."""
    menu: QMenu = button.menu()
    action = menu.findChild(object, action_name) or next(
        a for a in menu.actions() if a.objectName() == action_name)

    def click_entry() -> None:
        qtbot.waitUntil(menu.isVisible, timeout=WAIT_MS)
        qtbot.mouseClick(menu, Qt.MouseButton.LeftButton,
                         pos=menu.actionGeometry(action).center())

    QTimer.singleShot(0, click_entry)
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not menu.isVisible(), timeout=WAIT_MS)


def _click_row(qtbot, console, row: int, modifier=Qt.KeyboardModifier.NoModifier) -> None:
    view = console.view
    index = console.model.index(row)
    view.scrollTo(index)
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, modifier,
                     view.visualRect(index).center())


# -- in a window, against the emulator -------------------------------------------------------------


def test_every_message_in_and_out_and_each_link_event_is_a_line(qtbot, window):
    console = _open_console(qtbot, window)
    _connect(qtbot, window)
    hello = _wait_line(qtbot, console, r"^\d\d:\d\d:\d\d\.\d{3}  tx  # *(\d+)  HELLO +.*"
                                       r"host_name='eyes-of-gui'")
    _wait_line(qtbot, console, r"  rx  # *\d+  HELLO_REPLY +protocol_major=1 .*sensor_bits=6")
    _wait_line(qtbot, console, rf"  rx  # *\d+  ACK +to #{hello.group(1)} HELLO$")
    _wait_line(qtbot, console, r"  --  connected to emulator://")
    _wait_line(qtbot, console, r"  --  handshake: Eyes OF emulator · firmware ")
    # A button's command goes out with its seq; the device's ACK names it.
    qtbot.waitUntil(window.controls.start_button.isEnabled, timeout=WAIT_MS)
    qtbot.mouseClick(window.controls.start_button, Qt.MouseButton.LeftButton)
    start = _wait_line(qtbot, console, r"  tx  # *(\d+)  START$")
    _wait_line(qtbot, console, rf"  rx  # *\d+  ACK +to #{start.group(1)} START$")
    frame = _wait_line(qtbot, console, r"  rx  # *\d+  STEREO_FRAME +frame_id=\d+ t_start=[\d.]+ s"
                                       r" .* 18x18 px left: squal=\d+ ")
    assert "right: squal=" in frame.string
    _wait_line(qtbot, console, r"  rx  # *\d+  STATUS +t=[\d.]+ s mode=STREAMING flags=RUNNING")
    qtbot.mouseClick(window.connection.connect_button, Qt.MouseButton.LeftButton)  # Disconnect
    _wait_line(qtbot, console, r"  --  disconnected$")


def test_an_unplug_and_the_reconnection_are_lines(qtbot, window):
    console = _open_console(qtbot, window)
    _connect(qtbot, window, UNPLUGGED)
    _wait_line(qtbot, console, r"  --  link lost: ")
    _wait_line(qtbot, console, r"  --  reconnected to emulator://")
    lines = _lines(console)
    lost = next(i for i, text in enumerate(lines) if "link lost" in text)
    back = next(i for i, text in enumerate(lines) if "reconnected to" in text)
    assert lost < back
    assert any("handshake:" in text for text in lines[back:])


def test_the_filter_shows_the_types_chosen_in_its_menu(qtbot, window):
    console = _open_console(qtbot, window)
    _connect(qtbot, window)
    qtbot.mouseClick(window.controls.start_button, Qt.MouseButton.LeftButton)
    _wait_line(qtbot, console, r"  ATTITUDE +t=")
    types = console.types_button
    assert types.text() == "Types: all ▾"

    _choose(qtbot, types, "consoleType_ATTITUDE")
    assert types.text() == "Types: 25 of 26 ▾"
    assert not any("  ATTITUDE " in text for text in _lines(console))
    rows = console.model.rowCount()
    qtbot.waitUntil(lambda: console.model.rowCount() > rows + 3, timeout=WAIT_MS)
    assert all(console.model.type_of(r) != "ATTITUDE" for r in range(console.model.rowCount()))

    _choose(qtbot, types, "consoleHideStreamsAction")
    shown = {console.model.type_of(r) for r in range(console.model.rowCount())}
    assert shown and not shown & {"STEREO_FRAME", "FLOW", "ATTITUDE", "STATUS"}
    assert {"HELLO", "HELLO_REPLY", "ACK", "START"} <= shown
    qtbot.mouseClick(window.controls.stop_button, Qt.MouseButton.LeftButton)
    _wait_line(qtbot, console, r"  tx  # *\d+  STOP$")

    _choose(qtbot, types, "consoleShowAllAction")
    assert types.text() == "Types: all ▾"
    assert any("  ATTITUDE " in text for text in _lines(console))


def test_pause_freezes_the_lines_and_resume_brings_what_came_meanwhile(qtbot, window):
    console = _open_console(qtbot, window)
    _connect(qtbot, window)
    qtbot.mouseClick(window.controls.start_button, Qt.MouseButton.LeftButton)
    _wait_line(qtbot, console, r"  STEREO_FRAME +frame_id")
    qtbot.mouseClick(console.pause_button, Qt.MouseButton.LeftButton)
    assert console.paused and console.pause_button.text() == "Resume"
    frozen = _lines(console)
    log = window.bridge.message_log
    total = log.total
    qtbot.waitUntil(lambda: log.total > total + 50, timeout=WAIT_MS)
    assert _lines(console) == frozen
    qtbot.mouseClick(console.pause_button, Qt.MouseButton.LeftButton)
    assert not console.paused
    assert console.model.rowCount() >= len(frozen) + 50
    assert _lines(console)[: len(frozen)] == frozen


def test_copy_puts_the_selected_lines_or_all_on_the_clipboard(qtbot, window):
    console = _open_console(qtbot, window)
    _connect(qtbot, window)
    qtbot.waitUntil(lambda: console.model.rowCount() >= 12, timeout=WAIT_MS)
    qtbot.mouseClick(console.pause_button, Qt.MouseButton.LeftButton)
    lines = _lines(console)
    clipboard = QGuiApplication.clipboard()

    _click_row(qtbot, console, 2)
    _click_row(qtbot, console, 5, Qt.KeyboardModifier.ShiftModifier)
    assert console.selected_rows() == [2, 3, 4, 5]
    qtbot.mouseClick(console.copy_button, Qt.MouseButton.LeftButton)
    assert clipboard.text() == "\n".join(lines[2:6])

    _click_row(qtbot, console, 7)
    clipboard.clear()
    window.activateWindow()  # on a real display the keys go to the active window
    qtbot.waitActive(window)
    console.view.setFocus()
    qtbot.waitUntil(console.view.hasFocus, timeout=WAIT_MS)
    qtbot.keyClick(console.view, Qt.Key.Key_C, Qt.KeyboardModifier.ControlModifier)
    assert clipboard.text() == lines[7]

    qtbot.mouseClick(console.copy_all_button, Qt.MouseButton.LeftButton)
    assert clipboard.text() == "\n".join(lines)
    console.view.clearSelection()
    qtbot.mouseClick(console.copy_button, Qt.MouseButton.LeftButton)
    assert clipboard.text() == "\n".join(lines)


def test_clear_forgets_the_lines_and_new_ones_keep_coming(qtbot, window):
    console = _open_console(qtbot, window)
    _connect(qtbot, window)
    qtbot.mouseClick(window.controls.start_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: console.model.rowCount() >= 20, timeout=WAIT_MS)
    log = window.bridge.message_log
    kept_before = log.total
    qtbot.mouseClick(console.clear_button, Qt.MouseButton.LeftButton)
    assert console.model.rowCount() == 0
    assert console.count_label.text() == "0 lines"
    assert log.oldest >= kept_before  # the log kept nothing from before (only what came since)
    qtbot.waitUntil(lambda: console.model.rowCount() > 0, timeout=WAIT_MS)
    assert all(not text.split("  ")[-1].startswith("HELLO") for text in _lines(console))


def test_a_hidden_console_takes_nothing_and_shows_what_is_kept_when_opened(qtbot, window):
    console = window.console
    _click_tab(qtbot, window, "Live plots")
    _connect(qtbot, window)
    log = window.bridge.message_log
    qtbot.waitUntil(lambda: log.total > 20, timeout=WAIT_MS)
    qtbot.wait(300)  # several display ticks
    assert console.model.rowCount() == 0
    _open_console(qtbot, window)
    qtbot.waitUntil(lambda: console.model.rowCount() > 20, timeout=WAIT_MS)
    assert any("  HELLO " in text for text in _lines(console)[:5])  # from the start


# -- the log and its tap ---------------------------------------------------------------------------


def _attitude(i: int) -> bytes:
    return framing.encode(Attitude(i * 1000, 1.0, 0.0, 0.0, 0.0, i, 0, 0, (0, 0, 0), (0, 0, 1)), i)


def test_the_log_is_a_ring_and_says_what_a_reader_missed():
    log = MessageLog(stream_capacity=100, other_capacity=10)
    for i in range(350):
        log.add_frames(RX, [_attitude(i).strip(b"\x00")])
    entries, position, missed = log.since(0)
    assert len(entries) == 100 and position == 350 and missed == 250
    assert "pitch_deg=+0.01" not in line(parse(entries[0]))
    assert line(parse(entries[-1])).split("#")[1].split()[0] == "349"
    assert log.since(position) == ([], 350, 0)
    log.note("connected")
    assert [e[DATA] for e in log.since(position)[0]] == ["connected"]


def test_what_the_log_and_the_console_keep_is_left_alone_by_the_garbage_collector():
    """Plain tuples of plain values: Python's collector stops tracking them, so 10 000 of them
    renewed 2000 times a second at 1000 frames/s don't make its full collections (40-80 ms
    each) come more often."""
    log = MessageLog(stream_capacity=10)
    log.add_frames(RX, [_attitude(i).strip(b"\x00") for i in range(10)])
    log.note("connected")
    kept = log.since(0)[0]
    opened = [parse(entry) for entry in kept]
    gc.collect()
    assert not any(gc.is_tracked(item) for item in kept + opened)


class _Port:
    """A port whose reads hand out the chunks given, in order."""

    def __init__(self, chunks: list[bytes]) -> None:
        self.chunks = list(chunks)
        self.written: list[bytes] = []

    def read(self, size: int = 1) -> bytes:
        return self.chunks.pop(0) if self.chunks else b""

    def write(self, data: bytes) -> int:
        self.written.append(bytes(data))
        return len(data)


def test_the_tap_cuts_frames_across_reads_and_shows_a_bad_one():
    flow = framing.encode(FlowReport(9, 5, 256, 0, 0, 0, 128, 0, 0, FlowValid.LEFT_VALID, 0, 0,
                                     0, 0), 41)
    bad = bad_crc(Move.TYPE_ID, Move(1, 100).encode_payload(), 42)
    joined_late = b"\x17\x22" + framing.encode(Move(3, 50), 40)  # the tail of a frame, then one
    wire = joined_late + flow + bytes(bad)
    chunks = [wire[:5], wire[5:30], wire[30:]]
    log = MessageLog()
    tap = MessageTap(_Port(chunks), log)
    while tap.read(4096):
        pass
    tap.write(framing.encode(Move(0, 200), 7))
    lines = [line(parse(entry)) for entry in log.since(0)[0]]
    assert len(lines) == 4
    assert re.search(r"  rx  #   40  MOVE +direction=W step_cdeg=50 \(0\.50 deg\)$", lines[0])
    assert re.search(r"  rx  #   41  FLOW +frame_id=9 .*left_dx=\+1\.000 px .*"
                     r"valid_flags=LEFT_VALID ", lines[1])
    assert re.search(rf"  rx  #   42  {BAD_TYPE}: CRC error \(MOVE\?, 11 bytes\)$", lines[2])
    assert re.search(r"  tx  #    7  MOVE +direction=N step_cdeg=200 \(2\.00 deg\)$", lines[3])


def test_a_stereo_frame_line_names_both_sensors_without_the_pixels():
    left = np.arange(324, dtype=np.uint8).reshape(18, 18) % 64
    frame = StereoFrame(3, 2_000_000, 2_211_300, SensorFrame(left, 40, 1000, 3),
                        SensorFrame(np.full((18, 18), 7, np.uint8), 12, 99, 0))
    text = line(parse((0.0, RX, framing.encode(frame, 5).strip(b"\x00"))))
    assert "frame_id=3 t_start=2.000000 s t_end=2.211300 s 18x18 px" in text
    assert "left: squal=40 sum=1000 flags=SOF_SEEN|ALL_VALID min=0 mean=" in text
    assert "right: squal=12 sum=99 flags=- min=7 mean=7.0 max=7" in text
    assert len(text) < 300


def test_the_console_never_holds_more_than_its_capacity(qtbot, window):
    """An hour at 1000 frames/s is, to the console, the last ``stream_capacity`` streams."""
    log = window.bridge.message_log
    console = _open_console(qtbot, window)
    frames = [_attitude(i).strip(b"\x00") for i in range(1000)]
    for _batch in range(log.capacity // len(frames) + 1):
        log.add_frames(RX, frames)
        console.tick(force=True)
        assert console.model.rowCount() <= log.capacity
    assert console.model.rowCount() == log.capacity
    assert len(log.since(log.oldest)[0]) == log.stream_capacity
    assert console.model.lines([log.capacity - 1])[0].split("#")[1].split()[0] == "999"
    # A paused console that falls behind says how much it missed.
    qtbot.mouseClick(console.pause_button, Qt.MouseButton.LeftButton)
    for _ in range(7):
        log.add_frames(RX, frames)
    qtbot.mouseClick(console.pause_button, Qt.MouseButton.LeftButton)
    # 2000 went by unseen (the ring keeps 5000 of the 7000).
    assert any(f"… 2000 messages not shown (only the last {log.stream_capacity} of the "
               f"streams and {log.other_capacity} others are kept)" in text
               for text in _lines(console))
    assert console.model.rowCount() == log.capacity


def test_lines_come_in_batches_at_most_four_times_a_second(qtbot, window, monkeypatch):
    now = [100.0]
    monkeypatch.setattr(window.console, "_clock_s", lambda: now[0])
    console = _open_console(qtbot, window)
    log = window.bridge.message_log
    added = []
    console.lines_added.connect(added.append)
    for step in range(50):
        log.add_frames(RX, [_attitude(step).strip(b"\x00")])
        now[0] += 0.02
        console.tick()
    assert 4 <= len(added) <= 5  # 1 s of display ticks at 50 Hz: a batch every 0.25 s
    assert sum(added) <= 50
    console.tick(force=True)
    assert console.model.rowCount() == 50


def test_lines_scrolled_back_to_stay_in_view_while_new_ones_come(qtbot, window):
    log = window.bridge.message_log
    console = _open_console(qtbot, window)
    frames = [_attitude(i).strip(b"\x00") for i in range(1000)]
    for _ in range(5):
        log.add_frames(RX, frames)
    console.tick(force=True)
    view = console.view
    bar = view.verticalScrollBar()
    assert bar.value() == bar.maximum()  # it follows the newest line
    bar.setValue(bar.maximum() - 600)  # the person scrolls back
    top = view.indexAt(view.viewport().rect().topLeft()).row()
    reading = console.model.lines([top])[0]
    log.add_frames(RX, frames[:300])  # the ring is full: 300 oldest lines go
    console.tick(force=True)
    top = view.indexAt(view.viewport().rect().topLeft()).row()
    assert console.model.lines([top])[0] == reading
    assert bar.value() < bar.maximum()

