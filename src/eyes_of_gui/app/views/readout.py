"""Numeric readout, section (8) of the paper's interface: the decoded numbers (GUI thread).

Every field is a monospace QLabel of fixed size with an object name (``leftDxLabel``,
``pitchLabel``, ``linkStatsLabel``...), written only from the display timer's tick. A value
that is no longer true (the device stopped, the link closed) is greyed, its box's title says
since when, and its tooltip too (``set_stale``); a new value makes it current again. The boxes
scroll when the window is too short for them (``scrolling``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection
from dataclasses import dataclass

from PySide6.QtGui import QFontDatabase
from PySide6.QtWidgets import QFormLayout, QGridLayout, QGroupBox, QLabel, QVBoxLayout, QWidget

from eyes_of_gui.app.views.scrolling import scrolled
from eyes_of_gui.protocol.messages import (
    Attitude,
    DeviceMode,
    ErrorBits,
    FlowReport,
    FlowValid,
    Status,
    StatusFlags,
)

NO_VALUE = "—"
INVALID = "invalid"
FIELD_GROUPS: dict[str, tuple[str, ...]] = {
    "flow": ("leftDxLabel", "leftDyLabel", "rightDxLabel", "rightDyLabel", "fusedDxLabel",
             "fusedDyLabel", "rotationLabel", "correctionLabel", "correctionAngleLabel"),
    "frame": ("leftSqualLabel", "rightSqualLabel", "latencyLabel"),
    "attitude": ("pitchLabel", "rollLabel", "yawLabel"),
    "status": ("modeLabel", "flagsLabel", "errorsLabel"),
    "link": ("linkStatsLabel",),
}
"""The fields by where their values come from (FLOW, frames, ATTITUDE, STATUS, the link): what
goes stale goes stale together. The frame rates are worked out afresh each time: never stale."""


def format_px(value: float) -> str:
    return f"{value:+7.3f}"


def format_deg(value: float) -> str:
    return f"{value:+8.2f}°"


def describe_flags(flags: int, names: type[StatusFlags] | type[ErrorBits]) -> str:
    """``"RUNNING FLOW_ON"`` for the bits set, or ``"none"``."""
    parts = [bit.name for bit in names if flags & bit and bit.name]
    return " ".join(parts) if parts else "none"


@dataclass(frozen=True)
class LinkFigures:
    """What the link-statistics field shows, computed by the main window each second."""

    bytes_per_s: float
    messages: int
    """Messages decoded (every type: frames, telemetry, answers)."""
    crc_errors: int
    drops: int


class ReadoutPanel(QWidget):
    """Grid of labelled values; ``labels[name]`` is the QLabel with object name ``name``."""

    def __init__(self, parent: QWidget | None = None, *,
                 wall_clock_s: Callable[[], float] = time.time) -> None:
        """``wall_clock_s`` (s since the epoch) stamps each value, for "stale since"."""
        super().__init__(parent)
        self.setObjectName("readoutPanel")
        self._mono = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self._wall_clock_s = wall_clock_s
        self.labels: dict[str, QLabel] = {}
        self._tips: dict[str, str] = {}
        self._written_s: dict[str, float] = {}
        """When each field was last given a value (wall clock)."""
        self._box_of: dict[str, QGroupBox] = {}
        self._titles: dict[QGroupBox, str] = {}
        self._staleable = {name for names in FIELD_GROUPS.values() for name in names}
        """The fields that can go stale (the rates are worked out afresh: never)."""
        self._row_name: dict[str, str] = {}
        """A field's row label, to name it in its box's title when only it is stale."""

        flow_box = QGroupBox("Optical flow (px)", objectName="flowBox")
        grid = QGridLayout(flow_box)
        grid.addWidget(QLabel(""), 0, 0)
        grid.addWidget(QLabel("dx"), 0, 1)
        grid.addWidget(QLabel("dy"), 0, 2)
        grid.addWidget(QLabel("SQUAL"), 0, 3)
        for row, side in enumerate(("left", "right", "fused"), start=1):
            grid.addWidget(QLabel(side.capitalize()), row, 0)
            grid.addWidget(self._field(f"{side}DxLabel", "+00.000", f"{side} flow dx"), row, 1)
            grid.addWidget(self._field(f"{side}DyLabel", "+00.000", f"{side} flow dy"), row, 2)
            if side != "fused":
                grid.addWidget(
                    self._field(f"{side}SqualLabel", "000", f"{side} sensor surface quality"),
                    row, 3,
                )
        grid.addWidget(QLabel("Rotation"), 4, 0)
        grid.addWidget(
            self._field("rotationLabel", "+00.000", "left dy - right dy: rotation about x"),
            4, 1,
        )

        corr_box = QGroupBox("Correction (green arrow)", objectName="correctionBox")
        corr = QFormLayout(corr_box)
        corr.addRow("image", self._field(
            "correctionLabel", "dx +00.000 dy +00.000 px", "image-plane correction applied"))
        corr.addRow("gimbal", self._field(
            "correctionAngleLabel", "pitch +000.00° yaw +000.00°",
            "gimbal setpoint change for this frame"))

        att_box = QGroupBox("Attitude (IMU)", objectName="attitudeBox")
        att = QFormLayout(att_box)
        att.addRow("pitch", self._field("pitchLabel", "+0000.00°", "pitch from the MPU6050"))
        att.addRow("roll", self._field("rollLabel", "+0000.00°", "roll from the MPU6050"))
        att.addRow("yaw", self._field("yawLabel", "+0000.00°", "yaw from the MPU6050"))

        dev_box = QGroupBox("Device and link", objectName="deviceBox")
        dev = QFormLayout(dev_box)
        dev.addRow("mode", self._field("modeLabel", "STREAMING", "device mode from STATUS"))
        dev.addRow("flags", self._field(
            "flagsLabel", "RUNNING FLOW_ON TRACKING_ON", "STATUS flags", lines=2))
        dev.addRow("errors", self._field(
            "errorsLabel", "SENSOR_LEFT SENSOR_RIGHT IMU",
            "STATUS error bits; GIMBAL_LIMIT: an axis is held at its end stop (its *_LIMIT_DEG)",
            lines=2))
        dev.addRow("device", self._field(
            "deviceFpsLabel", "0000.0 fps (rx 0000.0)",
            "frame rate of the device (from STATUS) and of the frames received"))
        dev.addRow("display", self._field(
            "displayFpsLabel", "000.0 fps", "frames drawn per second by this window"))
        dev.addRow("frame→screen", self._field(
            "latencyLabel", "00000 ms (display 000.0 ms)",
            "this window's latency: from the start of a frame's acquisition on the device to it "
            "being shown; in brackets, from its last byte arriving to it being shown. The "
            "platform's own, from an event to the gimbal's correction under way, is longer "
            "(readout, flow, RC frame, gimbal): 452 ms in the paper profile, measured by "
            "eyes-of-emulator experiment timing (docs/tracking.md)"))
        dev.addRow("link", self._field(
            "linkStatsLabel", "0000.0 kB/s 0000000 messages",
            "bytes per second, messages decoded (frames, telemetry and answers), CRC errors, and "
            "drops: messages the device sent that never arrived intact", lines=2))

        contents = QWidget(objectName="readoutContents")
        layout = QVBoxLayout(contents)
        layout.setContentsMargins(4, 4, 4, 4)
        for box in (flow_box, corr_box, att_box, dev_box):
            layout.addWidget(box)
            self._titles[box] = box.title()
            form = box.layout()
            for label in box.findChildren(QLabel):
                if label.objectName() in self.labels:
                    self._box_of[label.objectName()] = box
                    row = form.labelForField(label) if isinstance(form, QFormLayout) else None
                    if isinstance(row, QLabel):
                        self._row_name[label.objectName()] = row.text()
        layout.addStretch(1)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        # On a short screen the boxes scroll; their fields are never squeezed or cut.
        outer.addWidget(scrolled(contents, keep_width=True))

    def _field(self, name: str, widest: str, tooltip: str, lines: int = 1) -> QLabel:
        label = QLabel(NO_VALUE, objectName=name, font=self._mono, toolTip=tooltip)
        metrics = label.fontMetrics()
        # A fixed size: new text never asks the window for a new layout, and the value
        # columns don't jitter.
        label.setFixedSize(
            metrics.horizontalAdvance(widest) + 4, metrics.lineSpacing() * lines + 2
        )
        label.setWordWrap(lines > 1)
        self.labels[name] = label
        self._tips[name] = tooltip
        return label

    def text(self, name: str) -> str:
        return self.labels[name].text()

    def is_stale(self, name: str) -> bool:
        """Whether the field shows a value that is no longer current (greyed)."""
        return not self.labels[name].isEnabled()

    def title_of(self, name: str) -> str:
        """The title of the box that holds the field (it says since when a value is stale)."""
        return self._box_of[name].title()

    def _set(self, name: str, text: str) -> None:
        """Show a value that is current now."""
        label = self.labels[name]
        if label.text() != text:
            label.setText(text)
        self._written_s[name] = self._wall_clock_s()
        if not label.isEnabled():
            self._mark(name, stale=False)
            self._retitle(self._box_of[name])

    def clear(self) -> None:
        """Every field back to "no value" (a new source: nothing of the previous one stays)."""
        self.clear_groups(FIELD_GROUPS)
        for name in ("deviceFpsLabel", "displayFpsLabel"):
            self._set(name, NO_VALUE)

    def clear_groups(self, groups: Collection[str]) -> None:
        """The fields of ``groups`` back to "no value", current."""
        for group in groups:
            for name in FIELD_GROUPS[group]:
                self._set(name, NO_VALUE)

    def set_stale(self, groups: Collection[str]) -> None:
        """Grey the values of ``groups`` (no longer true) and make the others current again;
        each box whose values are grey says since when, as do their tooltips."""
        stale = {name for group in groups for name in FIELD_GROUPS[group]}
        boxes = set()
        for names in FIELD_GROUPS.values():
            for name in names:
                grey = name in stale and self.labels[name].text() != NO_VALUE
                if self.labels[name].isEnabled() == grey:
                    self._mark(name, stale=grey)
                    boxes.add(self._box_of[name])
        for box in boxes:
            self._retitle(box)

    def _mark(self, name: str, *, stale: bool) -> None:
        label = self.labels[name]
        label.setEnabled(not stale)
        tip = self._tips[name]
        if stale and name in self._written_s:
            tip += f"\nNot current: last received at {_clock_text(self._written_s[name])}"
        label.setToolTip(tip)

    def _retitle(self, box: QGroupBox) -> None:
        """The box's title, with since when its grey values are stale."""
        shown = [name for name, holder in self._box_of.items()
                 if holder is box and name in self._staleable
                 and self.labels[name].text() != NO_VALUE]
        stale = [name for name in shown if self.is_stale(name) and name in self._written_s]
        times = [self._written_s[name] for name in stale]
        title = self._titles[box]
        if times and len(stale) < len(shown):
            # Only some of the box's values are old (after Stop: the latency, not the mode).
            which = ", ".join(self._row_name.get(name, "some values") for name in stale)
            title += f" — {which} stale since {_clock_text(max(times))}"
        elif times:
            title += f" — stale since {_clock_text(max(times))}"
        if box.title() != title:
            box.setTitle(title)

    def show_flow(self, report: FlowReport) -> None:
        valid = report.valid_flags
        pairs = (
            ("left", FlowValid.LEFT_VALID, report.left_dx, report.left_dy),
            ("right", FlowValid.RIGHT_VALID, report.right_dx, report.right_dy),
            ("fused", FlowValid.FUSED_VALID, report.fused_dx, report.fused_dy),
        )
        for side, bit, dx, dy in pairs:
            ok = bool(valid & bit)
            self._set(f"{side}DxLabel", format_px(dx) if ok else INVALID)
            self._set(f"{side}DyLabel", format_px(dy) if ok else INVALID)
        both = FlowValid.LEFT_VALID | FlowValid.RIGHT_VALID
        self._set("rotationLabel", format_px(report.rotation) if valid & both == both else INVALID)
        self._set(
            "correctionLabel",
            f"dx {format_px(report.correction_dx)} dy {format_px(report.correction_dy)} px",
        )
        self._set(
            "correctionAngleLabel",
            f"pitch {report.correction_pitch_deg:+7.2f}° yaw {report.correction_yaw_deg:+7.2f}°",
        )

    def show_squal(self, left: int, right: int) -> None:
        self._set("leftSqualLabel", f"{left:3d}")
        self._set("rightSqualLabel", f"{right:3d}")

    def show_attitude(self, attitude: Attitude) -> None:
        self._set("pitchLabel", format_deg(attitude.pitch_deg))
        self._set("rollLabel", format_deg(attitude.roll_deg))
        self._set("yawLabel", format_deg(attitude.yaw_deg))

    def show_status(self, status: Status) -> None:
        try:
            mode = DeviceMode(status.mode).name
        except ValueError:
            mode = f"mode {status.mode}"
        self._set("modeLabel", mode)
        self._set("flagsLabel", describe_flags(status.flags, StatusFlags))
        self._set("errorsLabel", describe_flags(status.error_bits, ErrorBits))

    def show_rates(
        self, device_fps: float | None, received_fps: float, display_fps: float
    ) -> None:
        device = NO_VALUE if device_fps is None else f"{device_fps:6.1f}"
        self._set("deviceFpsLabel", f"{device} fps (rx {received_fps:6.1f})")
        self._set("displayFpsLabel", f"{display_fps:5.1f} fps")

    def show_latency(self, latency_s: float | None, display_delay_s: float | None) -> None:
        if latency_s is None or display_delay_s is None:
            self._set("latencyLabel", NO_VALUE)
            return
        self._set(
            "latencyLabel", f"{latency_s * 1e3:5.0f} ms (display {display_delay_s * 1e3:5.1f} ms)"
        )

    def show_link(self, figures: LinkFigures) -> None:
        """Link statistics (only while the link is open; then they are current)."""
        self._set(
            "linkStatsLabel",
            f"{figures.bytes_per_s / 1e3:6.1f} kB/s {figures.messages:7d} messages\n"
            f"{figures.crc_errors:6d} CRC  {figures.drops:7d} drops",
        )


def _clock_text(t_s: float) -> str:
    """``HH:MM:SS`` of a wall-clock time, local."""
    return time.strftime("%H:%M:%S", time.localtime(t_s))
