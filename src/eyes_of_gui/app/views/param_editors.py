"""One parameter's row in the parameter panel: its name, editor, range and device value (GUI
thread).

The editor follows the parameter's kind: a spin box bounded by the device's min..max (a value
outside can't be typed, so it can't be sent), a check box for BOOL, a combo box of the values
an ENUM's description names. ``set_device_value`` shows the value in force on the device and
puts it in the editor; the row is ``changed`` once edited (by hand, or by a profile) to another
value than that. The mouse
wheel changes an editor only once it has the focus, so scrolling the list changes nothing.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QWheelEvent
from PySide6.QtWidgets import QCheckBox, QComboBox, QLabel, QSizePolicy, QSpinBox, QWidget

from eyes_of_gui.app.model.param_table import ParamEntry
from eyes_of_gui.app.theme import outcome_style
from eyes_of_gui.app.views.elided_label import ElidedLabel
from eyes_of_gui.protocol.messages import ParamKind

MIN_CHOICE_CHARS = 18
"""An ENUM's list is this wide (its names show whole when it opens), so a long name doesn't
widen the value column."""


class ParamRow(QObject):
    """The widgets of one parameter; ``edited`` when the user changes the editor."""

    edited = Signal(int)

    def __init__(self, entry: ParamEntry, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.entry = entry
        self.device_value: int | None = None
        self._edited = False
        tip = entry.tooltip()
        key = entry.name.lower()
        self.name_label = QLabel(entry.name, objectName=f"{key}NameLabel", toolTip=tip)
        self.editor = _make_editor(entry)
        self.editor.setObjectName(f"{key}Editor")
        self.editor.setToolTip(tip)
        self.editor.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.range_label = QLabel(entry.range_text if entry.kind is ParamKind.INT else "",
                                  objectName=f"{key}RangeLabel", toolTip=tip)
        self.device_label = QLabel("—", objectName=f"{key}DeviceLabel",
                                   toolTip="The value in force on the device, as last read")
        # The device's description in the table, one line (the whole in the tooltip).
        self.description_label = ElidedLabel(entry.description, objectName=f"{key}DescriptionLabel",
                                             toolTip=tip)
        self.description_label.setSizePolicy(QSizePolicy.Policy.Ignored,
                                             QSizePolicy.Policy.Preferred)
        self.compare_label = QLabel("", objectName=f"{key}CompareLabel", visible=False)
        self.status_label = QLabel("", objectName=f"{key}StatusLabel")
        # As wide as the panel leaves it (the tooltip holds the whole sentence).
        self.status_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        if isinstance(self.editor, QSpinBox):
            self.editor.valueChanged.connect(self._on_edit)
        elif isinstance(self.editor, QCheckBox):
            self.editor.toggled.connect(self._on_edit)
        else:
            self.editor.currentIndexChanged.connect(self._on_edit)

    @property
    def widgets(self) -> tuple[QWidget, ...]:
        return (self.name_label, self.editor, self.range_label, self.device_label,
                self.compare_label, self.status_label, self.description_label)

    def show_compared(self, value: int | None, source: str) -> bool:
        """Show what ``source`` (a profile file) holds for this parameter beside the device's
        value, red where they differ; None: it holds none. Returns whether they differ."""
        self.compare_label.setVisible(True)
        if value is None:
            self.compare_label.setText("—")
            self.compare_label.setToolTip(f"{source} has no value for {self.entry.name}")
            self.compare_label.setStyleSheet("")
            return False
        differs = self.device_value is not None and value != self.device_value
        self.compare_label.setText(self.entry.value_text(value))
        self.compare_label.setToolTip(
            f"{source}: {self.entry.value_text(value)}"
            + (f"; the device has {self.entry.value_text(self.device_value)}"
               if differs and self.device_value is not None else ", as on the device"))
        self.compare_label.setStyleSheet(outcome_style("nak") if differs else "")
        return differs

    def value(self) -> int:
        editor = self.editor
        if isinstance(editor, QSpinBox):
            return editor.value()
        if isinstance(editor, QCheckBox):
            return int(editor.isChecked())
        data = editor.currentData()
        return int(data) if data is not None else self.entry.minimum

    def show_value(self, value: int, *, edit: bool = False) -> None:
        """Put ``value`` in the editor (clamped to what the editor can hold); as an ``edit``
        (a profile's value) or not (the device's)."""
        self._edited = edit
        editor = self.editor
        editor.blockSignals(True)
        try:
            if isinstance(editor, QSpinBox):
                editor.setValue(value)
            elif isinstance(editor, QCheckBox):
                editor.setChecked(bool(value))
            else:
                index = editor.findData(value)
                editor.setCurrentIndex(index if index >= 0 else 0)
        finally:
            editor.blockSignals(False)
        self._show_changed()

    def set_device_value(self, value: int, *, keep_edit: bool = False) -> None:
        """The value in force on the device: shown beside the editor and put in it (not over
        an edit, with ``keep_edit``)."""
        self.device_value = value
        text = self.entry.value_text(value)
        if not self.entry.contains(value):
            text += " (outside its range)"
        self.device_label.setText(text)
        if keep_edit and self._edited:
            self._show_changed()
        else:
            self.show_value(value)

    @property
    def changed(self) -> bool:
        """Edited to a value the device does not have in force."""
        return (self._edited and self.device_value is not None
                and self.value() != self.device_value)

    def mark(self, outcome: str, text: str, tooltip: str = "") -> None:
        """Say in the row's last column what became of it (``outcome``: its colour)."""
        self.status_label.setText(text)
        self.status_label.setToolTip(tooltip or text)
        self.status_label.setStyleSheet(outcome_style(outcome) if outcome else "")

    def _on_edit(self, *_: object) -> None:
        self._edited = True
        self._show_changed()
        self.edited.emit(self.entry.param_id)

    def _show_changed(self) -> None:
        font = self.name_label.font()
        if font.bold() != self.changed:
            font.setBold(self.changed)
            self.name_label.setFont(font)
        if self.changed:
            self.mark("pending", "edited: Write sends it")
        elif self.status_label.text() == "edited: Write sends it":
            self.mark("", "")


class _SpinBox(QSpinBox):
    def wheelEvent(self, event: QWheelEvent) -> None:  # noqa: N802 (Qt override)
        if self.hasFocus():
            super().wheelEvent(event)
        else:
            event.ignore()  # the list scrolls instead


class _ComboBox(QComboBox):
    def wheelEvent(self, event: QWheelEvent) -> None:  # noqa: N802 (Qt override)
        if self.hasFocus():
            super().wheelEvent(event)
        else:
            event.ignore()


def _make_editor(entry: ParamEntry) -> QSpinBox | QCheckBox | QComboBox:
    if entry.kind is ParamKind.BOOL and (entry.minimum, entry.maximum) == (0, 1):
        return QCheckBox("on")
    choices = entry.choices
    if choices is not None:
        combo = _ComboBox(minimumContentsLength=MIN_CHOICE_CHARS)
        combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        for value, name in choices.items():
            combo.addItem(f"{value}: {name}" if name else str(value), value)
        return combo
    spin = _SpinBox(minimum=entry.minimum, maximum=entry.maximum)
    # Left: where a narrow dock clips the editor on its right, the value still shows.
    spin.setAlignment(Qt.AlignmentFlag.AlignLeft)
    if entry.unit_text:
        spin.setSuffix(f" {entry.unit_text}")
    return spin
