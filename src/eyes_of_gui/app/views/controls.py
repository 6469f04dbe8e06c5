"""Device controls, sections (3) to (7) of the paper's interface (GUI thread).

Start / Stop, Start flow, Calibrate, the N/S/E/W pad with its step (and roll CW / CCW when the
device can: ``set_capabilities``) and the tracking switch. A button only asks for its command
(``command_requested``); ``show_result`` colours the button that asked, says the outcome in
words on the last-command line and adds it to that button's tooltip.
"""

from __future__ import annotations

import logging
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.model.command_status import describe_result, result_tooltip
from eyes_of_gui.app.model.snapshot import DisplaySnapshot
from eyes_of_gui.app.theme import outcome_style
from eyes_of_gui.app.views.command_button import CommandButton
from eyes_of_gui.protocol.messages import (
    Calibrate,
    Capability,
    Command,
    Direction,
    Move,
    SetReference,
    SetTracking,
    Start,
    StatusFlags,
    Stop,
)

logger = logging.getLogger(__name__)

DEFAULT_STEP_DEG = 2.0
MAX_STEP_DEG = 30.0
NO_COMMAND = "no command sent"

RESULT_STYLE = "QPushButton#trackingButton:checked { font-weight: bold; }\n"
"""Tracking on reads bold; each button underlines its last outcome itself (``CommandButton``)."""

_DIRECTION_BUTTONS = {
    Direction.N: ("northButton", "N", "Tilt the cameras up (pitch) one step"),
    Direction.S: ("southButton", "S", "Tilt the cameras down (pitch) one step"),
    Direction.E: ("eastButton", "E", "Turn the cameras right (yaw) one step"),
    Direction.W: ("westButton", "W", "Turn the cameras left (yaw) one step"),
    Direction.CCW: ("ccwButton", "↺", "Roll the cameras counter-clockwise, seen from behind "
                    "them, one step"),
    Direction.CW: ("cwButton", "↻", "Roll the cameras clockwise, seen from behind them, one "
                   "step"),
}
ROLL_DIRECTIONS = (Direction.CW, Direction.CCW)
"""MOVE on roll (protocol 1.1): shown only for a device with ``Capability.ROLL_MOVE``."""


