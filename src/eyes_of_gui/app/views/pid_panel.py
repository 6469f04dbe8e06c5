"""PID panel: per-axis STorM32 gains, send and read back, and a step test (GUI thread).

The step test runs the procedure of ``eyes-of-emulator experiment step``: the speed limit read
and lifted (SET_PARAM SPEED_LIMIT_DPS 0, so the set-point changes at once), MOVE by the step,
the response recorded and fitted with its start searched within one RC frame of the command,
the speed limit put back.

The spin boxes use the STorM32 BGC ranges in the wire's integer steps, so what is shown is what
is sent. The panel only asks for commands; ``show_result`` and ``show_pid`` bring the answers.
The step test moves one axis and fits the first-order time constant of the paper's Fig. 14;
roll too when the device moves on roll (``set_capabilities``: protocol 1.1's MOVE CW).
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer, Signal
from PySide6.QtGui import QFontDatabase
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.model.command_status import describe_result
from eyes_of_gui.app.model.snapshot import DisplaySnapshot
from eyes_of_gui.app.theme import outcome_style
from eyes_of_gui.protocol.messages import (
    PID_LIMITS,
    Attitude,
    Axis,
    Capability,
    Direction,
    GetParam,
    GetPid,
    Move,
    ParamId,
    ParamValue,
    PidValues,
    SetParam,
    SetPid,
    SetTracking,
)
from eyes_of_gui.step_fit import StepFit, fit_first_order

logger = logging.getLogger(__name__)

DEFAULT_KP = 4.00
DEFAULT_KI = 100
DEFAULT_KD = 0.05
PRE_STEP_S = 0.2
"""Attitude kept from before the step, so the fit sees the starting level."""
HISTORY_SAMPLES = 256
STEP_SEARCH_S = (0.0, 0.03)
"""Where the fit looks for the step's start after the last attitude sample the device sent
before the MOVE's ACK (at most 10 ms before the command): the set-point changes on the next
50 Hz RC frame, 20 ms at most after it. A wider search trades the response's slow start for
dead time and shortens tau."""
STEP_GRACE_S = 3.0
"""How long past the recording time a test waits for samples before giving up."""

# MOVE turns pitch (N/S) and yaw (E/W); roll (CW/CCW) only on a device with ROLL_MOVE (1.1).
STEP_AXES = {Axis.PITCH: Direction.N, Axis.YAW: Direction.E}
ROLL_STEP = {Axis.ROLL: Direction.CW}


@dataclass
class _AxisWidgets:
    kp: QDoubleSpinBox
    ki: QSpinBox
    kd: QDoubleSpinBox
    send: QPushButton
    read: QPushButton
    status: QLabel


class PidPanel(QWidget):
    """Gains for pitch, roll and yaw plus the step-test plot and fitted time constant."""

    command_requested = Signal(object)
    step_fitted = Signal(object)

    def __init__(self, parent: QWidget | None = None, *,
                 is_tracking: Callable[[], bool] = lambda: False) -> None:
        super().__init__(parent)
        self.setObjectName("pidPanel")
        self._is_tracking = is_tracking
        """Whether the device tracks now: a step test switches tracking off first (MOVE is
        refused while tracking)."""
        mono = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.axes: dict[Axis, _AxisWidgets] = {}

        gains_box = QGroupBox("PID gains (STorM32 BGC)")
        grid = QGridLayout(gains_box)
        for col, text in enumerate(("", "Kp", "Ki", "Kd", "", "", "device"), start=0):
            grid.addWidget(QLabel(text), 0, col)
        for row, axis in enumerate(Axis, start=1):
            name = axis.name.lower()
            kp = QDoubleSpinBox(
                maximum=PID_LIMITS.kp_centi_max / 100, decimals=2, singleStep=0.1,
                value=DEFAULT_KP,
                toolTip="Proportional gain, 0.00..30.00 (raise until low-frequency oscillation)")
            ki = QSpinBox(
                maximum=PID_LIMITS.ki_max, singleStep=5, value=DEFAULT_KI,
                toolTip="Integral gain, 0..3200 (smallest above zero: 5; raise until drift)")
            kd = QDoubleSpinBox(
                maximum=PID_LIMITS.kd_tenthousandths_max / 10000, decimals=4, singleStep=0.005,
                value=DEFAULT_KD,
                toolTip="Derivative gain, 0.0000..0.8000 (raise until high-frequency vibration)")
            send = QPushButton("Send", toolTip=f"Send these {name} gains to the device")
            read = QPushButton("Read", toolTip=f"Read the {name} gains in force on the device")
            status = QLabel("—", font=mono)
            for widget, suffix in ((kp, "KpSpin"), (ki, "KiSpin"), (kd, "KdSpin"),
                                   (send, "SendButton"), (read, "ReadButton"),
                                   (status, "PidStatusLabel")):
                widget.setObjectName(f"{name}{suffix}")
            grid.addWidget(QLabel(axis.name.capitalize()), row, 0)
            for col, widget in enumerate((kp, ki, kd, send, read, status), start=1):
                grid.addWidget(widget, row, col)
            send.clicked.connect(lambda _=False, a=axis: self.request_send(a))
            read.clicked.connect(lambda _=False, a=axis: self.request_read(a))
            self.axes[axis] = _AxisWidgets(kp, ki, kd, send, read, status)
        grid.setColumnStretch(6, 1)

        step_box = QGroupBox("Step test")
        form = QFormLayout()
        self.step_axis_combo = QComboBox(
            objectName="stepAxisCombo",
            toolTip="MOVE turns pitch (N/S) and yaw (E/W); roll (CW) when the device "
                    "moves on roll")
        self._step_directions = dict(STEP_AXES)
        self._fill_step_axes()
        self.step_size_spin = QDoubleSpinBox(objectName="stepSizeSpin", minimum=0.5,
                                             maximum=30.0, value=5.0, suffix="°")
        self.step_duration_spin = QDoubleSpinBox(objectName="stepDurationSpin", minimum=0.3,
                                                 maximum=10.0, singleStep=0.5, value=1.5,
                                                 suffix=" s")
        self.step_button = QPushButton(
            "Run step test", objectName="stepTestButton",
            toolTip="Switch tracking off, move the axis one step and fit a first-order response")
        self.tau_label = QLabel("τ —", objectName="stepTauLabel", font=mono)
        form.addRow("axis", self.step_axis_combo)
        form.addRow("step", self.step_size_spin)
        form.addRow("record", self.step_duration_spin)
        form.addRow(self.step_button)
        form.addRow(self.tau_label)
        self.step_plot = pg.PlotWidget()
        self.step_plot.setObjectName("stepPlot")
        self.step_plot.setLabel("bottom", "time after step", units="s")
        self.step_plot.setLabel("left", "angle", units="deg")
        self.step_plot.showGrid(x=True, y=True, alpha=0.3)
        self.step_plot.addLegend(offset=(5, 5), labelTextSize="8pt")
        self.step_curve = self.step_plot.plot(
            pen=None, symbol="o", symbolSize=4, symbolBrush=(70, 140, 240), name="measured"
        )
        self.fit_curve = self.step_plot.plot(pen=pg.mkPen((230, 60, 60), width=2), name="fit")
        step_layout = QHBoxLayout(step_box)
        step_layout.addLayout(form)
        step_layout.addWidget(self.step_plot, stretch=1)

        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(gains_box)
        layout.addWidget(step_box, stretch=1)

        self.step_button.clicked.connect(self.start_step_test)
        self._step_command: Move | None = None
        self._limit_read: GetParam | None = None
        self._limit_off: SetParam | None = None
        self._saved_limit: int | None = None
        """The speed limit in force before the step test lifted it, to put back."""
        self._step_dated_us: int | None = None
        self._step_axis: Axis | None = None
        self._step_t0_s: float | None = None
        self._step_samples: list[tuple[float, float]] = []
        self._recent: deque[Attitude] = deque(maxlen=HISTORY_SAMPLES)
        self.last_fit: StepFit | None = None
        self._step_deadline = QTimer(self)
        self._step_deadline.setObjectName("stepDeadlineTimer")
        self._step_deadline.setSingleShot(True)
        self._step_deadline.timeout.connect(self._on_step_deadline)
        self.set_connected(False)

    # -- gains ---------------------------------------------------------------------------------

    def command_for(self, axis: Axis) -> SetPid:
        """The SET_PID the spin boxes describe, in the wire's integer steps."""
        w = self.axes[axis]
        return SetPid(int(axis), round(w.kp.value() * 100), w.ki.value(), round(w.kd.value() * 1e4))

    def request_send(self, axis: Axis) -> None:
        self._mark(axis, "pending", "sending…")
        self.command_requested.emit(self.command_for(axis))

    def request_read(self, axis: Axis) -> None:
        self._mark(axis, "pending", "reading…")
        self.command_requested.emit(GetPid(int(axis)))

    def request_read_all(self) -> None:
        for axis in Axis:
            self.request_read(axis)

    def show_pid(self, values: PidValues) -> None:
        """Fill one axis' spin boxes with the gains the device reports."""
        try:
            w = self.axes[Axis(values.axis)]
        except ValueError:
            logger.warning("PID_VALUES for unknown axis %d", values.axis)
            return
        w.kp.setValue(values.kp)
        w.ki.setValue(values.ki)
        w.kd.setValue(values.kd)

    def show_result(self, result: Any) -> None:
        command = result.command
        if command is self._limit_read:
            self._on_limit_read(result)
            return
        if command is self._limit_off:
            self._on_limit_off(result)
            return
        if command is self._step_command:
            self._on_step_command_done(result)
            return
        if isinstance(command, SetPid | GetPid):
            try:
                axis = Axis(command.axis)
            except ValueError:
                return
            word = {"ack": "ACK", "nak": "NAK", "timeout": "timeout"}.get(result.outcome, "?")
            self._mark(axis, result.outcome, word, describe_result(result))

    def _mark(self, axis: Axis, outcome: str, text: str, tooltip: str = "") -> None:
        label = self.axes[axis].status
        label.setText(text)
        label.setToolTip(tooltip)
        label.setStyleSheet(outcome_style(outcome))

    def set_capabilities(self, capabilities: int) -> None:
        """Offer the roll step test when the device moves on roll (``ROLL_MOVE``)."""
        directions = dict(STEP_AXES)
        if capabilities & Capability.ROLL_MOVE:
            directions.update(ROLL_STEP)
        if directions != self._step_directions:
            self._step_directions = directions
            self._fill_step_axes()

    def _fill_step_axes(self) -> None:
        chosen = self.step_axis_combo.currentData()
        self.step_axis_combo.clear()
        for axis in Axis:
            if axis in self._step_directions:
                self.step_axis_combo.addItem(axis.name.capitalize(), int(axis))
        index = self.step_axis_combo.findData(chosen)
        self.step_axis_combo.setCurrentIndex(max(index, 0))

    def set_connected(self, connected: bool) -> None:
        for w in self.axes.values():
            w.send.setEnabled(connected)
            w.read.setEnabled(connected)
        self.step_button.setEnabled(connected and self._step_axis is None)

    # -- step test -----------------------------------------------------------------------------

    @property
    def step_running(self) -> bool:
        return self._step_axis is not None

    def start_step_test(self) -> None:
        axis = Axis(self.step_axis_combo.currentData())
        self._step_axis = axis
        self._step_t0_s = None
        self._step_samples = []
        self.last_fit = None
        self.step_button.setEnabled(False)
        self.tau_label.setText("τ … stepping")
        self.step_curve.setData([], [])
        self.fit_curve.setData([], [])
        self._step_deadline.start(round((self.step_duration_spin.value() + STEP_GRACE_S) * 1000))
        if self._is_tracking():
            self.command_requested.emit(SetTracking(False))
        self._saved_limit = None
        self._limit_read = GetParam(ParamId.SPEED_LIMIT_DPS)
        self.command_requested.emit(self._limit_read)

    def _on_limit_read(self, result: Any) -> None:
        self._limit_read = None
        if self._step_axis is None:
            return
        if result.outcome != "ack" or not isinstance(result.reply, ParamValue):
            self.tau_label.setText(f"τ — speed limit not read: {describe_result(result)}")
            self._end_step()
            return
        self._saved_limit = result.reply.value
        self._limit_off = SetParam(ParamId.SPEED_LIMIT_DPS, 0)
        self.command_requested.emit(self._limit_off)

    def _on_limit_off(self, result: Any) -> None:
        self._limit_off = None
        if self._step_axis is None:
            return
        if result.outcome != "ack":
            self.tau_label.setText(f"τ — speed limit not lifted: {describe_result(result)}")
            self._end_step()
            return
        assert self._step_axis is not None
        self._step_command = Move(int(self._step_directions[self._step_axis]),
                                  round(self.step_size_spin.value() * 100))
        self.command_requested.emit(self._step_command)

    def show_snapshot(self, snapshot: DisplaySnapshot) -> None:
        """The attitude samples of the display's tick (the step test records them)."""
        self.add_attitudes(list(snapshot.attitudes))

    def add_attitudes(self, attitudes: list[Attitude]) -> None:
        """Feed every attitude sample (called each display tick)."""
        if not attitudes:
            return
        self._recent.extend(attitudes)
        if self._step_axis is None or self._step_t0_s is None:
            return
        angle = _axis_angle(self._step_axis)
        self._step_samples.extend((a.t_us * 1e-6, angle(a)) for a in attitudes)
        if self._step_samples[-1][0] - self._step_t0_s >= self.step_duration_spin.value():
            self._finish_step()

    def date_step(self, t_us: int | None) -> None:
        """The device time of the last attitude sample sent before the MOVE's ACK (the
        window calls this just before ``show_result`` for the MOVE); None: unknown."""
        self._step_dated_us = t_us

    def _on_step_command_done(self, result: Any) -> None:
        if result.outcome != "ack" or self._step_axis is None:
            self.tau_label.setText(f"τ — step refused: {describe_result(result)}")
            self._end_step()
            return
        if not self._recent:
            self.tau_label.setText("τ — no attitude stream to record")
            self._end_step()
            return
        # The step takes effect when the device acknowledges it; the newest sample received by
        # then marks that moment to within a display tick, and the fit refines it.
        dated, self._step_dated_us = self._step_dated_us, None
        self._step_t0_s = (dated if dated is not None else self._recent[-1].t_us) * 1e-6
        angle = _axis_angle(self._step_axis)
        self._step_samples = [
            (a.t_us * 1e-6, angle(a)) for a in self._recent
            if a.t_us * 1e-6 >= self._step_t0_s - PRE_STEP_S
        ]
        self.tau_label.setText("τ … recording")

    def _finish_step(self) -> None:
        assert self._step_t0_s is not None
        samples = np.array(self._step_samples, dtype=np.float64)
        t = samples[:, 0] - self._step_t0_s
        y = samples[:, 1]
        before = y[t < 0.0]
        # The level before the step is measured, not fitted (see eyes_of_gui.step_fit).
        y0 = float(before.mean()) if before.size else None
        fit = fit_first_order(t, y, 0.0, t0_search_s=STEP_SEARCH_S, y0=y0)
        self.step_curve.setData(t, y)
        if fit is None:
            self.tau_label.setText("τ — the axis did not move")
        else:
            grid = np.linspace(t[0], t[-1], 200)
            self.fit_curve.setData(grid, fit.evaluate(grid))
            axis = self._step_axis.name.lower() if self._step_axis is not None else ""
            self.tau_label.setText(
                f"τ = {fit.tau_s * 1e3:.0f} ms ({axis}, step {fit.amplitude:+.2f}°, "
                f"dead time {fit.t0_s * 1e3:.0f} ms)"
            )
            self.last_fit = fit
            self.step_fitted.emit(fit)
        self._end_step()

    def _on_step_deadline(self) -> None:
        if self._step_axis is not None:
            self.tau_label.setText("τ — no attitude samples arrived; test abandoned")
            self._end_step()

    def shutdown(self) -> None:
        """Stop the step test's timer (the window is closing)."""
        self._step_deadline.stop()
        self._end_step()

    def _end_step(self) -> None:
        self._step_deadline.stop()
        self._step_axis = None
        self._step_command = None
        self._step_t0_s = None
        self._limit_read = self._limit_off = None
        if self._saved_limit is not None:
            self.command_requested.emit(SetParam(ParamId.SPEED_LIMIT_DPS, self._saved_limit))
            self._saved_limit = None
        self.step_button.setEnabled(True)


def _axis_angle(axis: Axis):
    if axis is Axis.PITCH:
        return lambda a: a.pitch_deg
    if axis is Axis.ROLL:
        return lambda a: a.roll_deg
    return lambda a: a.yaw_deg
