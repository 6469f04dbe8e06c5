"""The main window's menus, actions and keyboard shortcuts (GUI thread).

File (screenshot, quit), Device (connect, the commands with F5-F9, moves on the arrow keys, PID
read-back), View (overlays, false colour, arrow length, panels, pause, economy redraw, theme,
layout) and Help (shortcuts, about). Every action is added to the window too, so its shortcut
works whatever has the focus, and has an object name for tests and automation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QActionGroup, QKeySequence

from eyes_of_gui.app.theme import THEMES
from eyes_of_gui.protocol.messages import Direction

if TYPE_CHECKING:
    from eyes_of_gui.app.window.main_window import MainWindow

ARROW_GAINS = (2.0, 4.0, 8.0, 16.0, 32.0)


@dataclass
class WindowActions:
    """The actions the window updates after building them."""

    overlays: dict[str, QAction]
    false_colour: QAction
    gains: dict[float, QAction]
    themes: dict[str, QAction]
    pause: QAction
    economy: QAction
    screenshot: QAction
    connect: QAction


def _action(
    window: MainWindow, name: str, text: str, slot: Callable[..., Any],
    shortcut: QKeySequence | QKeySequence.StandardKey | str | None = None,
    *, tip: str = "", checkable: bool = False,
) -> QAction:
    action = QAction(text, window)
    action.setObjectName(name)
    if shortcut is not None:
        action.setShortcut(QKeySequence(shortcut))
        action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
    if tip:
        action.setToolTip(tip)
        action.setStatusTip(tip)
    action.setCheckable(checkable)
    (action.toggled if checkable else action.triggered).connect(slot)
    window.addAction(action)
    return action


def _choice_group(window: MainWindow, menu: Any, items: list[tuple[Any, str, str]],
                  slot: Callable[[Any], None]) -> dict[Any, QAction]:
    group = QActionGroup(window)
    actions = {}
    for key, text, name in items:
        action = QAction(text, window, checkable=True)
        action.setObjectName(name)
        action.triggered.connect(lambda _=False, k=key: slot(k))
        group.addAction(action)
        menu.addAction(action)
        actions[key] = action
    return actions


def build_menus(window: MainWindow) -> WindowActions:
    bar = window.menuBar()
    file_menu = bar.addMenu("&File")
    screenshot = _action(window, "screenshotAction", "Save &screenshot…",
                         window.ask_screenshot, QKeySequence.StandardKey.Save,
                         tip="Save a PNG of this window")
    file_menu.addAction(screenshot)
    file_menu.addSeparator()
    file_menu.addAction(_action(window, "quitAction", "&Quit", window.close,
                                QKeySequence.StandardKey.Quit))

    device = bar.addMenu("&Device")
    connect = _action(window, "connectAction", "&Connect / disconnect",
                      window.connection.toggle, "Ctrl+L",
                      tip="Connect to the chosen port, or disconnect")
    device.addAction(connect)
    device.addSeparator()
    c = window.controls
    for name, text, button, key in (
        ("startAction", "&Start", c.start_button, "F5"),
        ("stopAction", "S&top", c.stop_button, "F6"),
        ("referenceAction", "Start &flow with reference", c.reference_button, "F7"),
        ("calibrateAction", "&Calibrate", c.calibrate_button, "F8"),
    ):
        device.addAction(_action(window, name, text, button.click, key, tip=button.toolTip()))
    device.addAction(_action(window, "trackingAction", "&Tracking on/off", c.toggle_tracking,
                             "F9", tip=c.tracking_button.toolTip()))
    move = device.addMenu("&Move")
    for name, text, direction, key in (
        ("northAction", "North (tilt up)", Direction.N, Qt.Key.Key_Up),
        ("southAction", "South (tilt down)", Direction.S, Qt.Key.Key_Down),
        ("eastAction", "East (turn right)", Direction.E, Qt.Key.Key_Right),
        ("westAction", "West (turn left)", Direction.W, Qt.Key.Key_Left),
    ):
        move.addAction(_action(window, name, text,
                               lambda _=False, d=direction: c.request_move(d), QKeySequence(key)))
    device.addSeparator()
    device.addAction(_action(window, "readPidAction", "&Read PID gains",
                             window.pid.request_read_all,
                             tip="Read every axis' PID gains from the device"))

    view = bar.addMenu("&View")
    overlays: dict[str, QAction] = {}
    for key, text, shortcut in (
        ("flow", "&Flow arrows (red)", "Ctrl+1"),
        ("correction", "&Correction arrows (green)", "Ctrl+2"),
        ("scale", "Arrow &scale bar", "Ctrl+3"),
    ):
        action = _action(window, f"{key}OverlayAction", text,
                         lambda on, k=key: window.set_overlay(k, on), shortcut, checkable=True)
        action.setChecked(True)
        overlays[key] = action
        view.addAction(action)
    false_colour = _action(window, "falseColourAction", "False &colour",
                           window.set_false_colour, "Ctrl+4",
                           tip="Show the frames with a colour map instead of grey levels",
                           checkable=True)
    view.addAction(false_colour)
    gains = _choice_group(
        window, view.addMenu("Arrow &length"),
        [(g, f"1 px flow = {g:g} sensor px", f"arrowGain{g:g}Action") for g in ARROW_GAINS],
        window.set_arrow_gain,
    )
    view.addSeparator()
    for dock in window.docks:
        view.addAction(dock.toggleViewAction())
    pause = _action(window, "pausePlotsAction", "&Pause plots", window.plots.set_paused,
                    "Ctrl+P", checkable=True)
    view.addAction(pause)
    economy = _action(window, "economyRedrawAction", "&Economy redraw", window.set_economy_redraw,
                      tip="Redraw numbers and plots twice a second instead of ten times: about "
                          "a fifth less CPU; frames and arrows still change as they come",
                      checkable=True)
    view.addAction(economy)
    view.addSeparator()
    themes = _choice_group(
        window, view.addMenu("&Theme"),
        [(n, n.capitalize(), f"{n}ThemeAction") for n in THEMES], window.set_theme,
    )
    view.addAction(_action(window, "resetLayoutAction", "&Reset layout", window.reset_layout))

    help_menu = bar.addMenu("&Help")
    help_menu.addAction(_action(window, "shortcutsAction", "&Keyboard shortcuts",
                                window.show_shortcuts, QKeySequence.StandardKey.HelpContents))
    help_menu.addAction(_action(window, "aboutAction", "&About", window.show_about))
    return WindowActions(overlays, false_colour, gains, themes, pause, economy, screenshot,
                         connect)
