"""One sensor's frame, pixel-exact, with the flow (red) and correction (green) arrows (GUI thread).

Sections (1) and (2) of the paper's interface: nearest-neighbour scaling, grey levels fixed to
the sensor's range, row 0 at the top; arrows from the centre, times a gain the scale bar shows;
an estimate the device marks invalid hides its arrow and says why. The view scales with the
window and zooms with the mouse wheel (``FrameCanvas``); its context menu zooms too and holds
what the window adds (``add_context_actions``: saving the frames).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QAction, QColor, QFont, QFontDatabase, QPen, QTransform
from PySide6.QtWidgets import (
    QGraphicsItem,
    QGraphicsLineItem,
    QGraphicsSimpleTextItem,
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.views.arrow_item import VectorArrow
from eyes_of_gui.app.views.frame_canvas import Caption, FrameCanvas
from eyes_of_gui.app.views.pixel_image import PixelImageItem, colour_table

logger = logging.getLogger(__name__)

FLOW_COLOR = QColor(235, 45, 45)
CORRECTION_COLOR = QColor(40, 215, 70)
FALSE_COLOUR_MAP = "cividis"
DEFAULT_ARROW_GAIN = 8.0
HOVER_HINT = "hover a pixel"


class FrameView(QWidget):
    """A titled, aspect-locked view of one sensor frame with its overlays and a hover readout."""

    def __init__(self, name: str, title: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName(f"{name}FrameView")
        self._shape = (18, 18)
        self._levels = (0, 63)
        self._gain = DEFAULT_ARROW_GAIN
        self._overlay = {"flow": True, "correction": True, "scale": True}
        self._flow: tuple[float, float] | None = None
        self._flow_invalid: str | None = None
        self._correction: tuple[float, float] | None = None
        self._pixels: np.ndarray | None = None

        mono = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.title_label = QLabel(title)
        self.title_label.setObjectName(f"{name}TitleLabel")
        bold = QFont(self.title_label.font())
        bold.setBold(True)
        self.title_label.setFont(bold)

        self.graphics = FrameCanvas()
        self.graphics.setObjectName(f"{name}Graphics")
        self.graphics.setMinimumSize(180, 180)
        scene = self.graphics.scene()
        self.image_item = PixelImageItem()
        scene.addItem(self.image_item)

        self.flow_arrow = VectorArrow(FLOW_COLOR)
        self.correction_arrow = VectorArrow(CORRECTION_COLOR)
        scene.addItem(self.correction_arrow)
        scene.addItem(self.flow_arrow)
        self.flow_arrow.setVisible(False)
        self.correction_arrow.setVisible(False)

        self.invalid_text = Caption("", QColor(255, 255, 255), fill=QColor(150, 20, 20, 210))
        self.invalid_text.setZValue(20)
        self.invalid_text.setVisible(False)
        scene.addItem(self.invalid_text)

        self.waiting_text = Caption("no frame yet", QColor(200, 200, 200))
        scene.addItem(self.waiting_text)
        # A frame that is no longer the device's current view says so, and since when (its
        # pixels are left as they were: the view stays pixel-exact).
        self.stale_text = Caption("", QColor(255, 255, 255), fill=QColor(90, 90, 90, 220))
        self.stale_text.setZValue(21)
        self.stale_text.setVisible(False)
        scene.addItem(self.stale_text)
        self._stale_since: str | None = None

        scale_pen = QPen(QColor(255, 255, 255), 2.0)
        scale_pen.setCosmetic(True)
        self.scale_bar = QGraphicsLineItem()
        self.scale_bar.setPen(scale_pen)
        self.scale_bar.setZValue(15)
        scene.addItem(self.scale_bar)
        # Drawn from a cache: each new frame repaints the view, the label rarely changes.
        self.scale_text = QGraphicsSimpleTextItem("1 px")
        self.scale_text.setBrush(QColor(255, 255, 255))
        self.scale_text.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        self.scale_text.setZValue(15)
        self.scale_text.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        scene.addItem(self.scale_text)

        self.hover_label = QLabel(
            HOVER_HINT, objectName=f"{name}HoverLabel", font=mono,
            toolTip="Row, column and raw value of the pixel under the mouse")
        # Its text never sizes it (a hover widened a maximised 1024 px window to 1037 px, and
        # left the two views different sizes): it takes the width the view gives it.
        self.hover_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.hover_label.setMinimumWidth(
            self.hover_label.fontMetrics().horizontalAdvance(HOVER_HINT) + 4)
        self.zoom_label = QLabel(
            "", objectName=f"{name}ZoomLabel", font=mono,
            toolTip="Zoom: the mouse wheel over the frame; drag to move, double-click to fit")
        metrics = self.zoom_label.fontMetrics()
        # Fixed sizes: a new text never asks the window for a new layout.
        self.zoom_label.setFixedSize(metrics.horizontalAdvance("zoom 8.0×") + 4,
                                     metrics.lineSpacing() + 2)
        self.zoom_label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)

        self.zoom_in_action = QAction("Zoom &in", self, objectName=f"{name}ZoomInAction")
        self.zoom_out_action = QAction("Zoom &out", self, objectName=f"{name}ZoomOutAction")
        self.fit_action = QAction("&Fit the whole frame", self, objectName=f"{name}FitAction")
        self.zoom_in_action.triggered.connect(lambda: self.graphics.zoom_by(2.0))
        self.zoom_out_action.triggered.connect(lambda: self.graphics.zoom_by(0.5))
        self.fit_action.triggered.connect(lambda: self.graphics.set_zoom(1.0))
        self.graphics.setContextMenuPolicy(Qt.ContextMenuPolicy.ActionsContextMenu)
        separator = QAction(self)
        separator.setSeparator(True)
        self.graphics.addActions([self.zoom_in_action, self.zoom_out_action, self.fit_action,
                                  separator])

        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.setSpacing(2)
        layout.addWidget(self.title_label)
        layout.addWidget(self.graphics, stretch=1)
        below = QHBoxLayout()
        below.setContentsMargins(0, 0, 0, 0)
        below.addWidget(self.hover_label, stretch=1)
        below.addWidget(self.zoom_label)
        layout.addLayout(below)

        self.graphics.mouse_moved.connect(self._on_mouse_moved)
        self.graphics.mouse_left.connect(lambda: self.hover_label.setText(HOVER_HINT))
        self.graphics.zoom_changed.connect(self._on_zoom_changed)
        self.graphics.view_changed.connect(self._on_view_changed)
        self._apply_geometry()
        self._redraw_overlays()
        self.set_false_colour(False)

    # -- configuration -------------------------------------------------------------------------

    @property
    def arrow_gain(self) -> float:
        """Screen length of an arrow, in sensor pixels, per pixel of flow."""
        return self._gain

    def set_arrow_gain(self, gain: float) -> None:
        self._gain = max(float(gain), 0.1)
        self._apply_geometry()
        self._redraw_overlays()

    @property
    def levels(self) -> tuple[int, int]:
        """The raw values shown as black and white (the sensor's full range)."""
        return self._levels

    @property
    def zoom(self) -> float:
        return self.graphics.zoom

    def add_context_actions(self, actions: list[QAction]) -> None:
        """Offer ``actions`` in the view's context menu, after the zoom entries."""
        self.graphics.addActions(actions)

    def colour_table(self) -> np.ndarray:
        """The ARGB32 colour of each raw value 0..255 as the view shows it (levels, grey or
        false colour)."""
        return colour_table(self._levels, self.image_item.colour_map)

    def set_sensor_range(self, bits: int) -> None:
        """Fix grey levels to the sensor's full scale (0..63 for the 6-bit ADNS-2610)."""
        self._levels = (0, (1 << int(bits)) - 1)
        if self._pixels is not None:
            self.image_item.set_levels(self._levels)

    def set_false_colour(self, enabled: bool) -> None:
        if enabled:
            self.image_item.set_colour_map(pg.colormap.get(FALSE_COLOUR_MAP))
        else:
            self.image_item.set_colour_map(None)

    def set_overlay_visible(self, overlay: str, visible: bool) -> None:
        """Show or hide one overlay: ``"flow"``, ``"correction"`` or ``"scale"``."""
        if overlay not in self._overlay:
            raise ValueError(f"unknown overlay {overlay!r}")
        self._overlay[overlay] = bool(visible)
        self._redraw_overlays()

    def set_background(self, color: QColor) -> None:
        self.graphics.set_background(color)

    # -- data ----------------------------------------------------------------------------------

    @property
    def pixels(self) -> np.ndarray | None:
        """The frame currently shown, (rows, cols) as received."""
        return self._pixels

    def show_frame(self, pixels: np.ndarray) -> None:
        """Display ``pixels`` ((H, W) uint8, row-major) with fixed levels (no min/max scan)."""
        if pixels.shape != self._shape:
            self._shape = (int(pixels.shape[0]), int(pixels.shape[1]))
            self._apply_geometry()
        first = self._pixels is None
        self._pixels = pixels
        self.image_item.set_image(pixels, levels=self._levels)
        if first:
            self.waiting_text.setVisible(False)
            self._redraw_overlays()

    def show_flow(self, dx_px: float, dy_px: float) -> None:
        self._flow = (float(dx_px), float(dy_px))
        self._flow_invalid = None
        self._redraw_overlays()

    def show_flow_invalid(self, reason: str) -> None:
        self._flow = None
        self._flow_invalid = reason
        self._redraw_overlays()

    def show_correction(self, dx_px: float, dy_px: float) -> None:
        self._correction = (float(dx_px), float(dy_px))
        self._redraw_overlays()

    def clear_vectors(self) -> None:
        """Flow is off: no arrow and no verdict."""
        self._flow = None
        self._flow_invalid = None
        self._correction = None
        self._redraw_overlays()

    @property
    def stale_since(self) -> str | None:
        """Since when the frame shown is no longer current (``HH:MM:SS``), or None."""
        return self._stale_since

    def set_stale(self, since: str | None) -> None:
        """Mark the frame shown as no longer current (``since``: when it came) or current again
        (None). An empty view has nothing to mark."""
        since = since if self._pixels is not None else None
        if since == self._stale_since:
            return
        self._stale_since = since
        if since is not None:
            self.stale_text.setText(f"stale: last frame at {since}")
        self.stale_text.setVisible(since is not None)

    def clear(self) -> None:
        self.set_stale(None)
        self._pixels = None
        self.clear_vectors()
        self.image_item.clear()
        self.waiting_text.setVisible(True)

    @property
    def invalid_reason(self) -> str | None:
        """The reason shown over the view when the estimate is invalid, else None."""
        return self._flow_invalid if self.invalid_text.isVisible() else None

    def hover_text(self, row: int, col: int) -> str:
        """The readout for a pixel: coordinates and raw value, or why there is none."""
        rows, cols = self._shape
        if not (0 <= row < rows and 0 <= col < cols):
            return "outside the frame"
        if self._pixels is None:
            return f"row {row:2d}, col {col:2d}: no frame"
        return f"row {row:2d}, col {col:2d} = {int(self._pixels[row, col]):3d}"

    # -- internals -----------------------------------------------------------------------------

    def _centre(self) -> QPointF:
        rows, cols = self._shape
        return QPointF(cols / 2.0, rows / 2.0)

    def _apply_geometry(self) -> None:
        rows, cols = self._shape
        self.graphics.set_frame_rect(QRectF(0, 0, cols, rows))
        centre = self._centre()
        # Above the centre, so the correction arrow (still meaningful) stays visible.
        self.invalid_text.setPos(QPointF(centre.x(), rows * 0.22))
        self.waiting_text.setPos(centre)
        self.stale_text.setPos(QPointF(centre.x(), rows * 0.78))
        self._place_scale_bar()

    def _place_scale_bar(self) -> None:
        """The scale bar at the bottom left of the part of the frame in sight (zoomed too),
        as long as one pixel of flow or, when that is wider than what is in sight, a part of
        it that says which."""
        seen = self.graphics.visible_frame_rect()
        margin = seen.width() / 18.0
        y = seen.bottom() - margin
        length = min(self._gain, seen.width() - 2.0 * margin)
        self.scale_bar.setLine(seen.left() + margin, y, seen.left() + margin + length, y)
        self.scale_text.setPos(seen.left() + margin, y - 0.2 * margin)
        label = "1 px" if length == self._gain else f"{length / self._gain:.2g} px"
        self.scale_text.setText(f"{label} flow")
        # Anchored at its bottom left corner, in screen pixels.
        height = self.scale_text.boundingRect().height()
        self.scale_text.setTransform(QTransform.fromTranslate(0.0, -height))

    def _in_sight(self, dx: float, dy: float) -> tuple[float, float, bool]:
        """The arrow from the centre, cut where it would leave the view so its head stays in
        sight (its direction readable); whether it was cut."""
        centre = self._centre()
        seen = self.graphics.visible_rect()
        inset = seen.width() / 40.0
        scale = 1.0
        for d, low, high, at in ((dx, seen.left() + inset, seen.right() - inset, centre.x()),
                                 (dy, seen.top() + inset, seen.bottom() - inset, centre.y())):
            if d > 0 and at + d > high:
                scale = min(scale, max(high - at, 0.0) / d)
            elif d < 0 and at + d < low:
                scale = min(scale, max(at - low, 0.0) / -d)
        return dx * scale, dy * scale, scale < 1.0

    def _redraw_overlays(self) -> None:
        centre = self._centre()
        show_flow = self._overlay["flow"] and self._flow is not None
        if show_flow and self._flow is not None:
            dx, dy = self._flow
            self.flow_arrow.set_vector(centre, *self._in_sight(dx * self._gain, dy * self._gain))
        self.flow_arrow.setVisible(show_flow)

        show_invalid = self._overlay["flow"] and self._flow_invalid is not None
        if show_invalid:
            self.invalid_text.setText(f"invalid: {self._flow_invalid}")
        self.invalid_text.setVisible(show_invalid)

        show_corr = self._overlay["correction"] and self._correction is not None
        if show_corr and self._correction is not None:
            self.correction_arrow.set_vector(centre, *self._in_sight(
                self._correction[0] * self._gain, self._correction[1] * self._gain))
        self.correction_arrow.setVisible(show_corr)

        show_scale = self._overlay["scale"] and self._pixels is not None
        self.scale_bar.setVisible(show_scale)
        self.scale_text.setVisible(show_scale)

    def _on_view_changed(self) -> None:
        self._place_scale_bar()
        self._redraw_overlays()

    def _on_zoom_changed(self, zoom: float) -> None:
        self.zoom_label.setText("" if zoom == 1.0 else f"zoom {zoom:.1f}×")

    def _on_mouse_moved(self, scene_pos: QPointF) -> None:
        """Scene coordinates are sensor pixels: (x, y) lies in pixel (floor y, floor x)."""
        self.hover_label.setText(self.hover_text(math.floor(scene_pos.y()),
                                                 math.floor(scene_pos.x())))
