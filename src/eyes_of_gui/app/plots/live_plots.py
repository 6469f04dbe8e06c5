"""Live plots: flow dx and dy over time, attitude over time, and the flow trajectory (GUI thread).

Samples go into ring buffers as the display timer drains them; ``refresh`` redraws, at most
``max_rate_hz`` times a second, the plots that got new samples, on the device's clock as seconds
before each plot's newest sample. Pause freezes the picture, not the recording. The four sit in
one row when each gets the width its axes and title need, else in a 2x2 grid; each keeps the
size its title, axes and legend (under the axes, never over the curves) need, and the grid
scrolls when the dock is smaller than that (a 1024x600 screen).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, Qt, Signal
from PySide6.QtGui import QColor, QFont, QFontMetrics, QResizeEvent
from PySide6.QtWidgets import (
    QDoubleSpinBox,
    QFileDialog,
    QGraphicsItem,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.model.words import counted
from eyes_of_gui.app.plots.plot_data import PLOT_COLUMNS, write_csv
from eyes_of_gui.app.plots.plot_items import HeadMarker, PathCurve
from eyes_of_gui.app.plots.ring_buffer import RingBuffer
from eyes_of_gui.app.plots.series import (
    FDX,
    FDY,
    LDX,
    LDY,
    MAX_POINTS,
    PITCH,
    RDX,
    RDY,
    ROLL,
    YAW,
    RangeKeeper,
    T,
    attitude_rows,
    decimate,
    flow_rows,
)
from eyes_of_gui.app.plots.time_cursor import TimeCursor
from eyes_of_gui.app.theme import ThemeColours, style_plot
from eyes_of_gui.app.views.live_view import for_live_data
from eyes_of_gui.app.views.plot_legend import legend_below
from eyes_of_gui.app.views.scrolling import scrolled
from eyes_of_gui.protocol.messages import Attitude, FlowReport

logger = logging.getLogger(__name__)

CAPACITY = 1 << 17
DEFAULT_WINDOW_S = 20.0
MAX_WINDOW_S = 600.0
DEFAULT_MAX_RATE_HZ = 10.0
ATTITUDE_RATE_HZ = 5.0
"""The attitude plot (100 samples/s) is redrawn 5 times a second: a redraw is dear, and the
gimbal moves slowly (tau ~ 150 ms)."""

SERIES_COLOURS = {
    "left": (66, 135, 245),
    "right": (245, 150, 40),
    "fused": (220, 50, 200),
    "pitch": (230, 60, 60),
    "roll": (60, 190, 80),
    "yaw": (70, 140, 240),
}


MIN_TIME_PLOT_WIDTH_PX = 150
MIN_DATA_HEIGHT_PX = 60
"""Height of the curves' own area at least, under the title and over the axis and legend."""
RELAYOUT_HYSTERESIS_PX = 24
"""Back to one row only this much past the width it needs, so tick labels that change width
with the data don't flip the layout to and fro."""
class LivePlots(QWidget):
    """Four plots fed from ring buffers, with ``pausePlotsButton`` and ``plotWindowSpin``."""

    paused_changed = Signal(bool)
    message = Signal(str)
    """What became of a save from a plot's menu, for the status bar."""

    def __init__(self, parent: QWidget | None = None, max_rate_hz: float = DEFAULT_MAX_RATE_HZ):
        super().__init__(parent)
        self.setObjectName("livePlots")
        self.flow = RingBuffer(CAPACITY, 7)
        self.attitude = RingBuffer(CAPACITY, 4)
        self._flow_dirty = False
        self._attitude_dirty = False
        self._last_refresh_s = 0.0
        self._last_attitude_s = 0.0
        # 10 % slack: a caller ticking at exactly the rate must not skip every other tick.
        self._min_interval_s = 0.9 / max_rate_hz
        self._attitude_rate_hz = min(ATTITUDE_RATE_HZ, max_rate_hz)
        self.refresh_count = 0

        # Tool buttons, as wide as their words: the bar fits beside other panels.
        self.pause_button = QToolButton(
            text="Pause", objectName="pausePlotsButton", checkable=True,
            toolTip="Freeze the plots; samples are still recorded (Ctrl+P)")
        self.pause_button.setFixedWidth(self.pause_button.fontMetrics().horizontalAdvance(
            "Resume") + 16)
        self.window_spin = QDoubleSpinBox(
            objectName="plotWindowSpin", decimals=0, minimum=1.0, maximum=MAX_WINDOW_S,
            value=DEFAULT_WINDOW_S, suffix=" s", toolTip="How much history the plots show")
        self.clear_button = QToolButton(text="Clear", objectName="clearPlotsButton",
                                        toolTip="Forget the recorded samples")

        bar = QHBoxLayout()
        bar.addWidget(self.pause_button)
        bar.addWidget(QLabel("window"))
        bar.addWidget(self.window_spin)
        bar.addWidget(self.clear_button)
        bar.addStretch(1)

        # One view per plot, so new attitude samples repaint the attitude plot only.
        self.dx_widget = self._time_plot("flowDxPlot", "Flow dx", "px")
        self.dy_widget = self._time_plot("flowDyPlot", "Flow dy", "px")
        self.attitude_widget = self._time_plot("attitudePlot", "Attitude", "deg")
        self.trajectory_widget = for_live_data(pg.PlotWidget(title="Flow trajectory (fused)"))
        self.trajectory_widget.setObjectName("trajectoryPlot")
        self.dx_plot = self.dx_widget.getPlotItem()
        self.dy_plot = self.dy_widget.getPlotItem()
        self.attitude_plot = self.attitude_widget.getPlotItem()
        self.trajectory_plot = self.trajectory_widget.getPlotItem()
        self.trajectory_plot.setLabel("bottom", "dx", units="px")
        self.trajectory_plot.setLabel("left", "dy (+down)", units="px")
        for name in ("left", "bottom"):
            self.trajectory_plot.getAxis(name).enableAutoSIPrefix(False)
        self.trajectory_plot.disableAutoRange()
        self.trajectory_plot.invertY(True)
        self.trajectory_plot.setAspectLocked(True)
        self.trajectory_plot.showGrid(x=True, y=True, alpha=0.25)
        self.widgets = (self.dx_widget, self.dy_widget, self.attitude_widget,
                        self.trajectory_widget)
        self._ranges = {
            "dx": RangeKeeper(0.25), "dy": RangeKeeper(0.25), "attitude": RangeKeeper(2.0),
            "trajectory_x": RangeKeeper(0.25), "trajectory_y": RangeKeeper(0.25),
        }

        self.curves: dict[str, PathCurve] = {}
        for plot, axis in ((self.dx_plot, "dx"), (self.dy_plot, "dy")):
            legend_below(plot, 3)
            for side in ("left", "right", "fused"):
                self.curves[f"{side}_{axis}"] = self._curve(plot, side, side)
        legend_below(self.attitude_plot, 3)
        for name in ("pitch", "roll", "yaw"):
            self.curves[name] = self._curve(self.attitude_plot, name, name)
        self.curves["trajectory"] = self._curve(self.trajectory_plot, "fused", None)
        self.trajectory_head = HeadMarker(SERIES_COLOURS["fused"])
        self.trajectory_plot.addItem(self.trajectory_head)
        for plot in (self.dx_plot, self.dy_plot, self.attitude_plot, self.trajectory_plot):
            _cache_static_parts(plot)
            _room_for_ticks(plot)

        self._newest: dict[str, float | None] = {"flow": None, "attitude": None}
        """The device time of each buffer's newest sample drawn (x = 0 of its plots)."""
        self.by_name = {widget.objectName(): widget for widget in self.widgets}
        self.cursor = TimeCursor(
            {name: self.by_name[name] for name in ("flowDxPlot", "flowDyPlot", "attitudePlot")},
            self.rows_of, lambda name: self._newest[PLOT_COLUMNS[name].buffer])
        for widget in self.widgets:
            self._add_save_actions(widget)

        self.grid_widget = QWidget(objectName="livePlotsGrid")
        self.grid = QGridLayout(self.grid_widget)
        self.grid.setContentsMargins(0, 0, 0, 0)
        self.grid.setSpacing(2)
        self.columns = 0
        self._least_height: dict[QWidget, int] = {}
        """Each plot's least height: its title, axes and legend, and curves to see."""
        self._arrange(4)
        self.scroll = scrolled(self.grid_widget)
        self.scroll.viewport().installEventFilter(self)
        for widget in self.widgets:
            widget.installEventFilter(self)  # the time cursor goes when the pointer leaves

        self._outer = QVBoxLayout(self)
        self._outer.setContentsMargins(2, 2, 2, 2)
        self._outer.addLayout(bar)
        self._outer.addWidget(self.scroll, stretch=1)

        self.pause_button.toggled.connect(self._on_pause_toggled)
        self.window_spin.valueChanged.connect(self._on_window_changed)
        self.clear_button.clicked.connect(self.clear)
        self._on_window_changed(self.window_spin.value())

    def _arrange(self, columns: int) -> None:
        """The plots in one row (``columns`` 4) or a 2x2 grid (2), each column stretching alike."""
        if columns == self.columns:
            return
        self.columns = columns
        for widget in self.widgets:
            self.grid.removeWidget(widget)
        for at, widget in enumerate(self.widgets):
            self.grid.addWidget(widget, at // columns, at % columns)
        for column in range(4):
            self.grid.setColumnStretch(column, 1 if column < columns else 0)
        for row in range(2):
            self.grid.setRowStretch(row, 1 if row < 4 // columns else 0)
        self._fill_rows()

    def _keep_plots_whole(self) -> None:
        """No plot smaller than its axes, title and legend (pyqtgraph would draw it cut off,
        or over each other)."""
        for widget in self.widgets:
            least = widget.getPlotItem().effectiveSizeHint(Qt.SizeHint.MinimumSize)
            least_px = MIN_TIME_PLOT_WIDTH_PX if widget is not self.trajectory_widget else 0
            widget.setMinimumWidth(max(least_px, int(np.ceil(least.width()))))
            self._least_height[widget] = int(np.ceil(least.height())) + MIN_DATA_HEIGHT_PX
        self._fill_rows()

    def row_width_px(self) -> int:
        """The width the four plots need side by side."""
        margins = self._outer.contentsMargins()
        return (sum(widget.minimumWidth() for widget in self.widgets)
                + 3 * self.grid.spacing() + margins.left() + margins.right())

    def resizeEvent(self, event: QResizeEvent) -> None:  # noqa: N802 (Qt override)
        self._relayout(event.size().width())
        super().resizeEvent(event)

    def _fill_rows(self) -> None:
        """In a 2x2 grid taller than the dock, each row is as tall as the dock shows: one row
        of plots in sight whole, legends included, the other a scroll away (not two rows cut
        at their middle)."""
        if not self._least_height:
            return
        least = max(self._least_height.values())
        rows = 4 // self.columns
        room = self.scroll.viewport().height()
        tall = rows > 1 and least * rows + self.grid.spacing() * (rows - 1) > room
        for widget in self.widgets:
            height = max(least, room) if tall else self._least_height[widget]
            if widget.minimumHeight() != height:
                widget.setMinimumHeight(height)

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 (Qt override)
        if watched is self.scroll.viewport() and event.type() == QEvent.Type.Resize:
            self._fill_rows()
        elif event.type() == QEvent.Type.Leave and watched in self.widgets:
            self.cursor.hide()
        return False

    # ------------------------------------------------------------------ a plot's data

    def rows_of(self, name: str) -> np.ndarray:
        """The samples plot ``name`` shows (its window), oldest first."""
        buffer = self.flow if PLOT_COLUMNS[name].buffer == "flow" else self.attitude
        last = buffer.last()
        if last is None:
            return buffer.view()
        return buffer.since(T, float(last[T]) - self.window_s)

    def _add_save_actions(self, widget: pg.PlotWidget) -> None:
        """The plot's own menu (right button) saves its picture and its numbers."""
        menu = widget.getPlotItem().vb.menu
        menu.addSeparator()
        name = widget.objectName()
        for text, slot in (("Save plot as PNG…", self.ask_save_png),
                           ("Save plot data as CSV…", self.ask_save_csv)):
            action = menu.addAction(text)
            action.setObjectName(f"{name}{'Png' if 'PNG' in text else 'Csv'}Action")
            action.triggered.connect(lambda _=False, n=name, f=slot: f(n))

    def save_png(self, name: str, path: str | Path) -> bool:
        """Write plot ``name`` as the window shows it to a PNG; says what became of it."""
        if self.by_name[name].grab().save(str(path), "PNG"):
            self.message.emit(f"Saved the plot {_title(self.by_name[name])} to {path}")
            return True
        self.message.emit(f"Plot not saved: cannot write {path}")
        return False

    def save_csv(self, name: str, path: str | Path) -> bool:
        """Write the samples plot ``name`` shows (its window) as CSV, with the device time."""
        try:
            count = write_csv(path, PLOT_COLUMNS[name], self.rows_of(name))
        except OSError as exc:
            self.message.emit(f"Plot data not saved: {path}: {exc.strerror or exc}")
            return False
        self.message.emit(f"Saved {counted(count, 'sample')} of the plot "
                          f"{_title(self.by_name[name])} to {path}")
        return True

    def ask_save_png(self, name: str) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save plot as PNG", f"{name}.png",
                                              "PNG images (*.png)")
        if path:
            self.save_png(name, path)

    def ask_save_csv(self, name: str) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save plot data", f"{name}.csv",
                                              "CSV tables (*.csv)")
        if path:
            self.save_csv(name, path)

    def _relayout(self, width_px: int) -> None:
        self._keep_plots_whole()
        needed_px = self.row_width_px()
        bar = self.scroll.verticalScrollBar()
        if bar.isVisible():
            needed_px += bar.width()
        if self.columns == 4:
            self._arrange(4 if width_px >= needed_px else 2)
        else:
            self._arrange(4 if width_px >= needed_px + RELAYOUT_HYSTERESIS_PX else 2)

    def _time_plot(self, name: str, title: str, units: str) -> pg.PlotWidget:
        widget = for_live_data(pg.PlotWidget(title=title))
        widget.setObjectName(name)
        widget.setMinimumWidth(MIN_TIME_PLOT_WIDTH_PX)
        plot = widget.getPlotItem()
        plot.disableAutoRange()
        plot.setLabel("bottom", "time", units="s")
        plot.setLabel("left", units=units)
        plot.getAxis("left").enableAutoSIPrefix(False)
        plot.showGrid(x=True, y=True, alpha=0.25)
        plot.setMouseEnabled(x=False, y=True)
        return widget

    def _curve(self, plot: pg.PlotItem, colour: str, name: str | None) -> PathCurve:
        # A path drawn by Qt alone (plot_items.py); the data is already decimated to the
        # plot's width. One-pixel pens: wider ones are several times slower in Qt's raster
        # engine.
        curve = PathCurve(SERIES_COLOURS[colour], name)
        plot.addItem(curve)
        if name is not None and plot.legend is not None:
            plot.legend.addItem(curve, name)
        return curve

    @property
    def window_s(self) -> float:
        return self.window_spin.value()

    @property
    def paused(self) -> bool:
        return self.pause_button.isChecked()

    def set_paused(self, paused: bool) -> None:
        self.pause_button.setChecked(paused)

    def set_background(self, colour: QColor, foreground: QColor) -> None:
        colours = ThemeColours(colour, foreground, colour)
        for widget in self.widgets:
            style_plot(widget, colours)

    def clear(self) -> None:
        self.flow.clear()
        self.attitude.clear()
        for keeper in self._ranges.values():
            keeper.reset()
        for curve in self.curves.values():
            curve.setData([], [])
        self.trajectory_head.setData([], [])
        self._newest = {"flow": None, "attitude": None}
        self.cursor.hide()

    def add_flows(self, reports: list[FlowReport]) -> None:
        if not reports:
            return
        rows = flow_rows(reports)
        last = self.flow.last()
        if last is not None and rows[0, T] < last[T]:
            logger.info("device clock went back (restart?): plots start again")
            self.clear()
        self.flow.extend(rows)
        self._flow_dirty = True

    def add_attitudes(self, attitudes: list[Attitude]) -> None:
        if not attitudes:
            return
        rows = attitude_rows(attitudes)
        last = self.attitude.last()
        if last is not None and rows[0, 0] < last[0]:
            self.attitude.clear()
        self.attitude.extend(rows)
        self._attitude_dirty = True

    def refresh(self, now_s: float | None = None, force: bool = False) -> bool:
        """Redraw the plots with new samples, if due; returns whether anything was drawn.

        Each time plot's x axis counts back from its own newest sample, so the flow plots
        (a few samples a second at the paper's rate) are only redrawn when flow arrives, not at
        the attitude's 100 Hz.
        """
        now_s = time.monotonic() if now_s is None else now_s
        if self.paused or not (self._flow_dirty or self._attitude_dirty):
            return False
        if not force and now_s - self._last_refresh_s < self._min_interval_s:
            return False
        self._last_refresh_s = now_s
        self.refresh_count += 1
        window_s = self.window_s
        drew = False
        if self._flow_dirty and len(self.flow):
            self._draw_flow(window_s)
            self._flow_dirty = False
            drew = True
        if (
            self._attitude_dirty
            and len(self.attitude)
            and (force or now_s - self._last_attitude_s >= 0.9 / self._attitude_rate_hz)
        ):
            self._last_attitude_s = now_s
            self._draw_attitude(window_s)
            self._attitude_dirty = False
            drew = True
        if drew:
            # New tick labels can widen an axis past the plot's share of the row.
            self._relayout(self.width())
        return drew

    def _draw_flow(self, window_s: float) -> None:
        newest = float(self.flow.last()[T])
        self._newest["flow"] = newest
        flows = self.flow.since(T, newest - window_s)
        t, values = decimate(flows[:, T] - newest, flows[:, 1:])
        for side, (cx, cy) in (("left", (LDX, LDY)), ("right", (RDX, RDY)),
                               ("fused", (FDX, FDY))):
            self.curves[f"{side}_dx"].setData(t, values[:, cx - 1])
            self.curves[f"{side}_dy"].setData(t, values[:, cy - 1])
        self._fit(self.dx_plot, "dx", values[:, [LDX - 1, RDX - 1, FDX - 1]])
        self._fit(self.dy_plot, "dy", values[:, [LDY - 1, RDY - 1, FDY - 1]])
        # A path in the plane can't be min/max-binned; every k-th point keeps its shape.
        stride = max(1, -(-flows.shape[0] // MAX_POINTS))
        path = flows[::-1][::stride][::-1]
        self.curves["trajectory"].setData(path[:, FDX], path[:, FDY])
        x_range = self._ranges["trajectory_x"].fit(flows[:, FDX])
        y_range = self._ranges["trajectory_y"].fit(flows[:, FDY])
        if x_range is not None or y_range is not None:
            self.trajectory_plot.setRange(
                xRange=self._ranges["trajectory_x"].range,
                yRange=self._ranges["trajectory_y"].range, padding=0.0,
            )
        finite = np.isfinite(flows[:, FDX])
        if finite.any():
            idx = int(np.flatnonzero(finite)[-1])
            self.trajectory_head.setData([flows[idx, FDX]], [flows[idx, FDY]])
        self.cursor.refresh()

    def _draw_attitude(self, window_s: float) -> None:
        newest = float(self.attitude.last()[0])
        self._newest["attitude"] = newest
        att = self.attitude.since(0, newest - window_s)
        ta, angles = decimate(att[:, 0] - newest, att[:, 1:4])
        for name, col in (("pitch", PITCH), ("roll", ROLL), ("yaw", YAW)):
            self.curves[name].setData(ta, angles[:, col - 1])
        self._fit(self.attitude_plot, "attitude", angles)
        self.cursor.refresh()

    def _fit(self, plot: pg.PlotItem, key: str, values: np.ndarray) -> None:
        y_range = self._ranges[key].fit(values)
        if y_range is not None:
            plot.setYRange(*y_range, padding=0.0)

    def _on_pause_toggled(self, paused: bool) -> None:
        self.pause_button.setText("Resume" if paused else "Pause")
        if not paused:
            self._flow_dirty = self._attitude_dirty = True
        self.paused_changed.emit(paused)

    def _on_window_changed(self, window_s: float) -> None:
        for plot in (self.dx_plot, self.dy_plot, self.attitude_plot):
            plot.setXRange(-window_s, 0.0, padding=0.0)
        self._flow_dirty = self._attitude_dirty = True


WIDEST_TICK = "-000.0"
"""The widest tick label the left axes make room for (attitude in degrees, flow in px)."""


def _room_for_ticks(plot: pg.PlotItem) -> None:
    """A left axis as wide as its label and the widest tick label: pyqtgraph sizes it to the
    ticks of the moment and put the label over a wider one ("-0.5", "15") as the data
    changed."""
    axis = plot.getAxis("left")
    metrics = QFontMetrics(axis.style.get("tickFont") or QFont())
    label_px = metrics.height() if axis.label.isVisible() else 0
    axis.setWidth(metrics.horizontalAdvance(WIDEST_TICK) + label_px
                  + abs(axis.style["tickLength"]) + axis.style["tickTextOffset"][0] + 6)


def _title(widget: pg.PlotWidget) -> str:
    return f"'{widget.getPlotItem().titleLabel.text}'"


def _cache_static_parts(plot: pg.PlotItem) -> None:
    """Draw the axes (with their grid lines), the title and the legend from pixmaps kept
    between repaints.

    They change only when a range, a label, a colour or the size changes (each invalidates its
    cache), yet every new sample repaints the plot. The text is cached on pyqtgraph's inner
    text items: a cache on their ``LabelItem`` wrappers holds nothing, the text being drawn by
    the child item.
    """
    cache = QGraphicsItem.CacheMode.DeviceCoordinateCache
    for name in ("left", "bottom", "top", "right"):
        plot.getAxis(name).setCacheMode(cache)
    plot.titleLabel.item.setCacheMode(cache)
    if plot.legend is not None:
        for sample, label in plot.legend.items:
            sample.setCacheMode(cache)
            label.item.setCacheMode(cache)