class ControlPanel(QWidget):
    """The platform's command buttons; emits the command each one stands for."""

    command_requested = Signal(object)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("controlPanel")
        self.buttons: dict[str, CommandButton] = {}
        self._tooltips: dict[str, str] = {}
        """Each button's own tooltip, before the last outcome is added to it."""
        self._can_roll = False

        run_box = QGroupBox("Platform")
        run = QGridLayout(run_box)
        self.start_button = self._button("startButton", "Start", "Start acquiring and streaming")
        self.stop_button = self._button("stopButton", "Stop", "Stop acquisition, flow and tracking")
        self.reference_button = self._button(
            "referenceButton", "Start flow",
            "Start optical flow with the current frame as reference (after Start)",
        )
        self.calibrate_button = self._button(
            "calibrateButton", "Calibrate",
            "Store the current position as the one to track against (after Start)"
        )
        self.tracking_button = self._button(
            "trackingButton", "Tracking: off",
            "Follow moving objects: the gimbal turns against the flow (with flow on)",
        )
        self.tracking_button.setCheckable(True)
        self.tracking_button.toggled.connect(self._label_tracking)
        run.addWidget(self.start_button, 0, 0)
        run.addWidget(self.stop_button, 0, 1)
        run.addWidget(self.reference_button, 1, 0)
        run.addWidget(self.calibrate_button, 1, 1)
        run.addWidget(self.tracking_button, 2, 0, 1, 2)

        pad_box = QGroupBox("Move")
        pad = QGridLayout(pad_box)
        self.direction_buttons: dict[Direction, CommandButton] = {}
        for direction, (name, text, tip) in _DIRECTION_BUTTONS.items():
            button = self._button(name, text, tip)
            button.setFixedWidth(44)
            self.direction_buttons[direction] = button
            button.clicked.connect(lambda _=False, d=direction: self._request_move(d))
        pad.addWidget(self.direction_buttons[Direction.N], 0, 1, Qt.AlignmentFlag.AlignCenter)
        pad.addWidget(self.direction_buttons[Direction.W], 1, 0, Qt.AlignmentFlag.AlignCenter)
        pad.addWidget(self.direction_buttons[Direction.E], 1, 2, Qt.AlignmentFlag.AlignCenter)
        pad.addWidget(self.direction_buttons[Direction.S], 2, 1, Qt.AlignmentFlag.AlignCenter)
        pad.addWidget(self.direction_buttons[Direction.CCW], 0, 0, Qt.AlignmentFlag.AlignCenter)
        pad.addWidget(self.direction_buttons[Direction.CW], 0, 2, Qt.AlignmentFlag.AlignCenter)
        for direction in ROLL_DIRECTIONS:
            self.direction_buttons[direction].setVisible(False)
        self.step_spin = QDoubleSpinBox(
            objectName="stepSpin", decimals=2, minimum=0.01, maximum=MAX_STEP_DEG,
            singleStep=0.5, value=DEFAULT_STEP_DEG, suffix="°",
            toolTip="Step size of one move (arrow keys move too)")
        pad.addWidget(self.step_spin, 1, 1)

        self.command_status_label = QLabel(
            NO_COMMAND, objectName="commandStatusLabel", wordWrap=True,
            toolTip="The device's answer to the last command")
        self.command_status_label.setMinimumHeight(
            2 * self.command_status_label.fontMetrics().lineSpacing()
        )

        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(run_box)
        layout.addWidget(pad_box)
        layout.addWidget(self.command_status_label)
        layout.addStretch(1)

        self.start_button.clicked.connect(lambda: self._request(Start()))
        self.stop_button.clicked.connect(lambda: self._request(Stop()))
        self.reference_button.clicked.connect(lambda: self._request(SetReference()))
        self.calibrate_button.clicked.connect(lambda: self._request(Calibrate()))
        self.tracking_button.clicked.connect(
            lambda checked: self._request(SetTracking(bool(checked)))
        )
        # Only here: a style sheet on the window would route every widget's painting through
        # the (much slower) style-sheet style.
        self.setStyleSheet(RESULT_STYLE)
        self.set_connected(False)

    def _button(self, name: str, text: str, tooltip: str) -> CommandButton:
        button = CommandButton(text, objectName=name, toolTip=tooltip)
        self.buttons[name] = button
        self._tooltips[name] = tooltip
        return button

    @property
    def step_cdeg(self) -> int:
        return round(self.step_spin.value() * 100)

    def request_move(self, direction: Direction) -> None:
        """Move one step (the arrow keys land here as well as the pad's buttons)."""
        button = self.direction_buttons[direction]
        if button.isEnabled() and not button.isHidden():
            self._request_move(direction)

    def toggle_tracking(self) -> None:
        if self.tracking_button.isEnabled():
            self.tracking_button.click()

    def _request_move(self, direction: Direction) -> None:
        self._request(Move(int(direction), self.step_cdeg))

    def _request(self, command: Command) -> None:
        button = self.button_for(command)
        if button is not None:
            button.set_outcome("pending")
        self.command_requested.emit(command)

    def button_for(self, command: Any) -> CommandButton | None:
        """The button that sends this kind of command, if any."""
        if isinstance(command, Start):
            return self.start_button
        if isinstance(command, Stop):
            return self.stop_button
        if isinstance(command, SetReference):
            return self.reference_button
        if isinstance(command, Calibrate):
            return self.calibrate_button
        if isinstance(command, SetTracking):
            return self.tracking_button
        if isinstance(command, Move):
            try:
                return self.direction_buttons[Direction(command.direction)]
            except ValueError:
                return None
        return None

    def show_result(self, result: Any, mode: int | None = None) -> None:
        """Colour the button that sent ``result.command`` and say the outcome in words, on the
        last-command line and in that button's tooltip (``mode``: the device's, if known)."""
        button = self.button_for(result.command)
        if button is not None:
            button.set_outcome(result.outcome)
            button.setToolTip(result_tooltip(self._tooltips[button.objectName()], result, mode))
        self.command_status_label.setText(describe_result(result, mode))
        self.command_status_label.setStyleSheet(outcome_style(result.outcome))

    def reset(self) -> None:
        """A new connection: no outcome of the device before is shown, tracking reads off
        until the new device's STATUS says otherwise."""
        for name, button in self.buttons.items():
            button.set_outcome("")
            button.setToolTip(self._tooltips[name])
        self.command_status_label.setText(NO_COMMAND)
        self.command_status_label.setStyleSheet("")
        self.set_tracking_state(False)
        self.set_running_state(None)

    def set_capabilities(self, capabilities: int) -> None:
        """Show what the connected device can do: roll CW / CCW with ``ROLL_MOVE``."""
        self._can_roll = bool(capabilities & Capability.ROLL_MOVE)
        for direction in ROLL_DIRECTIONS:
            self.direction_buttons[direction].setVisible(self._can_roll)

    def show_snapshot(self, snapshot: DisplaySnapshot) -> None:
        """Follow the device's STATUS, when a new one came (the display's tick)."""
        status = snapshot.status
        if snapshot.status_new and status is not None:
            self.set_tracking_state(bool(status.flags & StatusFlags.TRACKING_ON))
            self.set_running_state(bool(status.flags & StatusFlags.RUNNING))

    def set_tracking_state(self, enabled: bool) -> None:
        """Mirror the device's tracking flag without sending anything."""
        if self.tracking_button.isChecked() != enabled:
            self.tracking_button.blockSignals(True)
            self.tracking_button.setChecked(enabled)
            self.tracking_button.blockSignals(False)
        self._label_tracking()

    def _label_tracking(self) -> None:
        text = "Tracking: on" if self.tracking_button.isChecked() else "Tracking: off"
        if self.tracking_button.text() != text:
            self.tracking_button.setText(text)

    def set_running_state(self, running: bool | None) -> None:
        """Show which of Start / Stop is in force (both stay usable); None: not known yet."""
        for button, active in ((self.start_button, running is True),
                               (self.stop_button, running is False)):
            font = button.font()
            if font.bold() != active:
                font.setBold(active)
                button.setFont(font)

    def set_connected(self, connected: bool) -> None:
        for button in self.buttons.values():
            button.setEnabled(connected)
        self.step_spin.setEnabled(connected)
