"""Section 4's promise: a frame out of the device's geometry or range is drawn and reported.

``FrameCheck`` on hand-made frames (pixels above the sensor's bits, another size, said once per
connection), and in the window of a device that does not stream: a frame with a pixel of 70
from a 6-bit device, put where the link's reader puts frames, gives one line in the console and
the status bar.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from eyes_of_gui.app.session.frame_check import FrameCheck, frame_problem
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol.messages import SensorFrame, StereoFrame

EMULATOR = "emulator://?seed=4&mode=idle"
"""A device that does not stream: the frames shown are the test's."""
WAIT_MS = 10_000


def _frame(pixels: np.ndarray, frame_id: int = 7) -> StereoFrame:
    side = SensorFrame(pixels, 50, 100, 3)
    return StereoFrame(frame_id, 1000, 2000, side, side)


def test_pixels_above_the_sensor_bits_are_reported_once_per_connection():
    good = np.full((18, 18), 63, dtype=np.uint8)
    bad = good.copy()
    bad[3, 4] = 70
    check = FrameCheck()
    assert check.check(_frame(bad)) is None  # no HELLO_REPLY yet: nothing to hold it to
    check.expect(18, 18, 6)
    assert check.check(_frame(good)) is None
    line = check.check(_frame(bad, 9))
    assert line is not None and "STEREO_FRAME 9" in line and "70, above 63" in line
    assert check.check(_frame(bad, 10)) is None
    check.expect(18, 18, 6)
    assert check.check(_frame(bad, 11)) is not None


def test_another_size_is_reported():
    assert "16x18, HELLO_REPLY said 18x18" in frame_problem(
        _frame(np.zeros((18, 16), dtype=np.uint8)), 18, 18, 6)
    assert frame_problem(_frame(np.zeros((18, 18), dtype=np.uint8)), 18, 18, 6) is None


@pytest.fixture
def window(qtbot, settings):
    win = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    with qtbot.waitSignal(win.bridge.connected, timeout=WAIT_MS):
        win.open_target(StartTarget(EMULATOR, "test", True))
    yield win
    win.close()


def test_the_window_reports_a_non_conforming_frame(window, qtbot):
    good = _frame(np.full((18, 18), 40, dtype=np.uint8), 1)
    window.display.store.put(good)
    qtbot.waitUntil(lambda: window.display.last_frame is not None, timeout=WAIT_MS)
    assert "not conforming" not in window.statusBar().currentMessage()
    pixels = np.array(good.left.pixels)
    pixels[0, 0] = 70
    window.display.store.put(dataclasses.replace(
        good, frame_id=2, left=dataclasses.replace(good.left, pixels=pixels)))
    qtbot.waitUntil(lambda: "not conforming" in window.statusBar().currentMessage(),
                    timeout=WAIT_MS)
    entries, _first, _end = window.bridge.message_log.since(0)
    assert any("S-5" in str(entry) and "a pixel of 70" in str(entry) for entry in entries)
