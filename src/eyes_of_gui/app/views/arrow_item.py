"""A vector arrow (shaft and head) drawn over a frame view, in sensor-pixel coordinates.

pyqtgraph's ``ArrowItem`` is only a head, so this item draws both parts as one path. It lives in
the frame view's data coordinates (one unit = one sensor pixel) so it scales with the image; the
pens are cosmetic, so lines stay a fixed number of screen pixels wide at any zoom. A dark outline
keeps the colour visible over white pixels. Runs on the GUI thread.
"""

from __future__ import annotations

import math

from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QPainter, QPainterPath, QPen, QPolygonF
from PySide6.QtWidgets import QGraphicsItem, QStyleOptionGraphicsItem, QWidget

# A vector shorter than this (in sensor pixels on screen) is drawn as a dot: a zero correction
# is a real value and must stay distinguishable from "no estimate".
_MIN_LENGTH_PX = 0.05


class VectorArrow(QGraphicsItem):
    """Arrow from ``origin`` to ``origin + vector`` (both in sensor pixels, y down)."""

    def __init__(self, color: QColor, width_px: float = 3.0) -> None:
        super().__init__()
        self._color = QColor(color)
        self._pen = QPen(self._color, width_px)
        self._pen.setCosmetic(True)
        self._pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        self._pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        self._outline = QPen(QColor(0, 0, 0, 200), width_px + 2.5)
        self._outline.setCosmetic(True)
        self._outline.setCapStyle(Qt.PenCapStyle.RoundCap)
        self._outline.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        self._shaft = QPainterPath()
        self._head = QPolygonF()
        self._dot_radius = 0.0
        self._origin = QPointF(0.0, 0.0)
        self._vector = (0.0, 0.0)
        self._cut = False
        self._bounds = QRectF()
        self.setZValue(10)

    @property
    def color(self) -> QColor:
        return QColor(self._color)

    @property
    def vector(self) -> tuple[float, float]:
        """The (dx, dy) currently drawn, in sensor pixels after scaling."""
        return self._vector

    @property
    def tip(self) -> QPointF:
        return QPointF(self._origin.x() + self._vector[0], self._origin.y() + self._vector[1])

    @property
    def cut(self) -> bool:
        """Whether the arrow is shorter than its vector (cut at the view's edge): its shaft is
        drawn dashed."""
        return self._cut

    def set_vector(self, origin: QPointF, dx: float, dy: float, cut: bool = False) -> None:
        """Redraw only when something changed, so an unchanged arrow costs nothing per tick.
        ``cut``: the vector was shortened to stay in sight (the head keeps its direction)."""
        if (origin, (dx, dy), cut) == (self._origin, self._vector, self._cut):
            return
        self.prepareGeometryChange()
        self._cut = cut
        self._pen.setStyle(Qt.PenStyle.DashLine if cut else Qt.PenStyle.SolidLine)
        self._origin = QPointF(origin)
        self._vector = (float(dx), float(dy))
        length = math.hypot(dx, dy)
        self._shaft = QPainterPath()
        self._head = QPolygonF()
        if length < _MIN_LENGTH_PX:
            self._dot_radius = 0.35
            self._bounds = QRectF(origin.x() - 0.5, origin.y() - 0.5, 1.0, 1.0)
        else:
            self._dot_radius = 0.0
            ux, uy = dx / length, dy / length
            head_len = min(max(0.35 * length, 0.5), 2.0)
            head_half = 0.55 * head_len
            tip = QPointF(origin.x() + dx, origin.y() + dy)
            base = QPointF(tip.x() - ux * head_len, tip.y() - uy * head_len)
            self._shaft.moveTo(origin)
            self._shaft.lineTo(base)
            self._head = QPolygonF(
                [
                    tip,
                    QPointF(base.x() - uy * head_half, base.y() + ux * head_half),
                    QPointF(base.x() + uy * head_half, base.y() - ux * head_half),
                ]
            )
            self._bounds = self._shaft.boundingRect().united(self._head.boundingRect())
            self._bounds.adjust(-0.5, -0.5, 0.5, 0.5)
        self.update()

    def boundingRect(self) -> QRectF:  # noqa: N802 (Qt override)
        return self._bounds

    def paint(
        self,
        painter: QPainter,
        option: QStyleOptionGraphicsItem,
        widget: QWidget | None = None,
    ) -> None:
        painter.setRenderHint(QPainter.RenderHint.Antialiasing, True)
        for pen in (self._outline, self._pen):
            painter.setPen(pen)
            if self._dot_radius > 0.0:
                painter.setBrush(QBrush(pen.color()))
                painter.drawEllipse(self._origin, self._dot_radius, self._dot_radius)
                continue
            painter.setBrush(Qt.BrushStyle.NoBrush)
            painter.drawPath(self._shaft)
            painter.setBrush(QBrush(pen.color()))
            painter.drawPolygon(self._head)
