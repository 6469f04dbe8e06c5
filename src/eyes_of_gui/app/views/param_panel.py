"""Device parameters panel: the device's own parameter list, edited, written, stored (GUI thread).

Built from what the device says (GET_PARAM_INFO 0..count-1, protocol 1.1); a device that can't
list its parameters gets the documented table ``PARAMS``, limited to the ids GET_PARAM answers,
and the panel says so. The buttons are the STorM32 BGC tool's: Read (everything back), Write
(the changed values, each one's answer, the value in force read back), Store, Restore defaults
and Load from flash (PARAM_STORAGE), and profiles on the PC (``param_profile``). The three
axes' PID gains, edited in the PID panel, belong to the set: Read, Write, Store and profiles
include them. The panel shows and edits; ``ParamJobs`` decides what to ask and what the answers
mean. It only asks for commands (``command_requested``, at most four in flight); every command
result is fed to ``show_result``; ``message`` is a line for the status bar.
"""

from __future__ import annotations

import re
from datetime import datetime
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QMessageBox,
    QScrollArea,
    QSizePolicy,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.model.param_jobs import ParamJobs
from eyes_of_gui.app.model.param_profile import (
    SUFFIX,
    DeviceName,
    Profile,
    ProfileError,
    plan_profile,
    read_profile,
    write_profile,
)
from eyes_of_gui.app.model.param_table import (
    DeviceParams,
    ParamEntry,
    PidSteps,
    pid_steps,
    pid_text,
)
from eyes_of_gui.app.model.words import counted
from eyes_of_gui.app.theme import outcome_style, state_style
from eyes_of_gui.app.views.button_bar import button_bar
from eyes_of_gui.app.views.elided_label import ElidedLabel
from eyes_of_gui.app.views.param_editors import ParamRow
from eyes_of_gui.app.views.pid_panel import PidPanel
from eyes_of_gui.protocol.messages import (
    Axis,
    Capability,
    Command,
    HelloReply,
    PidValues,
    SetPid,
    StorageAction,
)

_IGNORED = QSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
UNKNOWN_DEVICE = DeviceName("a device that did not say its name", "?", "?")
_HEADERS = ("parameter", "value", "range", "on the device", "compared", "", "description")
COMPARE_COLUMN = 4
_NO_STORAGE = ("this device can't store parameters in its flash (no PARAM_STORAGE: an older "
               "firmware, protocol 1.0)")
_DOING = {StorageAction.STORE: "Storing", StorageAction.DEFAULTS: "Restoring the defaults",
          StorageAction.LOAD: "Loading from flash"}


