"""The replay bar: play/pause, step, speed, timeline and position of a recording (GUI thread).

Widgets only: the bar says what the user asked for through its signals and shows what
``ReplayControl`` tells it (``show_position``, ``set_playing``...), never touching the player.
The timeline slider counts milliseconds from the recording's first byte; while it is dragged,
the position is not written back, and the seek happens when it is released (a click beside the
handle, the keyboard or the wheel seek at once).
"""

from __future__ import annotations

import math

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QComboBox, QLabel, QSlider, QToolBar, QToolButton, QWidget

from eyes_of_gui.app.theme import state_style

SPEEDS: tuple[tuple[str, float], ...] = (
    ("0.25×", 0.25), ("0.5×", 0.5), ("1×", 1.0), ("2×", 2.0), ("5×", 5.0), ("10×", 10.0),
    ("max", math.inf),
)
"""The speeds offered, as (label, times real time); ``math.inf`` is as fast as possible."""


def format_clock(t_s: float) -> str:
    """``m:ss.s`` (or ``h:mm:ss``) of a position in s."""
    if t_s >= 3600:
        hours, rest = divmod(int(t_s), 3600)
        return f"{hours}:{rest // 60:02d}:{rest % 60:02d}"
    minutes, seconds = divmod(max(t_s, 0.0), 60)
    return f"{int(minutes)}:{seconds:04.1f}"


class ReplayBar(QToolBar):
    """Controls of the replay (see the module docstring)."""

    play_toggled = Signal(bool)
    """True: play, False: pause."""
    speed_chosen = Signal(float)
    seek_requested = Signal(float)
    """Seconds from the start of the timeline."""
    step_requested = Signal(int)
    """+1 next frame, -1 previous frame."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__("Replay", parent)
        self.setObjectName("replayBar")
        self.setMovable(False)
        self._duration_s = 0.0
        self._timeline_ready = False

        self.step_back_button = self._button("stepBackButton", "◀ Frame",
                                             "Previous frame (pauses)", lambda: self._step(-1))
        self.play_button = self._button("playButton", "▶ Play", "Play or pause", None)
        self.play_button.setCheckable(True)
        self.play_button.toggled.connect(self._on_play_toggled)
        self.step_button = self._button("stepButton", "Frame ▶", "Next frame (pauses)",
                                        lambda: self._step(+1))
        self.addSeparator()
        self.addWidget(QLabel(" Speed "))
        self.speed_combo = QComboBox(
            objectName="speedCombo",
            toolTip="Replay speed: times real time, or as fast as possible")
        for label, speed in SPEEDS:
            self.speed_combo.addItem(label, speed)
        self.speed_combo.setCurrentIndex(2)
        self.speed_combo.currentIndexChanged.connect(
            lambda i: self.speed_chosen.emit(float(self.speed_combo.itemData(i)))
        )
        self.addWidget(self.speed_combo)
        self.addSeparator()
        self.slider = QSlider(
            Qt.Orientation.Horizontal, objectName="timelineSlider", minimumWidth=240, maximum=0,
            toolTip="Timeline: drag or click to go to a moment of the recording")
        self.slider.valueChanged.connect(self._on_slider_value)
        self.slider.sliderReleased.connect(self._on_slider_released)
        self.addWidget(self.slider)
        self.position_label = QLabel("0:00.0 / 0:00.0", objectName="positionLabel",
                                     minimumWidth=210)
        self.addWidget(self.position_label)
        self.note_label = QLabel("", objectName="replayNote", styleSheet=state_style("warn"))
        self.addWidget(self.note_label)
        self.set_timeline_ready(False)

    def _button(self, name: str, text: str, tip: str, slot: object) -> QToolButton:
        button = QToolButton(objectName=name, text=text, toolTip=tip,
                             toolButtonStyle=Qt.ToolButtonStyle.ToolButtonTextOnly)
        if callable(slot):
            button.clicked.connect(slot)
        self.addWidget(button)
        return button

    # ------------------------------------------------------------------ shown state

    @property
    def speed(self) -> float:
        return float(self.speed_combo.currentData())

    def set_speed(self, speed: float) -> None:
        for i in range(self.speed_combo.count()):
            if float(self.speed_combo.itemData(i)) == speed:
                self.speed_combo.setCurrentIndex(i)
                return

    def set_playing(self, playing: bool) -> None:
        """Show the play state without asking for it again."""
        self.play_button.blockSignals(True)
        self.play_button.setChecked(playing)
        self.play_button.blockSignals(False)
        self.play_button.setText("❚❚ Pause" if playing else "▶ Play")

    def set_duration(self, duration_s: float) -> None:
        self._duration_s = max(duration_s, 0.0)
        self.slider.blockSignals(True)
        self.slider.setRange(0, round(self._duration_s * 1000))
        self.slider.setPageStep(max(1000, round(self._duration_s * 100)))
        self.slider.blockSignals(False)

    def set_timeline_ready(self, ready: bool) -> None:
        """Seek and step need the recording's index (built in the background)."""
        self._timeline_ready = ready
        for widget in (self.slider, self.step_button, self.step_back_button):
            widget.setEnabled(ready)

    def show_position(self, position_s: float, frame: int | None, frames: int | None) -> None:
        """``position_s`` from the timeline's start; ``frame`` 1-based of ``frames``."""
        if not self.slider.isSliderDown():
            self.slider.blockSignals(True)
            self.slider.setValue(round(position_s * 1000))
            self.slider.blockSignals(False)
        text = f"{format_clock(position_s)} / {format_clock(self._duration_s)}"
        if frames is not None:
            text += f"   frame {frame or 0}/{frames}"
        if self.position_label.text() != text:
            self.position_label.setText(text)

    def set_note(self, text: str) -> None:
        self.note_label.setText(text)
        self.note_label.setToolTip(text)

    # ------------------------------------------------------------------ user input

    def _on_play_toggled(self, playing: bool) -> None:
        self.play_button.setText("❚❚ Pause" if playing else "▶ Play")
        self.play_toggled.emit(playing)

    def _step(self, direction: int) -> None:
        self.set_playing(False)
        self.step_requested.emit(direction)

    def _on_slider_value(self, value_ms: int) -> None:
        if not self.slider.isSliderDown():
            self.seek_requested.emit(value_ms / 1000)

    def _on_slider_released(self) -> None:
        self.seek_requested.emit(self.slider.value() / 1000)
