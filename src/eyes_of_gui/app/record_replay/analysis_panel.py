"""The Analysis panel of replay mode: flow recomputed on the PC against the device's (GUI thread).

An algorithm of ``eyes_of_gui.flow``, its ``dref`` and reference rule are run over the open
recording by ``recording.flow_comparison.analyse`` on ``eyes-of-analysis`` (cancellable); the
result is
a table of the differences PC - device per component and a plot of both fused dx/dy.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.record_replay.recording_job import RecordingJob
from eyes_of_gui.app.views.plot_legend import legend_below
from eyes_of_gui.recording.flow_comparison import (
    ANALYSIS_METHODS,
    REFERENCES,
    FlowComparison,
    analyse,
)

logger = logging.getLogger(__name__)

THREAD_NAME = "eyes-of-analysis"
STAT_COLUMNS = ("n", "mean", "RMS", "max |d|", "≤ tol.")
"""Differences PC - device per component, in px (the share within the tolerance last)."""
METHOD_TIPS = {
    "paper": "the paper's method in floating point",
    "refined": "the refined method (eyes_of_gui.flow) in floating point",
    "fixed": "the paper's method in the microcontroller's integer arithmetic, rounded to "
             "1/256 px like the firmware",
}
CURVES = (
    ("device_fused_dx", "device dx", "#d23c3c", Qt.PenStyle.SolidLine),
    ("pc_fused_dx", "PC dx", "#f0a0a0", Qt.PenStyle.DashLine),
    ("device_fused_dy", "device dy", "#2f6fd2", Qt.PenStyle.SolidLine),
    ("pc_fused_dy", "PC dy", "#90b8f0", Qt.PenStyle.DashLine),
)


def _cell(value: float, digits: int = 5) -> str:
    return "–" if math.isnan(value) else f"{value:.{digits}f}"


class AnalysisPanel(QWidget):
    """Controls, difference table and plot (see the module docstring)."""

    finished = Signal(object)
    """The ``FlowComparison`` shown."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("analysisPanel")
        self.path: Path | None = None
        self.comparison: FlowComparison | None = None
        self._job: RecordingJob | None = None

        self.method_combo = QComboBox(objectName="analysisMethod")
        for method in ANALYSIS_METHODS:
            self.method_combo.addItem(method, method)
            self.method_combo.setItemData(self.method_combo.count() - 1, METHOD_TIPS.get(
                method, method), Qt.ItemDataRole.ToolTipRole)
        self.dref_spin = QSpinBox(
            objectName="analysisDref", minimum=1, maximum=8,
            toolTip="Step of the reference-frame differences, in pixels (paper: 1)")
        self.reference_combo = QComboBox(
            objectName="analysisReference",
            toolTip="fixed: the frame after SET_REFERENCE is the reference (the firmware); "
                    "previous: each frame against the one before it")
        for reference in REFERENCES:
            self.reference_combo.addItem(reference, reference)
        self.run_button = QPushButton("Run analysis", objectName="analysisRun")
        self.run_button.clicked.connect(self.run)
        self.cancel_button = QPushButton("Cancel", objectName="analysisCancel", enabled=False)
        self.cancel_button.clicked.connect(self.cancel)
        self.progress = QProgressBar(maximum=1000, textVisible=False, maximumWidth=120)
        self.status_label = QLabel("Open a recording to compare its flow.",
                                   objectName="analysisStatus", wordWrap=True)

        row = QHBoxLayout()
        for text, widget in (("Method", self.method_combo), ("dref", self.dref_spin),
                             ("Reference", self.reference_combo)):
            row.addWidget(QLabel(text))
            row.addWidget(widget)
        row.addWidget(self.run_button)
        row.addWidget(self.cancel_button)
        row.addWidget(self.progress)
        row.addStretch(1)

        self.table = QTableWidget(0, len(STAT_COLUMNS))
        self.table.setObjectName("analysisTable")
        self.table.setHorizontalHeaderLabels(list(STAT_COLUMNS))
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.table.setMinimumWidth(400)
        self.table.setToolTip("Differences PC - device in px, over the reports where both are "
                              "valid")
        self.table.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.plot = pg.PlotWidget()
        self.plot.setObjectName("analysisPlot")
        item = self.plot.getPlotItem()
        item.setLabel("bottom", "time since the recording started", units="s")
        item.setLabel("left", "fused flow (px)")
        item.getAxis("left").enableAutoSIPrefix(False)
        item.showGrid(x=True, y=True, alpha=0.3)
        legend_below(item, len(CURVES))  # under the axes, never over the curves
        self.curves = {
            key: item.plot([], [], name=name, pen=pg.mkPen(colour, width=1.5, style=style))
            for key, name, colour, style in CURVES
        }
        splitter = QSplitter(Qt.Orientation.Horizontal)
        splitter.addWidget(self.table)
        splitter.addWidget(self.plot)
        splitter.setSizes([420, 600])

        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(row)
        layout.addWidget(self.status_label)
        layout.addWidget(splitter, stretch=1)
        self.set_recording(None)

    @property
    def running(self) -> bool:
        return self._job is not None

    def set_recording(self, path: Path | None) -> None:
        """The recording to analyse (None: nothing open); clears the previous result."""
        self.cancel()
        self.path = path
        self.comparison = None
        self.table.setRowCount(0)
        for curve in self.curves.values():
            curve.setData([], [])
        self.run_button.setEnabled(path is not None)
        self.status_label.setText(
            "Open a recording to compare its flow." if path is None else
            f"Recompute the flow of {path.name} on the PC and compare it with the device's."
        )

    def run(self) -> None:
        if self.path is None or self._job is not None:
            return
        path = self.path
        method = str(self.method_combo.currentData())
        dref = self.dref_spin.value()
        reference = str(self.reference_combo.currentData())
        job = RecordingJob(
            THREAD_NAME,
            lambda progress: analyse(path, method=method, dref=dref, reference=reference,
                                     progress=progress),
            self,
        )
        job.progressed.connect(
            lambda f, j=job: j is self._job and self.progress.setValue(round(f * 1000)))
        job.succeeded.connect(lambda result, j=job: self._on_succeeded(j, result))
        job.failed.connect(lambda m, j=job: self._on_ended(j, f"Analysis failed: {m}"))
        job.cancelled.connect(lambda j=job: self._on_ended(j, "Analysis cancelled."))
        self._job = job
        self.run_button.setEnabled(False)
        self.cancel_button.setEnabled(True)
        self.progress.setValue(0)
        self.status_label.setText(f"Recomputing with {method}, dref {dref}…")
        job.start()

    def cancel(self) -> None:
        job = self._job
        if job is not None:
            job.shutdown()
            self._on_ended(job, "Analysis cancelled.")

    def shutdown(self) -> None:
        self.cancel()

    def _on_ended(self, job: RecordingJob, text: str) -> None:
        if job is not self._job:
            return
        job.deleteLater()
        self._job = None
        self.run_button.setEnabled(self.path is not None)
        self.cancel_button.setEnabled(False)
        self.status_label.setText(text)

    def _on_succeeded(self, job: RecordingJob, comparison: FlowComparison) -> None:
        if job is not self._job:
            return
        self._on_ended(job, "")
        self.progress.setValue(1000)
        self.show_comparison(comparison)

    def show_comparison(self, comparison: FlowComparison) -> None:
        self.comparison = comparison
        stats = comparison.stats
        self.table.setRowCount(len(stats))
        self.table.setVerticalHeaderLabels([s.name for s in stats])
        for row, s in enumerate(stats):
            cells = (str(s.count), _cell(s.mean_px), _cell(s.rms_px), _cell(s.max_abs_px),
                     "–" if math.isnan(s.within_tolerance) else f"{s.within_tolerance:.1%}")
            for column, text in enumerate(cells):
                item = QTableWidgetItem(text)
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                self.table.setItem(row, column, item)
        columns = comparison.columns
        t_s = columns["t_rx_s"]
        for key, curve in self.curves.items():
            values = columns[key]
            finite = np.isfinite(values)
            curve.setData(t_s[finite], values[finite])
        with_frames = int(np.sum(columns["status"] == "ok"))
        self.status_label.setText(
            f"{comparison.method}, dref {comparison.dref}, reference {comparison.reference}: "
            f"{len(comparison)} flow reports, {with_frames} with their frames, "
            f"{comparison.validity_disagreements} validity disagreements. Differences PC - "
            f"device in px; tolerance {comparison.tolerance_px * 256:g}/256 px."
        )
        self.finished.emit(comparison)