class ParamPanel(QWidget):
    """The device's parameters, their editors and the Read / Write / Store buttons."""

    command_requested = Signal(object)
    message = Signal(str)
    show_pid_requested = Signal()

    def __init__(self, parent: QWidget | None = None, *,
                 pid_panel: PidPanel | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("paramPanel")
        self._pid_panel = pid_panel
        self.jobs = ParamJobs(self.command_requested.emit, self)
        self.rows: dict[int, ParamRow] = {}
        self._device = UNKNOWN_DEVICE
        self._connected = False
        self._keep_edits = False
        """The read running keeps the editors' edits (a reconnection's), showing the device's
        values beside them."""
        self._last_dir = ""
        self._before_defaults: tuple[dict[int, int], dict[Axis, PidSteps]] | None = None
        """The values and PID gains in force before the last Restore defaults (its undo)."""
        self.defaults_question: QMessageBox | None = None

        # One line each (the whole text in the tooltip when cut), so a 1024x600 screen's
        # short dock still shows rows of the table.
        self.source_label = ElidedLabel("Not connected: connect to read the device's parameters.",
                                        objectName="paramSourceLabel", sizePolicy=_IGNORED)
        self.read_button = self._button("paramReadButton", "Read",
                                        "Read every parameter and PID gain from the device")
        self.write_button = self._button(
            "paramWriteButton", "Write",
            "Send the changed values (bold) and PID gains; each is read back as in force")
        self.store_button = self._button(
            "paramStoreButton", "Store",
            "Store the parameters and PID gains in force in the device's flash (kept over a "
            "restart)")
        self.defaults_button = self._button(
            "paramDefaultsButton", "Restore defaults",
            "Put the factory defaults in force (the flash keeps what it has), then read back")
        self.load_flash_button = self._button(
            "paramLoadFlashButton", "Load from flash",
            "Put the values stored in the flash in force, then read back")
        self.save_profile_button = self._button(
            "paramSaveProfileButton", "Save profile…",
            "Save the values shown and the PID gains to a file on this PC")
        self.load_profile_button = self._button(
            "paramLoadProfileButton", "Load profile…",
            "Show the values of a profile file in the editors; Write sends them")
        self.undo_defaults_button = self._button(
            "paramUndoDefaultsButton", "Undo defaults",
            "Put back the values and PID gains read before the last Restore defaults")
        self.compare_button = self._button(
            "paramCompareButton", "Compare…",
            "Compare the device's values with a profile file: its values in a column, red "
            "where they differ")
        self.pid_button = self._button("paramPidButton", "PID gains…",
                                       "Edit the PID gains in the PID panel")
        self._storage_buttons = (self.store_button, self.defaults_button, self.load_flash_button)
        self._base_tips = {b: b.toolTip() for b in self._storage_buttons}

        # One row: the device's buttons, then the files'; those that don't fit behind "»".
        buttons = button_bar(
            "paramButtonBar",
            (self.read_button, self.write_button, self.store_button, self.defaults_button,
             self.undo_defaults_button, self.load_flash_button),
            (self.save_profile_button, self.load_profile_button, self.compare_button,
             self.pid_button))

        self._grid_host = QWidget(objectName="paramGrid")
        self._grid = QGridLayout(self._grid_host)
        self._grid.setColumnStretch(5, 1)
        self._grid.setColumnStretch(6, 2)
        for col, text in enumerate(_HEADERS):
            header = QLabel(text)
            bold = header.font()
            bold.setBold(True)
            header.setFont(bold)
            self._grid.addWidget(header, 0, col)
            if col == COMPARE_COLUMN:
                self.compare_header = header
                header.setVisible(False)
        self._grid.setRowStretch(1, 1)
        self.scroll = QScrollArea(objectName="paramScroll", widgetResizable=True)
        self.scroll.setWidget(self._grid_host)

        self.pid_label = ElidedLabel("", objectName="paramPidLabel", sizePolicy=_IGNORED,
                                     toolTip="The PID gains in force on the device, as last "
                                             "read; edited in the PID panel")
        self.status_label = ElidedLabel("", objectName="paramStatusLabel", sizePolicy=_IGNORED)

        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        lines = QHBoxLayout()
        lines.addWidget(self.status_label, stretch=1)
        lines.addWidget(self.pid_label, stretch=1)
        layout.addWidget(self.source_label)
        layout.addWidget(buttons)
        layout.addWidget(self.scroll, stretch=1)
        layout.addLayout(lines)

        self.read_button.clicked.connect(self.read_all)
        self.write_button.clicked.connect(self.write_changed)
        self.store_button.clicked.connect(lambda: self._storage(StorageAction.STORE))
        self.defaults_button.clicked.connect(self.ask_restore_defaults)
        self.undo_defaults_button.clicked.connect(self.undo_defaults)
        self.load_flash_button.clicked.connect(lambda: self._storage(StorageAction.LOAD))
        self.save_profile_button.clicked.connect(self.ask_save_profile)
        self.load_profile_button.clicked.connect(self.ask_load_profile)
        self.compare_button.clicked.connect(self.ask_compare_profile)
        self.pid_button.clicked.connect(self.show_pid_requested.emit)
        self.show_pids()
        self._update_buttons()

    def _button(self, name: str, text: str, tooltip: str) -> QToolButton:
        # Tool buttons, as wide as their words (a push button is 80 px at least): the rows
        # fit beside the readout on a 1024 px screen.
        return QToolButton(text=text, objectName=name, toolTip=tooltip,
                           toolButtonStyle=Qt.ToolButtonStyle.ToolButtonTextOnly)

    # ------------------------------------------------------------------ the device

    @property
    def params(self) -> DeviceParams:
        """The list, values and PID gains last read from the device."""
        return self.jobs.params

    @property
    def busy(self) -> bool:
        return self.jobs.busy

    def set_device(self, info: HelloReply | None) -> None:
        """A new device is connected (``info``: its handshake, None if it gave none): nothing
        of the previous one stays; ``read_all`` reads this one's list."""
        if info is None:
            self.jobs.new_device(int(Capability.PARAMS | Capability.PID))
            self._device = UNKNOWN_DEVICE
        else:
            self.jobs.new_device(info.capabilities)
            self._device = DeviceName(info.device_name, info.firmware_version,
                                      f"{info.protocol_major}.{info.protocol_minor}")
        self._before_defaults = None
        self._rebuild([])
        self.source_label.setText(f"{self._device}: parameters not read yet.")
        self.source_label.setStyleSheet("")
        self.status_label.clear()
        self.show_pids()

    def set_connected(self, connected: bool) -> None:
        """With no device to command, what is shown stays (as last read) but nothing is sent."""
        self._connected = connected
        if not connected:
            self.jobs.cancel()
            self._keep_edits = False
        if self.rows:
            self._show_source()
        self._update_buttons()

    def _update_buttons(self) -> None:
        can = self.jobs.can
        ready = self._connected and not self.jobs.busy
        self.read_button.setEnabled(ready and (can(Capability.PARAMS) or can(Capability.PID)))
        self.write_button.setEnabled(ready and (bool(self.rows) or bool(self.params.pids)))
        for button in self._storage_buttons:
            button.setEnabled(ready and can(Capability.PARAM_STORAGE))
            tip = self._base_tips[button]
            if self._connected and not can(Capability.PARAM_STORAGE):
                tip += f"\nUnavailable: {_NO_STORAGE}"
            button.setToolTip(tip)
        self.undo_defaults_button.setEnabled(ready and self._before_defaults is not None)
        self.save_profile_button.setEnabled(bool(self.rows) or bool(self.params.pids))
        self.load_profile_button.setEnabled(ready and bool(self.rows))
        self.compare_button.setEnabled(bool(self.rows))
        for row in self.rows.values():
            row.editor.setEnabled(self._connected)

    # ------------------------------------------------------------------ the buttons

    def _started(self, started: bool, what: str) -> None:
        if started and self.jobs.busy:
            self.status_label.setText(f"{what}…")
            self.status_label.setStyleSheet(outcome_style("pending"))
        self._update_buttons()

    def read_all(self, *, announce: bool = True, keep_edits: bool = False) -> None:
        """Read the parameter list (or the documented one) and the PID gains back; with
        ``announce`` False (on connecting) the status bar hears only of what went wrong; with
        ``keep_edits`` (the same device back after an unplug) edits not written stay."""
        if self._connected and not self.jobs.busy:
            self._keep_edits = keep_edits
            self._started(self.jobs.read(announce=announce), "Reading")

    def write_changed(self) -> None:
        """Send every changed value and PID gain; each answer is shown on its row."""
        changed = {row.entry.param_id: row.value() for row in self.rows.values() if row.changed}
        pids = self._pid_changes()
        if not changed and not pids:
            self._say("Nothing to write: every value shown is the one in force on the device.",
                      "ack")
            return
        if not self._connected or self.jobs.busy:
            return
        for param_id in changed:
            self.rows[param_id].mark("pending", "writing…")
        self._started(self.jobs.write(changed, pids), "Writing")

    def _pid_changes(self) -> list[Command]:
        """SET_PID for each axis whose PID panel boxes differ from the gains last read."""
        if self._pid_panel is None or not self.jobs.can(Capability.PID):
            return []
        commands: list[Command] = []
        for axis in Axis:
            command = self._pid_panel.command_for(axis)
            known = self.params.pids.get(axis)
            if known is not None and pid_steps(command) != known:
                commands.append(command)
        return commands

    def ask_restore_defaults(self) -> None:
        """Ask before putting the factory defaults in force (``defaults_question``, window
        modal); Undo defaults can put back what was in force."""
        if not self._connected or self.jobs.busy:
            return
        box = QMessageBox(QMessageBox.Icon.Question, "Restore defaults",
                          f"Put the factory defaults in force on {self._device.name}?",
                          QMessageBox.StandardButton.Cancel, self)
        box.setObjectName("restoreDefaultsQuestion")
        box.setInformativeText("Every parameter and PID gain goes back to its default; the "
                               "flash keeps what it has. Undo defaults puts back the values "
                               "in force now.")
        restore = box.addButton("Restore defaults", QMessageBox.ButtonRole.AcceptRole)
        box.setDefaultButton(QMessageBox.StandardButton.Cancel)
        box.setWindowModality(Qt.WindowModality.WindowModal)
        box.finished.connect(lambda _: self._defaults_answered(box.clickedButton() is restore))
        self.defaults_question = box
        box.open()

    def _defaults_answered(self, restore: bool) -> None:
        self.defaults_question = None
        if not restore:
            self._say("Restore defaults cancelled: nothing changed.", "ack", announce=False)
            return
        self._before_defaults = (dict(self.params.values), dict(self.params.pids))
        self._storage(StorageAction.DEFAULTS)

    def undo_defaults(self) -> None:
        """Write back the values and PID gains in force before the last Restore defaults."""
        if self._before_defaults is None or not self._connected or self.jobs.busy:
            return
        values, pids = self._before_defaults
        changed = {param_id: value for param_id, value in values.items()
                   if param_id in self.rows and self.params.values.get(param_id) != value}
        gains = [SetPid(int(axis), *steps) for axis, steps in pids.items()
                 if self.params.pids.get(axis) != steps]
        self._before_defaults = None
        if not changed and not gains:
            self._say("Nothing to undo: the values in force are those before the defaults.",
                      "ack")
            self._update_buttons()
            return
        for param_id in changed:
            self.rows[param_id].mark("pending", "writing…")
        self._started(self.jobs.write(changed, gains), "Putting back the values before the "
                                                      "defaults")

    def _storage(self, action: StorageAction) -> None:
        if not self._connected:
            return
        unwritten = sum(row.changed for row in self.rows.values()) + len(self._pid_changes())
        self._started(self.jobs.storage(action, unwritten), _DOING[action])

    # ------------------------------------------------------------------ answers

    def owns(self, command: Any) -> bool:
        """Whether ``command`` is one of this panel's, still unanswered."""
        return self.jobs.owns(command)

    def show_result(self, result: Any) -> None:
        """Feed every command result (PID gains are noted whoever asked)."""
        self.jobs.show_result(result)

    def show_device_value(self, param_id: int, value: int) -> None:
        row = self.rows.get(param_id)
        if row is not None:
            row.set_device_value(value, keep_edit=self._keep_edits)

    def mark(self, param_id: int, outcome: str, text: str, tooltip: str) -> None:
        row = self.rows.get(param_id)
        if row is not None:
            row.mark(outcome, text, tooltip)

    def show_list(self, entries: list[ParamEntry], values: dict[int, int]) -> None:
        """Build the editors from the list a read brought, or refresh their values."""
        if [row.entry for row in self.rows.values()] != entries:
            self._rebuild(entries)
        for row in self.rows.values():
            row.mark("", "")
        for param_id, value in values.items():
            self.show_device_value(param_id, value)
        self._show_source()

    def finished(self, summary: str, ok: bool, announce: bool) -> None:
        self._keep_edits = False
        self._update_buttons()
        self._say(summary, "ack" if ok else "nak", announce=announce)

    def _rebuild(self, entries: list[ParamEntry]) -> None:
        self.compare_header.setVisible(False)
        self._grid.setRowStretch(len(self.rows) + 1, 0)
        for row in self.rows.values():
            for widget in row.widgets:
                self._grid.removeWidget(widget)
                widget.deleteLater()
            row.deleteLater()
        self.rows = {}
        for i, entry in enumerate(entries, start=1):
            row = ParamRow(entry, self)
            for col, widget in enumerate(row.widgets):
                self._grid.addWidget(widget, i, col)
            row.edited.connect(self._update_buttons)
            self.rows[entry.param_id] = row
        self._grid.setRowStretch(len(entries) + 1, 1)
        self._update_buttons()

    def _show_source(self) -> None:
        n = len(self.rows)
        if self.params.documented:
            text = (f"{self._device} can't list its parameters: these {n} are the documented "
                    "ones (docs/protocol.md section 12) that it answers; ranges and defaults "
                    "are the documentation's.")
        else:
            text = f"{n} parameters, as {self._device} lists them."
        if not self.jobs.can(Capability.PARAM_STORAGE):
            text += f" Store, Restore defaults and Load from flash are off: {_NO_STORAGE}."
        if not self._connected:
            text += " Not connected: the values are as last read."
        self.source_label.setText(text)
        self.source_label.setStyleSheet(state_style("warn") if self.params.documented else "")

    def show_pids(self) -> None:
        pids = self.params.pids
        known = "; ".join(f"{axis.name.lower()} {pid_text(pids[axis])}" for axis in Axis
                          if axis in pids)
        self.pid_label.setText(
            f"PID gains on the device: {known or 'not read yet'}. They are edited in the PID "
            "panel and belong to the set: Read, Write, Store and profiles include them.")

    def _say(self, text: str, outcome: str, *, announce: bool = True) -> None:
        """``outcome``: a command outcome ("ack", "nak"...) or "warn"."""
        self.status_label.setText(text)
        self.status_label.setStyleSheet(state_style("warn") if outcome == "warn"
                                        else outcome_style(outcome))
        if announce:
            self.message.emit(text)

    # ------------------------------------------------------------------ profiles

    def profile(self) -> Profile:
        """The values shown and the PID gains (the PID panel's boxes), as a profile."""
        pids = dict(self.params.pids)
        if self._pid_panel is not None and pids:
            pids = {axis: pid_steps(self._pid_panel.command_for(axis)) for axis in Axis}
        return Profile(self._device, {row.entry.name: row.value() for row in self.rows.values()},
                       pids)

    def save_profile(self, path: str | Path) -> bool:
        profile = self.profile()
        try:
            write_profile(path, profile)
        except OSError as exc:
            self._say(f"Profile not saved: {Path(path).name}: {exc.strerror or exc}", "nak")
            return False
        edited = sum(row.changed for row in self.rows.values())
        unwritten = f"; {edited} of them edited, not on the device yet" if edited else ""
        self._say(f"Saved {len(profile.params)} parameters and {len(profile.pids)} PID axes to "
                  f"{Path(path).name}{unwritten}.", "ack")
        return True

    def load_profile(self, path: str | Path) -> bool:
        """Show a profile's values in the editors (Write sends them); refused whole when one
        is outside this device's range."""
        name = Path(path).name
        try:
            profile = read_profile(path)
        except ProfileError as exc:
            self._say(f"Profile not loaded: {exc}.", "nak")
            return False
        plan = plan_profile(profile, self.params, self._device)
        other = f" Note: {plan.other_device}." if plan.other_device else ""
        if not plan.ok:
            self._say(f"Profile {name} not loaded, nothing changed: "
                      f"{'; '.join(plan.refused)}.{other}", "nak")
            return False
        for param_id, value in plan.values.items():
            self.rows[param_id].show_value(value, edit=True)
        if self._pid_panel is not None:
            for axis, steps in plan.pids.items():
                self._pid_panel.show_pid(PidValues(int(axis), *steps))
        changed = sum(row.changed for row in self.rows.values()) + len(self._pid_changes())
        skipped = (f" Left out {counted(len(plan.skipped), 'parameter')} this device does "
                   f"not list: {', '.join(plan.skipped)}." if plan.skipped else "")
        self._update_buttons()
        differ = "differs" if changed == 1 else "differ"
        # Loaded, but not all of it, or from another device: a warning, not a success.
        self._say(f"Loaded profile {name}: {counted(changed, 'value')} {differ} from the device"
                  f" - press Write to send them.{skipped}{other}",
                  "warn" if other or skipped else "ack")
        return True

    def compare_profile(self, path: str | Path) -> int | None:
        """Show a profile's values beside the device's (the "compared" column, red where they
        differ), changing nothing; returns how many differ (None: the file can't be read)."""
        name = Path(path).name
        try:
            profile = read_profile(path)
        except ProfileError as exc:
            self._say(f"Not compared: {exc}.", "nak")
            return None
        self.compare_header.setText(f"in {name}")
        self.compare_header.setVisible(True)
        differ = [row.entry.name for row in self.rows.values()
                  if row.show_compared(profile.params.get(row.entry.name), name)]
        missing = sum(row.entry.name not in profile.params for row in self.rows.values())
        extra = [n for n in profile.params if self.params.by_name(n) is None]
        parts = [f"{counted(len(differ), 'parameter')} of {len(self.rows)} "
                 f"{'differs' if len(differ) == 1 else 'differ'} from {name}"
                 + (f": {', '.join(differ)}" if differ else "")]
        if missing:
            parts.append(f"{counted(missing, 'parameter')} not in it")
        if extra:
            parts.append(f"it has {counted(len(extra), 'parameter')} this device does not "
                         f"list: {', '.join(extra)}")
        self._say("; ".join(parts) + ".", "warn" if differ or extra else "ack")
        return len(differ)

    def ask_compare_profile(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Compare with a parameter profile",
                                              self._last_dir or str(Path.home()),
                                              f"Parameter profiles (*{SUFFIX});;JSON (*.json)")
        if path:
            self._last_dir = str(Path(path).parent)
            self.compare_profile(path)

    def ask_save_profile(self) -> None:
        stem = re.sub(r"[^A-Za-z0-9]+", "-", self._device.name).strip("-").lower() or "device"
        default = Path(self._last_dir or Path.home()) / (
            f"{stem}-{datetime.now():%Y%m%d-%H%M%S}{SUFFIX}")
        path, _ = QFileDialog.getSaveFileName(self, "Save parameter profile", str(default),
                                              f"Parameter profiles (*{SUFFIX});;JSON (*.json)")
        if path:
            self._last_dir = str(Path(path).parent)
            self.save_profile(path)

    def ask_load_profile(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Load parameter profile",
                                              self._last_dir or str(Path.home()),
                                              f"Parameter profiles (*{SUFFIX});;JSON (*.json)")
        if path:
            self._last_dir = str(Path(path).parent)
            self.load_profile(path)

