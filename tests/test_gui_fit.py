"""The window fits the screen it opens on (issue 24, items 1-3), on a real X server with a window
manager (openbox) at pytest-xvfb's 1024x600: the first launch fits the screen's available
geometry, a hover never widens the window and is cleared when the pointer leaves, the Device
parameters tab shows rows of its table (no scroll area inside another), the plots show a row
whole with its legends, a long status message ends at a word, and no axis label is over its
tick labels."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QRect
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QApplication, QScrollArea

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.views.frame_view import HOVER_HINT
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions

FLOWING = "emulator://?seed=41&timing=fast&fps=60&mode=flow&scene=walker"
WAIT_MS = 10_000


@pytest.fixture(scope="module")
def window_manager():
    """openbox on pytest-xvfb's X server, for the module's tests (they need its frames,
    maximising and available geometry)."""
    if QGuiApplication.platformName() != "xcb" or shutil.which("openbox") is None:
        pytest.skip("needs an X server (QT_QPA_PLATFORM=xcb) and openbox")
    with subprocess.Popen(["openbox", "--sm-disable"], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL) as wm:
        yield wm
        wm.terminate()
        wm.wait(timeout=10)


def _managed(window: MainWindow) -> bool:
    """The window manager has framed the window (a title bar above it)."""
    return window.frameGeometry().height() > window.geometry().height()


def _open(qtbot, settings, *, maximise: bool) -> MainWindow:
    """A first launch (no saved geometry) against the emulator, under the window manager;
    ``maximise``: as a user does who maximises it at once."""
    window = MainWindow(WindowOptions(StartTarget(FLOWING, "test", True), demo=False),
                        settings=settings)
    qtbot.addWidget(window)
    if maximise:
        window.showMaximized()
    else:
        window.show()
    qtbot.waitExposed(window)
    qtbot.waitUntil(lambda: _managed(window), timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.bridge.is_connected, timeout=WAIT_MS)
    return window


@pytest.fixture
def first_launch(qtbot, settings, window_manager):
    window = _open(qtbot, settings, maximise=False)
    yield window
    window.close()


@pytest.fixture
def window(qtbot, settings, window_manager):
    """The window maximised on the 1024x600 screen."""
    window = _open(qtbot, settings, maximise=True)
    qtbot.waitUntil(window.isMaximized, timeout=WAIT_MS)
    yield window
    window.close()


def _on_screen(window: MainWindow) -> bool:
    room = window.screen().availableGeometry()
    return room.contains(window.frameGeometry())


def test_the_first_launch_fits_the_screen_it_opens_on(qtbot, first_launch):
    """Item 1: it opened at 1280x800 on a 1024x600 screen."""
    window = first_launch
    qtbot.waitUntil(lambda: _on_screen(window), timeout=WAIT_MS)
    assert window.isMaximized()
    for widget in (window.readout, window.connection.connect_button, window.statusBar(),
                   window.connection_indicator):
        corner = widget.mapToGlobal(QPoint(widget.width() - 1, widget.height() - 1))
        assert window.screen().availableGeometry().contains(corner), widget.objectName()


def _hover(qtbot, view, at: QPoint) -> None:
    qtbot.mouseMove(view.graphics.viewport(), at)
    qtbot.waitUntil(lambda: view.hover_label.text() != HOVER_HINT, timeout=WAIT_MS)


def test_a_hover_never_widens_the_window_and_is_cleared_when_the_pointer_leaves(
        qtbot, window):
    """Item 2."""
    qtbot.waitUntil(lambda: window.left_view.pixels is not None, timeout=WAIT_MS)
    width = window.width()
    left, right = window.left_view, window.right_view
    centre = left.graphics.viewport().rect().center()
    _hover(qtbot, left, centre)
    assert left.hover_label.text().startswith("row ")
    QApplication.processEvents()
    assert window.width() == width
    assert _on_screen(window)
    assert left.width() == right.width()
    assert left.graphics.size() == right.graphics.size()
    qtbot.mouseMove(window.readout, window.readout.rect().center())
    qtbot.waitUntil(lambda: left.hover_label.text() == HOVER_HINT, timeout=WAIT_MS)


def _rows_in_sight(panel) -> int:
    viewport = panel.scroll.viewport()
    seen = viewport.rect()
    count = 0
    for row in panel.rows.values():
        top_left = row.editor.mapTo(viewport, QPoint(0, 0))
        if seen.contains(QRect(top_left, row.editor.size())):
            count += 1
    return count


def test_the_parameters_tab_shows_rows_of_its_table_at_1024x600(qtbot, window):
    """Item 3: one row inside nested scroll bars."""
    panel = window.params
    qtbot.waitUntil(lambda: bool(panel.rows) and not panel.busy, timeout=WAIT_MS)
    window.params_dock.raise_()
    qtbot.waitUntil(panel.isVisible, timeout=WAIT_MS)
    parent = panel.parentWidget()
    while parent is not None:
        assert not isinstance(parent, QScrollArea), "the panel is inside a scroll area"
        parent = parent.parentWidget()
    # (The window manager's maximised size may come after the window shows, under load.)
    qtbot.waitUntil(lambda: _rows_in_sight(panel) >= 2, timeout=WAIT_MS)


def _shown_whole(widget, within) -> bool:
    top_left = widget.mapTo(within, QPoint(0, 0))
    return within.rect().contains(QRect(top_left, widget.size()))


def test_the_plots_show_a_row_whole_legends_included_at_1024x600(qtbot, window):
    """Item 3: the plots were 110 px tall in sight, their legends scrolled away."""
    plots = window.plots
    window.plots_dock.raise_()
    qtbot.waitUntil(lambda: len(plots.flow) > 10, timeout=WAIT_MS)
    viewport = plots.scroll.viewport()
    whole = [widget for widget in plots.widgets if _shown_whole(widget, viewport)]
    assert len(whole) >= 2, [w.objectName() for w in plots.widgets]
    for widget in whole:
        assert widget.height() >= 150, widget.height()
        legend = widget.getPlotItem().legend
        if legend is not None:
            box = legend.mapRectToScene(legend.boundingRect())
            assert widget.sceneRect().contains(box), widget.objectName()


def test_a_long_status_message_ends_at_a_word_before_the_indicator(qtbot, window):
    """Item 3: it was cut mid-word under the indicator."""
    words = ("Loaded profile bench-rig.eofparams.json: 12 values differ from the device - "
             "press Write to send them. Left out 3 parameters this device does not list: "
             "WHEEL_SIZE, GEAR_RATIO, MOTOR_POLES.")
    bar = window.statusBar()
    bar.showMessage(words, 10_000)
    shown = bar.shown_message()
    assert shown != words and shown.endswith("…")
    assert words.startswith(shown[:-1]) and words[len(shown) - 1] in " ,.:"
    assert bar.fontMetrics().horizontalAdvance(shown) <= bar.message_rect().width()
    indicator = window.connection_indicator
    assert bar.message_rect().right() < indicator.x()
    assert bar.toolTip() == words


def test_no_axis_label_is_over_its_tick_labels(qtbot, window):
    """Item 3: the trajectory's and the attitude's left labels covered their ticks."""
    plots = window.plots
    window.plots_dock.raise_()
    qtbot.waitUntil(lambda: len(plots.flow) > 10 and len(plots.attitude) > 10,
                    timeout=WAIT_MS)
    # Wide tick labels, as a tilted platform's attitude or a fast trajectory makes them.
    plots.attitude_plot.setYRange(-170.0, 170.0, padding=0)
    plots.trajectory_plot.setYRange(-12.5, 12.5, padding=0)
    for widget in plots.widgets:
        widget.grab()  # draw: the axes work their tick labels out
        axis = widget.getPlotItem().getAxis("left")
        label = axis.label.mapRectToParent(axis.label.boundingRect())
        ticks_left = axis.width() - axis.style["tickTextOffset"][0] - axis.textWidth
        assert label.right() <= ticks_left + 1, (widget.objectName(), label, ticks_left)
    assert np.isfinite(plots.attitude.view()[:, 1:]).any()
