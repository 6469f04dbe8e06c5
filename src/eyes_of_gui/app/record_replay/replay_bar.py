"""The replay bar: play/pause, step, speed, timeline and position of a recording (GUI thread).

Widgets only: the bar says what the user asked for through its signals and shows what
``ReplayControl`` tells it (``show_position``, ``set_playing``...), never touching the player.
The timeline slider counts milliseconds from the recording's first byte; a click goes to the
moment clicked (``TimelineSlider``); while it is dragged, the position is not written back, and
the seek happens when it is released (a click, the keyboard or the wheel seek at once). Space
plays and pauses, Left and Right step a frame, while the bar is shown.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QAction, QKeySequence, QMouseEvent
from PySide6.QtWidgets import (
    QComboBox,
    QLabel,
    QSlider,
    QStyle,
    QStyleOptionSlider,
    QToolBar,
    QToolButton,
    QWidget,
)

from eyes_of_gui.app.theme import state_style

SPEEDS: tuple[tuple[str, float], ...] = (
    ("0.25×", 0.25), ("0.5×", 0.5), ("1×", 1.0), ("2×", 2.0), ("5×", 5.0), ("10×", 10.0),
    ("max", math.inf),
)
"""The speeds offered, as (label, times real time); ``math.inf`` is as fast as possible."""
PLAY, PAUSE = "▶ Play", "❚❚ Pause"


def format_clock(t_s: float) -> str:
    """``m:ss.s`` (or ``h:mm:ss``) of a position in s."""
    if t_s >= 3600:
        hours, rest = divmod(int(t_s), 3600)
        return f"{hours}:{rest // 60:02d}:{rest % 60:02d}"
    minutes, seconds = divmod(max(t_s, 0.0), 60)
    return f"{int(minutes)}:{seconds:04.1f}"


class TimelineSlider(QSlider):
    """A slider that goes where it is clicked (QSlider steps a page towards the click: a click
    on a 20 s recording jumped ~2 s), then drags from there as from its handle."""

    def mousePressEvent(self, event: QMouseEvent) -> None:  # noqa: N802 (Qt override)
        if event.button() == Qt.MouseButton.LeftButton and self.maximum() > self.minimum():
            option = QStyleOptionSlider()
            self.initStyleOption(option)
            handle = self.style().subControlRect(QStyle.ComplexControl.CC_Slider, option,
                                                 QStyle.SubControl.SC_SliderHandle, self)
            if not handle.contains(event.position().toPoint()):
                groove = self.style().subControlRect(QStyle.ComplexControl.CC_Slider, option,
                                                     QStyle.SubControl.SC_SliderGroove, self)
                span = groove.width() - handle.width()
                at = round(event.position().x()) - groove.x() - handle.width() // 2
                self.setValue(QStyle.sliderValueFromPosition(
                    self.minimum(), self.maximum(), at, max(span, 1), option.upsideDown))
        super().mousePressEvent(event)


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
                                             "Previous frame (pauses; Left)",
                                             lambda: self._step(-1))
        self.play_button = self._button("playButton", PLAY, "Play or pause (Space)", None)
        self.play_button.setCheckable(True)
        # As wide as the wider of its two words: the bar never shifts under the mouse.
        metrics = self.play_button.fontMetrics()
        self.play_button.setFixedWidth(max(metrics.horizontalAdvance(text)
                                           for text in (PLAY, PAUSE)) + 16)
        self.play_button.toggled.connect(self._on_play_toggled)
        self.step_button = self._button("stepButton", "Frame ▶", "Next frame (pauses; Right)",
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
        self.slider = TimelineSlider(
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
        # The keys of a player, while the bar is shown (the MOVE keys are off in replay).
        self.key_actions = {
            name: self._key_action(name, key, slot) for name, key, slot in (
                ("replayPlayPauseAction", Qt.Key.Key_Space, self.play_button.toggle),
                ("replayStepBackAction", Qt.Key.Key_Left, self.step_back_button.click),
                ("replayStepAction", Qt.Key.Key_Right, self.step_button.click))}

    def _key_action(self, name: str, key: Qt.Key, slot: Callable[[], object]) -> QAction:
        action = QAction(name, self, objectName=name, shortcut=QKeySequence(key),
                         shortcutContext=Qt.ShortcutContext.WindowShortcut)
        action.triggered.connect(slot)
        # On a label of the bar (a tool bar makes a button of its own actions): a shortcut
        # of a widget in sight, so only while the bar is.
        self.position_label.addAction(action)
        return action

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
        self.play_button.setText(PAUSE if playing else PLAY)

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
        self.play_button.setText(PAUSE if playing else PLAY)
        self.play_toggled.emit(playing)

    def _step(self, direction: int) -> None:
        self.set_playing(False)
        self.step_requested.emit(direction)

    def _on_slider_value(self, value_ms: int) -> None:
        if not self.slider.isSliderDown():
            self.seek_requested.emit(value_ms / 1000)

    def _on_slider_released(self) -> None:
        self.seek_requested.emit(self.slider.value() / 1000)
