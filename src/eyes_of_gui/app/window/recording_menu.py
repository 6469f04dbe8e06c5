"""File menu entries: Record, Stop recording, Open/Close recording, Export (GUI thread).

Added to the menu ``menus.build_menus`` made, above its screenshot entry, and to the window so
the shortcuts work wherever the focus is. The actions only call the window's recording, replay
and export controllers, which keep them enabled or not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMenu

if TYPE_CHECKING:
    from eyes_of_gui.app.window.main_window import MainWindow


@dataclass
class RecordingActions:
    record: QAction
    stop_recording: QAction
    open_recording: QAction
    close_recording: QAction
    export: QAction


def _action(window: MainWindow, name: str, text: str, slot: Callable[..., Any], *,
            shortcut: str | None, tip: str) -> QAction:
    action = QAction(text, window)
    action.setObjectName(name)
    if shortcut is not None:
        action.setShortcut(QKeySequence(shortcut))
        action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
    action.setToolTip(tip)
    action.setStatusTip(tip)
    action.triggered.connect(lambda _=False: slot())
    window.addAction(action)
    return action


def _file_menu(window: MainWindow) -> QMenu:
    for action in window.menuBar().actions():
        menu = action.menu()
        if isinstance(menu, QMenu) and action.text().replace("&", "") == "File":
            return menu
    return window.menuBar().addMenu("&File")


def add_recording_actions(window: MainWindow) -> RecordingActions:
    recording, replay = window.recording, window.replay
    actions = RecordingActions(
        record=_action(
            window, "recordAction", "&Record…", recording.ask_start, shortcut="Ctrl+R",
            tip="Record everything the device sends (and the commands) to a file"),
        stop_recording=_action(
            window, "stopRecordingAction", "Stop r&ecording", recording.stop,
            shortcut="Ctrl+Shift+R", tip="Close the recording file"),
        open_recording=_action(
            window, "openRecordingAction", "&Open recording…", replay.ask_open,
            shortcut="Ctrl+O", tip="Play a recording here (replaces the live connection)"),
        close_recording=_action(
            window, "closeRecordingAction", "&Close recording", replay.close_recording,
            shortcut="Ctrl+W", tip="Leave replay mode"),
        export=_action(
            window, "exportAction", "E&xport…", window.exporter.ask_export, shortcut="Ctrl+E",
            tip="Export a recording to CSV tables or a NumPy NPZ file"),
    )
    menu = _file_menu(window)
    first = menu.actions()[0] if menu.actions() else None
    for action in (actions.record, actions.stop_recording, None, actions.open_recording,
                   actions.close_recording, actions.export, None):
        if action is None:
            menu.insertSeparator(first) if first is not None else menu.addSeparator()
        elif first is not None:
            menu.insertAction(first, action)
        else:
            menu.addAction(action)
    window.recording.set_actions(actions.record, actions.stop_recording)
    window.replay.set_actions(actions.open_recording, actions.close_recording)
    return actions
