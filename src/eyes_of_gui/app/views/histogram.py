"""A histogram of each sensor's pixel values, a small dockable plot (GUI thread).

One bin per raw value of the sensor's range (64 for the 6-bit ADNS-2610), left and right
sensor as two step curves: whether the exposure uses the range, clips at either end or sits in
a few levels. ``tick`` (the display timer's) redraws it from the frames on screen when a new
one was shown, at most ``MAX_RATE_HZ`` times a second and only while it is in sight.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QVBoxLayout, QWidget

from eyes_of_gui.app.model.snapshot import DisplaySnapshot
from eyes_of_gui.app.views.frame_view import FrameView
from eyes_of_gui.app.views.live_view import for_live_data
from eyes_of_gui.app.views.plot_legend import legend_below

MAX_RATE_HZ = 10.0
SIDE_COLOURS = {"left": (66, 135, 245), "right": (245, 150, 40)}

Pixels = Callable[[], tuple[np.ndarray | None, np.ndarray | None, int]]
"""The left and right frames on screen (None: none yet) and the sensor's bits."""


def views_pixels(left: FrameView, right: FrameView) -> Pixels:
    """The frames two views show, and their sensor's bits (from the views' levels)."""
    return lambda: (left.pixels, right.pixels, int(left.levels[1]).bit_length())


def counts(pixels: np.ndarray, bins: int) -> np.ndarray:
    """Pixels per raw value 0..bins-1 (a value beyond the range counts in the top bin)."""
    return np.bincount(np.minimum(pixels.ravel(), bins - 1), minlength=bins)


class PixelHistogram(QWidget):
    """``histogramPlot`` with a ``left`` and a ``right`` curve; ``counts_shown`` holds the
    last counts drawn."""

    def __init__(self, pixels: Pixels, parent: QWidget | None = None,
                 clock_s: Callable[[], float] = time.monotonic) -> None:
        super().__init__(parent)
        self.setObjectName("pixelHistogram")
        self._pixels = pixels
        self._clock_s = clock_s
        self._due_s = 0.0
        self._dirty = True
        self.redraws = 0
        self.counts_shown: dict[str, np.ndarray] = {}

        self.plot = for_live_data(pg.PlotWidget(title="Pixel values"))
        self.plot.setObjectName("histogramPlot")
        self.plot.setMinimumSize(160, 140)
        item = self.plot.getPlotItem()
        item.setLabel("bottom", "raw value")
        item.setLabel("left", "pixels")
        item.showGrid(x=True, y=True, alpha=0.25)
        item.setMouseEnabled(x=False, y=False)
        item.hideButtons()
        legend_below(item, 2)
        self.curves = {
            side: item.plot([0.0], [], stepMode="center", name=f"{side} sensor",
                            pen=pg.mkPen(colour, width=1))
            for side, colour in SIDE_COLOURS.items()
        }
        self._bins = 0
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.plot)

    def show_snapshot(self, snapshot: DisplaySnapshot) -> None:
        """The display's tick (its panel reads the snapshot): redraw when due after a new
        frame was shown."""
        if snapshot.new_frame:
            self.frame_shown()
        self.tick()

    def frame_shown(self, *_: object) -> None:
        """A new frame is on screen: redraw on a coming tick."""
        self._dirty = True

    def on_screen(self) -> bool:
        return self.isVisible() and not self.visibleRegion().isEmpty()

    def tick(self, force: bool = False) -> bool:
        """Redraw if a new frame was shown, it is in sight and it is due; whether it did."""
        if not self._dirty:
            return False
        now_s = self._clock_s()
        if not force and (now_s < self._due_s or not self.on_screen()):
            return False
        self._due_s = now_s + 0.9 / MAX_RATE_HZ
        left, right, bits = self._pixels()
        bins = 1 << bits
        if bins != self._bins:
            self._bins = bins
            item = self.plot.getPlotItem()
            item.setXRange(0, bins, padding=0.02)
            item.setTitle(f"Pixel values (0..{bins - 1})")
        edges = np.arange(bins + 1, dtype=float)
        top = 1
        for side, pixels in (("left", left), ("right", right)):
            if pixels is None:
                self.curves[side].setData([0.0], [])
                self.counts_shown.pop(side, None)
                continue
            hist = counts(pixels, bins)
            self.counts_shown[side] = hist
            self.curves[side].setData(edges, hist)
            top = max(top, int(hist.max()), 1)
        self.plot.getPlotItem().setYRange(0, top * 1.05, padding=0)
        self._dirty = False
        self.redraws += 1
        return True
