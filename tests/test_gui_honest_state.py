"""Every screen says what is true now (issue 24, items 4-10), in a shown window, as a person
would drive it: a port where nothing answers is no device; a new connection shows nothing of
the one before; frames no longer current say so; the command buttons' underline is in the
pixels; what can't change while connected is off and says why; About names the device's
protocol; a paused device's latency recovers; long arrows keep their heads and the scale bar
stays in sight when zoomed. Run under Xvfb too (``pytest-xvfb``)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from PySide6.QtCore import QPointF
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QApplication

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.telemetry import DeviceClock
from eyes_of_gui.app.record_replay.replay_control import describe_recording
from eyes_of_gui.app.theme import STATE_COLOURS
from eyes_of_gui.app.views.controls import NO_COMMAND
from eyes_of_gui.app.views.frame_view import FrameView
from eyes_of_gui.app.views.readout import NO_VALUE
from eyes_of_gui.app.window.main_window import MainWindow
from gui_window import connect_to, open_window

FLOWING = "emulator://?seed=31&timing=fast&fps=60&mode=flow&scene=walker"
IDLE = "emulator://?seed=32&timing=fast&fps=60&mode=idle&scene=lab"
WAIT_MS = 10_000


def _reconnect(qtbot, window: MainWindow, url: str) -> None:
    window.connection.connect_button.click()  # Disconnect
    connect_to(qtbot, window, url)


@pytest.fixture
def window(qtbot, settings):
    window = open_window(qtbot, settings)
    yield window
    window.close()


def test_a_port_where_nothing_answers_is_no_device_and_its_controls_are_off(qtbot, window):
    """Item 4: /dev/ttyS0 or a pty nobody answers on."""
    master, slave = os.openpty()
    try:
        connect_to(qtbot, window, os.ttyname(slave))
        assert "no device answers" in window.connection.state_label.text()
        assert window.connection_indicator.text() == "● no device answers"
        assert STATE_COLOURS["warn"] in window.connection_indicator.styleSheet()
        assert STATE_COLOURS["ok"] not in window.connection.state_label.styleSheet()
        for button in window.controls.buttons.values():
            assert not button.isEnabled(), button.objectName()
        assert not window.params.read_button.isEnabled()
        assert not window.pid.step_button.isEnabled()
        assert window.connection.connect_button.text() == "Disconnect"
        assert window.help.about_text().count("no device connected") == 1
    finally:
        window.disconnect_link()
        os.close(master)
        os.close(slave)


def test_a_new_connection_starts_with_no_curve_outcome_or_line_of_the_one_before(
        qtbot, window):
    """Item 5: plots, the tracking line, the handshake line."""
    connect_to(qtbot, window, FLOWING)
    qtbot.waitUntil(lambda: len(window.plots.flow) > 0, timeout=WAIT_MS)
    window.controls.tracking_button.click()
    qtbot.waitUntil(lambda: "ACK" in window.controls.command_status_label.text(),
                    timeout=WAIT_MS)
    assert window.controls.tracking_button.isChecked()

    window.connection.connect_button.click()  # Disconnect
    assert window.connection.device_label.text() == ""
    connect_to(qtbot, window, IDLE)
    assert len(window.plots.flow) == 0
    assert window.controls.command_status_label.text() == NO_COMMAND
    assert not window.controls.tracking_button.isChecked()
    assert window.controls.tracking_button.outcome == ""
    assert "ACK" not in window.controls.tracking_button.toolTip()
    # Neither Start nor Stop says it is in force before a new device's STATUS.
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.connect_to(FLOWING, window.connection.baudrate())
        assert not window.controls.start_button.font().bold()
        assert not window.controls.stop_button.font().bold()


def test_frames_say_they_are_stale_after_stop_and_disconnect(qtbot, window):
    """Item 5: the frame views, and the box whose mode still updates after Stop."""
    connect_to(qtbot, window, FLOWING)
    qtbot.waitUntil(lambda: window.left_view.pixels is not None, timeout=WAIT_MS)
    assert window.left_view.stale_since is None
    assert not window.left_view.stale_text.isVisible()

    window.controls.stop_button.click()
    qtbot.waitUntil(lambda: window.left_view.stale_since is not None, timeout=WAIT_MS)
    assert window.right_view.stale_since is not None
    assert window.left_view.stale_text.isVisible()
    assert window.left_view.stale_text.text().startswith("stale: last frame at ")
    qtbot.waitUntil(lambda: window.readout.text("modeLabel") == "IDLE", timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.readout.is_stale("latencyLabel"), timeout=WAIT_MS)
    title = window.readout.title_of("modeLabel")
    assert "frame→screen stale since" in title and " — stale since" not in title, title

    window.controls.start_button.click()
    qtbot.waitUntil(lambda: window.left_view.stale_since is None, timeout=WAIT_MS)
    assert not window.left_view.stale_text.isVisible()
    window.connection.connect_button.click()  # Disconnect
    qtbot.waitUntil(lambda: window.left_view.stale_since is not None, timeout=WAIT_MS)


def _bottom_colours(button) -> set[str]:
    image = button.grab().toImage()
    rows = range(image.height() - 5, image.height())
    return {image.pixelColor(x, y).name() for y in rows for x in range(4, image.width() - 4)}


def test_a_refused_command_underlines_its_button_in_red_in_the_pixels(qtbot, window):
    """Item 6: Start flow on a stopped device is refused (NAK)."""
    connect_to(qtbot, window, IDLE)
    button = window.controls.reference_button
    assert STATE_COLOURS["error"] not in _bottom_colours(button)
    button.click()
    qtbot.waitUntil(lambda: button.outcome == "nak", timeout=WAIT_MS)
    assert STATE_COLOURS["error"] in _bottom_colours(button)
    window.controls.start_button.click()
    qtbot.waitUntil(lambda: window.controls.start_button.outcome == "ack", timeout=WAIT_MS)
    assert STATE_COLOURS["ok"] in _bottom_colours(window.controls.start_button)


def test_scene_and_timing_are_off_while_connected_and_say_why(qtbot, window):
    """Item 7."""
    panel = window.connection
    panel.set_target("emulator")
    assert panel.scene_combo.isEnabled() and panel.timing_combo.isEnabled()
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        panel.connect_button.click()
    for combo in (panel.scene_combo, panel.timing_combo):
        assert not combo.isEnabled()
        assert "Disconnect to change it" in combo.toolTip()
    panel.connect_button.click()  # Disconnect
    assert panel.scene_combo.isEnabled() and panel.timing_combo.isEnabled()
    assert "Disconnect" not in panel.scene_combo.toolTip()


def test_about_names_the_protocol_the_connected_device_speaks(qtbot, window):
    """Item 8: a 1.0 device is not said to speak 1.1."""
    connect_to(qtbot, window, IDLE + "&protocol=1.0")
    text = window.help.about_text()
    assert "Protocol: 1.0 (the device's; the app speaks 1.1)" in text, text
    window.disconnect_link()
    assert "Protocol: 1.1 (the app's; no device connected)" in window.help.about_text()
    assert "Firmware: not connected" in window.help.about_text()


def test_the_replay_line_gives_the_recording_time_in_words():
    """Item 8: no raw ISO timestamp, a duration a person reads."""
    header = SimpleNamespace(start_time="2026-12-25T14:02:31.123456+00:00", port="/dev/ttyACM0",
                             handshake={"device_name": "Eyes OF", "firmware_version": "1.1"})
    line = describe_recording(SimpleNamespace(header=header, duration_s=125.4))
    assert "T14:02" not in line and ".123456" not in line
    assert line.startswith("recorded 2026-12-2"), line
    assert line.endswith("2 min 05 s"), line


def test_a_paused_device_latency_recovers_at_once(qtbot, window, tmp_path):
    """Item 9: the emulator stopped (SIGSTOP) and resumed: its clock is behind the host's."""
    server = subprocess.Popen(
        [sys.executable, "-m", "eyes_of_gui.sim", "--pty", "--timing", "paper", "--mode", "flow",
         "--seed", "5"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert server.stdout is not None
        path = server.stdout.readline().strip()
        connect_to(qtbot, window, path)
        qtbot.waitUntil(lambda: window.readout.text("latencyLabel") != NO_VALUE,
                        timeout=WAIT_MS)
        server.send_signal(signal.SIGSTOP)
        qtbot.waitUntil(lambda: "no data for 3 s" in window.connection_indicator.text(),
                        timeout=WAIT_MS)
        server.send_signal(signal.SIGCONT)
        shown = window.display.metrics.frames_shown
        # About three frames at the paper's 4.7 a second bring the alignment back; with the
        # old offset kept it read the pause (3000+ ms) for the next 64 samples (~7 s).
        qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= shown + 6,
                        timeout=WAIT_MS)
        latency_ms = float(window.readout.text("latencyLabel").split()[0])
        assert latency_ms < 1000, latency_ms
    finally:
        window.disconnect_link()
        server.send_signal(signal.SIGCONT)
        server.terminate()
        server.wait(timeout=10)
        server.stdout.close()


def test_the_device_clock_follows_a_device_that_fell_behind():
    clock = DeviceClock()
    for i in range(10):
        clock.observe(i * 200_000, 100.0 + i * 0.2 + 0.01)
    # Paused 10 s: the host's clock went on, the device's did not.
    for i in range(10, 13):
        clock.observe(i * 200_000, 110.0 + i * 0.2 + 0.01)
    assert clock.to_host_s(13 * 200_000) == pytest.approx(110.0 + 13 * 0.2 + 0.01, abs=0.02)
    # One late message is no pause.
    clock.observe(14 * 200_000, 110.0 + 14 * 0.2 + 5.0)
    assert clock.to_host_s(14 * 200_000) == pytest.approx(110.0 + 14 * 0.2 + 0.01, abs=0.02)


def _view(qtbot) -> FrameView:
    view = FrameView("test", "Test")
    qtbot.addWidget(view)
    view.resize(300, 320)
    view.show()
    qtbot.waitExposed(view)
    view.show_frame(np.full((18, 18), 30, dtype=np.uint8))
    return view


def _seen(view: FrameView):
    """What of the view's scene is in sight, in sensor pixels."""
    return view.graphics.mapToScene(view.graphics.viewport().rect()).boundingRect()


def _in(rect, point: QPointF) -> bool:
    return rect.left() <= point.x() <= rect.right() and rect.top() <= point.y() <= rect.bottom()


def test_a_long_arrow_keeps_its_head_in_sight_and_its_direction(qtbot):
    """Item 10: 3 px of flow at 8 sensor pixels per pixel is 24 px: off an 18 px frame."""
    view = _view(qtbot)
    view.show_flow(3.0, -1.5)
    seen = _seen(view)
    arrow = view.flow_arrow
    assert _in(seen, arrow.tip), (arrow.tip, seen)
    assert arrow.cut
    dx, dy = arrow.vector
    assert dy / dx == pytest.approx(-0.5)
    view.show_flow(0.5, 0.25)
    assert not view.flow_arrow.cut
    assert view.flow_arrow.vector == pytest.approx((4.0, 2.0))


def test_the_scale_bar_stays_in_sight_when_zoomed(qtbot):
    """Item 10: zoomed 4x about the centre, the bar at the frame's corner was out of sight."""
    view = _view(qtbot)
    view.graphics.set_zoom(4.0)
    seen = _seen(view)
    line = view.scale_bar.line()
    assert view.scale_bar.isVisible()
    assert _in(seen, line.p1()) and _in(seen, line.p2()), (line, seen)
    assert view.scale_text.text().endswith("px flow")
    # And it is in the pixels: white where the bar is drawn.
    image = view.graphics.grab().toImage()
    at = view.graphics.mapFromScene(line.center())
    colour = QColor(image.pixelColor(at.x(), at.y()))
    assert colour.lightness() > 200, colour.name()
    QApplication.processEvents()
