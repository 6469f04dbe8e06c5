"""The graphics view under a frame view: a plain Qt scene in sensor-pixel coordinates (GUI thread).

One scene unit is one sensor pixel, (0, 0) the top-left corner of pixel (row 0, col 0), y down as
on the sensor; the whole frame is fitted into the view, aspect kept, centred. Nothing here runs
Python on a repaint but the items' own ``paint`` (pyqtgraph's view box, which this replaces, did).
"""

from __future__ import annotations

from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QMouseEvent, QResizeEvent
from PySide6.QtWidgets import (
    QFrame,
    QGraphicsItem,
    QGraphicsRectItem,
    QGraphicsScene,
    QGraphicsSimpleTextItem,
    QGraphicsView,
    QWidget,
)

from eyes_of_gui.app.views.live_view import for_live_data

CAPTION_PADDING_PX = 4.0


class FrameCanvas(QGraphicsView):
    """Shows ``frame_rect`` of its scene, aspect kept; reports the mouse in scene coordinates."""

    mouse_moved = Signal(QPointF)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setScene(QGraphicsScene(self))
        for_live_data(self)
        self.setFrameShape(QFrame.Shape.NoFrame)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setMouseTracking(True)
        self.setBackgroundBrush(QColor(0, 0, 0))
        self._frame_rect = QRectF(0.0, 0.0, 1.0, 1.0)

    def set_frame_rect(self, rect: QRectF) -> None:
        """The scene rectangle to show whole (the sensor's pixels)."""
        self._frame_rect = QRectF(rect)
        self.scene().setSceneRect(self._frame_rect)
        self._fit()

    def set_background(self, colour: QColor) -> None:
        self.setBackgroundBrush(QBrush(colour))

    def resizeEvent(self, event: QResizeEvent) -> None:  # noqa: N802 (Qt override)
        super().resizeEvent(event)
        self._fit()

    def mouseMoveEvent(self, event: QMouseEvent) -> None:  # noqa: N802 (Qt override)
        self.mouse_moved.emit(self.mapToScene(event.position().toPoint()))
        super().mouseMoveEvent(event)

    def _fit(self) -> None:
        self.fitInView(self._frame_rect, Qt.AspectRatioMode.KeepAspectRatio)


class Caption(QGraphicsRectItem):
    """A line of text of fixed screen size centred on a scene point, on an optional fill."""

    def __init__(self, text: str, colour: QColor, fill: QColor | None = None) -> None:
        super().__init__()
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        self.setPen(Qt.PenStyle.NoPen)
        self.setBrush(QBrush(fill) if fill is not None else QBrush(Qt.BrushStyle.NoBrush))
        self._text = QGraphicsSimpleTextItem(self)
        self._text.setBrush(QBrush(colour))
        self.setText(text)

    def text(self) -> str:
        return self._text.text()

    def setText(self, text: str) -> None:  # noqa: N802 (Qt's name)
        if text == self._text.text():
            return
        self._text.setText(text)
        bounds = self._text.boundingRect()
        pad = CAPTION_PADDING_PX
        width, height = bounds.width() + 2 * pad, bounds.height() + 2 * pad
        self.setRect(QRectF(-width / 2.0, -height / 2.0, width, height))
        self._text.setPos(-bounds.width() / 2.0, -bounds.height() / 2.0)
