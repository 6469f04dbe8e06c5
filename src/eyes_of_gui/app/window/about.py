"""The Help menu: the About box (versions of app, protocol, firmware) and the list of keyboard
shortcuts, as texts and in message boxes over the window (GUI thread)."""

from __future__ import annotations

import platform
from collections.abc import Callable, Iterable

import numpy as np
import pyqtgraph as pg
import PySide6
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMessageBox, QWidget

from eyes_of_gui import __version__
from eyes_of_gui.protocol.messages import PROTOCOL_MAJOR, PROTOCOL_MINOR

APP_TITLE = "Eyes OF Gimbal Platform"


def about_text(firmware: str, device_protocol: str | None = None) -> str:
    """Rich text for the About box; ``firmware`` as the handshake reported it, or why not;
    ``device_protocol`` the version the connected device speaks (None: no device answered)."""
    app_protocol = f"{PROTOCOL_MAJOR}.{PROTOCOL_MINOR}"
    if device_protocol is None:
        protocol = f"{app_protocol} (the app's; no device connected)"
    elif device_protocol == app_protocol:
        protocol = f"{device_protocol} (the device's and the app's)"
    else:
        protocol = f"{device_protocol} (the device's; the app speaks {app_protocol})"
    return (
        f"<b>{APP_TITLE}</b><br>"
        "Monitor and drive the Eyes OF optical-flow gimbal platform, or its emulator.<br><br>"
        f"App: eyes-of-gui {__version__}<br>"
        f"Protocol: {protocol}<br>"
        f"Firmware: {firmware}<br><br>"
        f"Python {platform.python_version()}, Qt {PySide6.QtCore.qVersion()}, "
        f"PySide6 {PySide6.__version__}, pyqtgraph {pg.__version__}, numpy {np.__version__}"
    )


def shortcuts_text(actions: Iterable[QAction]) -> str:
    """A table of every action that has a keyboard shortcut."""
    rows = []
    for action in actions:
        key = action.shortcut().toString(QKeySequence.SequenceFormat.NativeText)
        if key:
            text = action.text().replace("&", "")
            rows.append(f"<tr><td><b>{key}</b></td><td>{text}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


class HelpMenu:
    """Help > About and Keyboard shortcuts over ``window``; ``firmware`` and ``device_protocol``
    say what the connected device reported."""

    def __init__(self, window: QWidget, firmware: Callable[[], str],
                 device_protocol: Callable[[], str | None] = lambda: None) -> None:
        self._window = window
        self._firmware = firmware
        self._device_protocol = device_protocol

    def about_text(self) -> str:
        return about_text(self._firmware(), self._device_protocol())

    def show_about(self) -> None:
        QMessageBox.about(self._window, f"About {APP_TITLE}", self.about_text())

    def shortcuts_text(self) -> str:
        return shortcuts_text(self._window.actions())

    def show_shortcuts(self) -> None:
        QMessageBox.information(self._window, "Keyboard shortcuts", self.shortcuts_text())
