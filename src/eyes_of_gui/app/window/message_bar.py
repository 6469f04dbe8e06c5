"""The window's status bar: a message longer than its room ends in "…" at a word's end, the
whole of it in the tooltip (GUI thread).

QStatusBar draws a long message cut mid-word under the indicators at its right; this one draws
the words that fit before the first of them. ``currentMessage`` stays the whole text.
"""

from __future__ import annotations

from PySide6.QtCore import QRect, Qt
from PySide6.QtGui import QPainter, QPaintEvent
from PySide6.QtWidgets import QStatusBar, QStyle, QStyleOption, QWidget

from eyes_of_gui.app.views.elided_label import word_elided

MESSAGE_MARGIN_PX = 6


class MessageBar(QStatusBar):
    """A status bar whose temporary messages are cut at words, before its permanent widgets."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("statusBar")
        self.messageChanged.connect(self._message_changed)

    def message_rect(self) -> QRect:
        """Where the message is drawn: from the left to the first permanent widget."""
        right = self.width()
        for child in self.findChildren(QWidget, options=Qt.FindChildOption.FindDirectChildrenOnly):
            if child.isVisible() and child.x() > 0:
                right = min(right, child.x())
        return QRect(MESSAGE_MARGIN_PX, 0, max(right - 2 * MESSAGE_MARGIN_PX, 0), self.height())

    def shown_message(self) -> str:
        """The message as drawn (cut at a word's end when it doesn't fit)."""
        return word_elided(self.currentMessage(), self.fontMetrics(), self.message_rect().width())

    def _message_changed(self, text: str) -> None:
        self.setToolTip(text if text and self.shown_message() != text else "")

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 (Qt override)
        if not self.currentMessage():
            super().paintEvent(event)
            return
        painter = QPainter(self)
        option = QStyleOption()
        option.initFrom(self)
        self.style().drawPrimitive(QStyle.PrimitiveElement.PE_PanelStatusBar, option, painter,
                                   self)
        painter.setPen(self.palette().windowText().color())
        painter.drawText(self.message_rect(),
                         int(Qt.AlignmentFlag.AlignLeading | Qt.AlignmentFlag.AlignVCenter
                             | Qt.TextFlag.TextSingleLine), self.shown_message())
