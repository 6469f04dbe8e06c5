"""A one-line label that ends in "…" when it is narrower than its text (GUI thread).

QLabel cuts a line that doesn't fit at the widget's edge, mid-letter, with nothing to say more
was there. ``ElidedLabel`` draws the words that fit followed by "…" (``word_elided``: cut at a
word's end, mid-word only when not even the first word fits), asks its layout for no more
width than that needs, and shows the whole text in its tooltip while any is hidden.
"""

from __future__ import annotations

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QFontMetrics, QPainter, QPaintEvent, QResizeEvent
from PySide6.QtWidgets import QLabel, QWidget

ELLIPSIS = "…"


def word_elided(text: str, metrics: QFontMetrics, width: int) -> str:
    """``text`` if it fits ``width`` pixels, else the words that fit and "…"."""
    if metrics.horizontalAdvance(text) <= width:
        return text
    room = width - metrics.horizontalAdvance(ELLIPSIS)
    cut = text
    while cut:
        end = cut.rstrip().rfind(" ")
        if end <= 0:
            break
        cut = cut[:end].rstrip(" ,;:-·—")
        if metrics.horizontalAdvance(cut) <= room:
            return cut + ELLIPSIS
    return metrics.elidedText(text, Qt.TextElideMode.ElideRight, width)


class ElidedLabel(QLabel):
    """``setText``, ``setToolTip`` as a QLabel's; ``is_elided`` says whether text is hidden."""

    def __init__(self, text: str = "", parent: QWidget | None = None, **kwargs: object) -> None:
        super().__init__(text, parent, **kwargs)
        self._tip = self.toolTip()
        self._update_tip()

    def setText(self, text: str) -> None:  # noqa: N802 (Qt's name)
        super().setText(text)
        self._update_tip()

    def setToolTip(self, tip: str) -> None:  # noqa: N802 (Qt's name)
        self._tip = tip
        self._update_tip()

    def is_elided(self) -> bool:
        return self.fontMetrics().horizontalAdvance(self.text()) > self.contentsRect().width()

    def minimumSizeHint(self) -> QSize:  # noqa: N802 (Qt override)
        return QSize(self.fontMetrics().horizontalAdvance("…") * 4,
                     super().minimumSizeHint().height())

    def resizeEvent(self, event: QResizeEvent) -> None:  # noqa: N802 (Qt override)
        super().resizeEvent(event)
        self._update_tip()

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 (Qt override)
        painter = QPainter(self)
        rect = self.contentsRect()
        text = word_elided(self.text(), self.fontMetrics(), rect.width())
        painter.drawText(rect, int(self.alignment()), text)

    def _update_tip(self) -> None:
        text, tip = self.text(), self._tip
        if self.is_elided() and text and text not in tip:
            tip = f"{text}\n{tip}" if tip else text
        if super().toolTip() != tip:
            super().setToolTip(tip)
