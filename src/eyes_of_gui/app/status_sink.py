"""Where the window's helpers say what happened: the status bar and message boxes (GUI thread).

A helper (recording, replay, export) is given a ``StatusSink`` instead of the window: ``show``
puts a line in the status bar; ``tell`` does that too and opens a message box that doesn't
block, for what must not be missed, logging it when it is an error.
"""

from __future__ import annotations

import logging

from PySide6.QtWidgets import QMessageBox, QStatusBar, QWidget

logger = logging.getLogger(__name__)


class StatusSink:
    """The status bar of ``parent``, and message boxes over it."""

    def __init__(self, status_bar: QStatusBar, parent: QWidget) -> None:
        self.status_bar = status_bar
        self.parent = parent
        """The widget dialogs and message boxes open over."""

    def show(self, text: str, timeout_ms: int) -> None:
        """``text``'s first line in the status bar for ``timeout_ms``."""
        self.status_bar.showMessage(text.splitlines()[0] if text else "", timeout_ms)

    def tell(self, title: str, text: str, *, name: str, error: bool = False,
             timeout_ms: int = 15000) -> QMessageBox:
        """``text`` in the status bar and in an open message box named ``name``, returned."""
        self.show(text, timeout_ms)
        if error:
            logger.error("%s", text)
        box = QMessageBox(
            QMessageBox.Icon.Warning if error else QMessageBox.Icon.Information,
            title, text, QMessageBox.StandardButton.Ok, self.parent,
        )
        box.setObjectName(name)
        box.open()
        return box
