"""Plot items drawn by Qt alone, for the live plots (GUI thread).

pyqtgraph's ``PlotCurveItem`` and ``ScatterPlotItem`` run Python on every repaint (their
``boundingRect`` rescans the data). These items hand Qt a ready ``QPainterPath`` or a marker, so
a repaint never enters Python; they keep the part of pyqtgraph's interface the app and the
legend use (``setData``, ``getData``, ``name``, ``opts``).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QRectF
from PySide6.QtGui import QColor, QPainterPath, QPen
from PySide6.QtWidgets import QGraphicsEllipseItem, QGraphicsItem, QGraphicsPathItem

HEAD_SIZE_PX = 8.0


class PathCurve(QGraphicsPathItem):
    """A polyline through (x, y) with a gap at every NaN, one screen pixel wide."""

    def __init__(self, colour: tuple[int, int, int], name: str | None = None) -> None:
        super().__init__()
        # Width 0 is Qt's one-pixel cosmetic pen: the bounding rect is then the path's control
        # points, where any other width strokes the whole path to find it.
        pen = QPen(QColor(*colour))
        pen.setWidth(0)
        pen.setCosmetic(True)
        self.setPen(pen)
        self._name = name
        self._x = np.empty(0)
        self._y = np.empty(0)
        self.opts = {"pen": pen}
        """What pyqtgraph's legend reads to draw this curve's sample."""

    def name(self) -> str | None:
        return self._name

    def setData(self, x, y) -> None:  # noqa: N802 (pyqtgraph's name)
        self._x = np.asarray(x, dtype=np.float64)
        self._y = np.asarray(y, dtype=np.float64)
        if self._x.size == 0:
            self.setPath(QPainterPath())
        else:
            self.setPath(pg.arrayToQPath(self._x, self._y, connect="finite"))

    def getData(self) -> tuple[np.ndarray, np.ndarray]:  # noqa: N802 (pyqtgraph's name)
        return self._x, self._y


class HeadMarker(QGraphicsEllipseItem):
    """A filled dot of fixed screen size at one data point (hidden without one)."""

    def __init__(self, colour: tuple[int, int, int], size_px: float = HEAD_SIZE_PX) -> None:
        half = size_px / 2.0
        super().__init__(QRectF(-half, -half, size_px, size_px))
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        self.setBrush(QColor(*colour))
        outline = QPen(QColor(200, 200, 200))
        outline.setWidth(0)
        self.setPen(outline)
        self.setZValue(10)
        self.setVisible(False)
        self._point: tuple[float, float] | None = None

    def setData(self, x, y) -> None:  # noqa: N802 (pyqtgraph's name)
        """Put the dot at the first point of ``x``, ``y``; empty data hides it."""
        if len(x) == 0:
            self._point = None
            self.setVisible(False)
            return
        self._point = (float(x[0]), float(y[0]))
        self.setPos(*self._point)
        self.setVisible(True)

    def getData(self) -> tuple[np.ndarray, np.ndarray]:  # noqa: N802 (pyqtgraph's name)
        if self._point is None:
            return np.empty(0), np.empty(0)
        return np.array([self._point[0]]), np.array([self._point[1]])
