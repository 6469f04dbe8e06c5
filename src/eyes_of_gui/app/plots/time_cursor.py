"""One time cursor across the time plots, with the values under it (GUI thread).

As PlotJuggler's: the pointer over any time plot puts a vertical line at that moment of the
device's clock on every time plot (each counts back from its own newest sample, so the line
sits at the same device time, not the same x), and each plot says its values there, from its
nearest sample. Leaving the plots takes the cursor away (``hide``, called by the plots).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF

from eyes_of_gui.app.plots.plot_data import PLOT_COLUMNS, values_at

CURSOR_COLOUR = (150, 150, 150)


class TimeCursor:
    """The cursor over ``widgets`` (name -> time plot), reading their rows through ``rows`` and
    each plot's newest device time through ``newest``."""

    def __init__(self, widgets: dict[str, pg.PlotWidget],
                 rows: Callable[[str], np.ndarray],
                 newest: Callable[[str], float | None]) -> None:
        self._widgets, self._rows, self._newest = widgets, rows, newest
        self.t_device_s: float | None = None
        self.lines: dict[str, pg.InfiniteLine] = {}
        self.labels: dict[str, pg.TextItem] = {}
        for name, widget in widgets.items():
            plot = widget.getPlotItem()
            line = pg.InfiniteLine(angle=90, movable=False, pen=pg.mkPen(CURSOR_COLOUR))
            label = pg.TextItem(anchor=(0, 0), color=CURSOR_COLOUR)
            for item in (line, label):
                item.setVisible(False)
                item.setZValue(50)
                plot.addItem(item, ignoreBounds=True)
            self.lines[name], self.labels[name] = line, label
            widget.scene().sigMouseMoved.connect(
                lambda pos, n=name: self._moved(n, pos))

    def _moved(self, name: str, scene_pos: QPointF) -> None:
        plot = self._widgets[name].getPlotItem()
        newest = self._newest(name)
        if newest is None or not plot.vb.sceneBoundingRect().contains(scene_pos):
            return
        self.show_at(float(plot.vb.mapSceneToView(scene_pos).x()) + newest)

    def show_at(self, t_device_s: float) -> None:
        """Put the cursor at ``t_device_s`` on every time plot, with the values there."""
        self.t_device_s = t_device_s
        self.refresh()

    def hide(self) -> None:
        self.t_device_s = None
        for item in (*self.lines.values(), *self.labels.values()):
            item.setVisible(False)

    def text(self, name: str) -> str:
        return self.labels[name].toPlainText() if self.labels[name].isVisible() else ""

    def refresh(self) -> None:
        """Place the cursor again (the plots moved on: their newest sample changed)."""
        if self.t_device_s is None:
            return
        for name, widget in self._widgets.items():
            newest = self._newest(name)
            found = (values_at(self._rows(name), PLOT_COLUMNS[name], self.t_device_s)
                     if newest is not None else None)
            line, label = self.lines[name], self.labels[name]
            if found is None or newest is None:
                line.setVisible(False)
                label.setVisible(False)
                continue
            x = self.t_device_s - newest
            line.setPos(x)
            t, *values = found
            words = [f"{n.rsplit('_', 1)[0]} {v:+.3f}" for n, v in
                     zip(PLOT_COLUMNS[name].names, values, strict=True) if np.isfinite(v)]
            label.setText(f"{t - newest:+.2f} s  " + "  ".join(words))
            top = widget.getPlotItem().vb.viewRange()[1][1]
            label.setPos(x, top)
            line.setVisible(True)
            label.setVisible(True)
