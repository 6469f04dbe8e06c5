"""A panel's row of buttons that never widens the window: a tool bar, whose buttons that don't
fit go behind its "»" (GUI thread).

A panel beside another on a small screen (the parameters beside the console at 1024x600) would
otherwise ask for the width of all its buttons, and the window's minimum would grow past the
screen.
"""

from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QToolBar, QWidget


def button_bar(name: str, *groups: Iterable[QWidget]) -> QToolBar:
    """The ``groups`` of widgets in one row named ``name``, a separator between groups, those
    that don't fit behind the bar's "»"."""
    bar = QToolBar(objectName=name, movable=False, floatable=False)
    bar.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextOnly)
    bar.setContentsMargins(0, 0, 0, 0)
    for i, widgets in enumerate(groups):
        if i:
            bar.addSeparator()
        for widget in widgets:
            bar.addWidget(widget)
    return bar
