"""The graphics view under a frame view: a plain Qt scene in sensor-pixel coordinates (GUI thread).

One scene unit is one sensor pixel, (0, 0) the top-left corner of pixel (row 0, col 0), y down as
on the sensor; the whole frame is fitted into the view, aspect kept, centred, and the view scales
with the window. The mouse wheel zooms in and out about the pixel under the pointer (1x, the
whole frame, to ``MAX_ZOOM``), a drag moves a zoomed frame, a double click fits it again. Nothing
here runs Python on a repaint but the items' own ``paint`` (pyqtgraph's view box, which this
replaces, did).
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QPoint, QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QMouseEvent, QResizeEvent, QWheelEvent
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
MAX_ZOOM = 8.0
ZOOM_STEP = 1.25
"""One wheel notch zooms by this factor."""


class FrameCanvas(QGraphicsView):
    """Shows ``frame_rect`` of its scene, aspect kept; reports the mouse in scene coordinates."""

    mouse_moved = Signal(QPointF)
    mouse_left = Signal()
    zoom_changed = Signal(float)
    view_changed = Signal()
    """What of the scene is in sight changed (zoom, drag, resize): overlays kept in sight
    (the scale bar, arrows cut at the edge) are placed again."""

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
        self._zoom = 1.0
        self._centre: QPointF | None = None
        """The scene point in the middle of the view while zoomed (None: the frame's centre)."""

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
        if self._zoom > 1.0 and event.buttons() & Qt.MouseButton.LeftButton:
            self._centre = self.mapToScene(self.viewport().rect().center())  # dragged
            self.view_changed.emit()

    def leaveEvent(self, event: QEvent) -> None:  # noqa: N802 (Qt override)
        self.mouse_left.emit()
        super().leaveEvent(event)

    def wheelEvent(self, event: QWheelEvent) -> None:  # noqa: N802 (Qt override)
        notches = event.angleDelta().y() / 120.0
        if notches:
            self.zoom_by(ZOOM_STEP ** notches, event.position().toPoint())
        event.accept()

    def mouseDoubleClickEvent(self, event: QMouseEvent) -> None:  # noqa: N802 (Qt override)
        self.set_zoom(1.0)
        event.accept()

    @property
    def zoom(self) -> float:
        """How many times the whole frame's fit the view is magnified (1: the whole frame)."""
        return self._zoom

    def zoom_by(self, factor: float, at: QPoint | None = None) -> None:
        """Zoom by ``factor`` keeping the scene point under ``at`` (view pixels; default the
        middle) where it is."""
        at = self.viewport().rect().center() if at is None else at
        before = self.mapToScene(at)
        self.set_zoom(self._zoom * factor)
        if self._zoom > 1.0:
            moved = self.mapToScene(at) - before
            self._centre = self.mapToScene(self.viewport().rect().center()) - moved
            self._fit()

    def set_zoom(self, zoom: float) -> None:
        zoom = min(max(zoom, 1.0), MAX_ZOOM)
        if zoom == self._zoom:
            return
        if zoom == 1.0:
            self._centre = None
        elif self._centre is None:
            self._centre = self._frame_rect.center()
        self._zoom = zoom
        self.setDragMode(QGraphicsView.DragMode.ScrollHandDrag if zoom > 1.0
                         else QGraphicsView.DragMode.NoDrag)
        self._fit()
        self.zoom_changed.emit(zoom)

    def _fit(self) -> None:
        self.fitInView(self._frame_rect, Qt.AspectRatioMode.KeepAspectRatio)
        if self._zoom > 1.0:
            self.scale(self._zoom, self._zoom)
            self.centerOn(self._centre or self._frame_rect.center())
        self.view_changed.emit()

    def visible_frame_rect(self) -> QRectF:
        """The part of the frame in sight, in scene units (sensor pixels)."""
        seen = self.mapToScene(self.viewport().rect()).boundingRect()
        part = seen.intersected(self._frame_rect)
        return part if not part.isEmpty() else QRectF(self._frame_rect)

    def visible_rect(self) -> QRectF:
        """All that is in sight, the margins beside the frame too, in scene units."""
        return self.mapToScene(self.viewport().rect()).boundingRect()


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
