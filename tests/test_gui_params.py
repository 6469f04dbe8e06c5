"""The Device parameters panel in a real, shown window against the emulator, driven as a person
would: Read, type a value, Write, see the device's value change; Store, Restore defaults, Load
from flash; save and load a profile; a value out of range can't be typed or loaded; a 1.0
device falls back to the documented list and says so. Also the roll buttons, shown only for a
device that moves on roll. Run under Xvfb too (``pytest-xvfb``)."""

from __future__ import annotations

import json

import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtWidgets import QScrollArea

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.param_jobs import ParamJobs
from eyes_of_gui.app.model.param_profile import FORMAT, VERSION
from eyes_of_gui.app.model.param_table import enum_names
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.theme import STATE_COLOURS
from eyes_of_gui.app.views import param_panel
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol.commands import CommandResult
from eyes_of_gui.protocol.messages import (
    PARAMS,
    Axis,
    Capability,
    Direction,
    GetParam,
    GetParamInfo,
    Move,
    NakCode,
    ParamId,
    ParamInfo,
    ParamValue,
    SetParam,
)
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.device import binding as identity

WAIT_MS = 10_000
SPEED = ParamId.SPEED_LIMIT_DPS


def _url(tmp_path, *extra: str) -> str:
    query = "&".join(("seed=1", "timing=fast", "fps=60", "mode=idle",
                      f"flash={tmp_path / 'flash.json'}", *extra))
    return f"emulator://?{query}"


def _open(qtbot, settings, url: str) -> MainWindow:
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    window.activateWindow()
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.open_target(StartTarget(url, "test", True))
    qtbot.waitUntil(lambda: not window.params.busy and bool(window.params.rows),
                    timeout=WAIT_MS)
    window.params_dock.show()
    window.params_dock.raise_()
    return window


@pytest.fixture
def window(qtbot, settings, tmp_path):
    window = _open(qtbot, settings, _url(tmp_path))
    yield window
    window.close()


def _emulator(window):
    """The emulated device behind the window's port (through the recording and console taps)."""
    port = window.bridge._link._transport
    for _ in range(4):
        emulator = getattr(port, "emulator", None)
        if emulator is not None:
            return emulator
        port = getattr(port, "_inner", None)
    raise AssertionError("no emulator behind the port")


def _rebooted(emulator) -> Emulator:
    """A device booted from the emulator's flash file: what STORE kept."""
    return Emulator(EmulatorConfig.from_query(f"seed=1&flash={emulator.config.flash}"))


def _click(qtbot, window, button) -> None:
    """Click a panel button and wait for its job to end."""
    assert button.isEnabled(), button.objectName()
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not window.params.busy, timeout=WAIT_MS)


def _answer_defaults(qtbot, window, answer: str) -> None:
    """Click Restore defaults and answer its question with the button reading ``answer``."""
    panel = window.params
    qtbot.mouseClick(panel.defaults_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.defaults_question is not None
                    and panel.defaults_question.isVisible(), timeout=WAIT_MS)
    box = panel.defaults_question
    (button,) = [b for b in box.buttons() if b.text().replace("&", "") == answer]
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.defaults_question is None and not panel.busy,
                    timeout=WAIT_MS)


def _scroll_to(widget) -> None:
    """Scroll the list (if it is in one) until ``widget`` shows, as a person would."""
    parent = widget.parentWidget()
    while parent is not None and not isinstance(parent, QScrollArea):
        parent = parent.parentWidget()
    if parent is not None:
        parent.ensureWidgetVisible(widget)


def _type_into(qtbot, spin, text: str) -> None:
    """Click into a spin box, select what it holds and type ``text``, then Enter."""
    _scroll_to(spin)
    qtbot.mouseClick(spin.lineEdit(), Qt.MouseButton.LeftButton)
    qtbot.waitUntil(spin.hasFocus, timeout=WAIT_MS)
    qtbot.keyClick(spin.lineEdit(), Qt.Key.Key_A, Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClicks(spin.lineEdit(), text)
    qtbot.keyClick(spin.lineEdit(), Qt.Key.Key_Return)


def test_the_panel_is_the_devices_own_list(window):
    panel = window.params
    assert [row.entry.param_id for row in panel.rows.values()] == list(PARAMS)
    assert "lists them" in panel.source_label.text()
    speed = panel.rows[SPEED]
    assert type(speed.editor).__name__ == "_SpinBox"
    assert (speed.editor.minimum(), speed.editor.maximum()) == (0, 100)
    assert speed.device_label.text() == "40 deg/s"
    assert "largest gimbal setpoint speed" in speed.editor.toolTip()
    assert type(panel.rows[ParamId.MOTOR_YAW_ON].editor).__name__ == "QCheckBox"
    track = panel.rows[ParamId.TRACK_CONTROL].editor  # the tracking law is chosen here
    assert [track.itemText(i) for i in range(track.count())] == [
        "0: paper (attitude + gain x flow)", "1: predictive (alpha-beta)"]
    assert "PID gains on the device: pitch P" in panel.pid_label.text()
    assert all(b.isEnabled() for b in (panel.store_button, panel.defaults_button,
                                       panel.load_flash_button))


def test_read_write_store_defaults_and_load_from_flash(qtbot, window):
    panel, emulator = window.params, _emulator(window)
    emulator.firmware.set_param(SPEED, 33)  # changed behind the panel's back
    _click(qtbot, window, panel.read_button)
    assert panel.status_label.text() == (
        f"Read {len(PARAMS)} parameters and the PID gains of 3 axes back.")
    assert panel.rows[SPEED].editor.value() == 33

    _type_into(qtbot, panel.rows[SPEED].editor, "55")
    assert panel.rows[SPEED].changed
    assert panel.rows[SPEED].name_label.font().bold()
    motor = panel.rows[ParamId.MOTOR_ROLL_ON].editor
    _scroll_to(motor)
    qtbot.mouseClick(motor, Qt.MouseButton.LeftButton, pos=QPoint(8, motor.height() // 2))
    assert not motor.isChecked()
    track = panel.rows[ParamId.TRACK_CONTROL].editor
    _scroll_to(track)
    track.setFocus(Qt.FocusReason.TabFocusReason)
    qtbot.waitUntil(track.hasFocus, timeout=WAIT_MS)
    qtbot.keyClick(track, Qt.Key.Key_Up)  # predictive -> paper, and no MOVE
    assert track.currentData() == 0
    assert emulator.param(SPEED) == 33

    _click(qtbot, window, panel.write_button)
    assert emulator.param(SPEED) == 55
    assert emulator.param(ParamId.MOTOR_ROLL_ON) == 0
    assert emulator.param(ParamId.TRACK_CONTROL) == 0
    assert panel.rows[SPEED].device_label.text() == "55 deg/s"
    assert panel.rows[SPEED].status_label.text() == "written"
    assert not any(row.changed for row in panel.rows.values())
    assert panel.status_label.text() == "Wrote 3 values."
    assert window.statusBar().currentMessage() == "Wrote 3 values."

    _click(qtbot, window, panel.store_button)
    assert "Stored the parameters and PID gains" in panel.status_label.text()
    assert _rebooted(emulator).param(SPEED) == 55

    _answer_defaults(qtbot, window, "Restore defaults")
    assert emulator.param(SPEED) == 40
    assert panel.rows[SPEED].editor.value() == 40
    assert panel.rows[ParamId.MOTOR_ROLL_ON].editor.isChecked()
    assert panel.status_label.text().startswith(
        f"Restored the defaults, read {len(PARAMS)} parameters")

    _click(qtbot, window, panel.load_flash_button)
    assert emulator.param(SPEED) == 55
    assert panel.rows[SPEED].editor.value() == 55
    assert panel.rows[ParamId.TRACK_CONTROL].editor.currentData() == 0
    assert panel.status_label.text().startswith("Loaded the values stored in the flash")


def test_restore_defaults_asks_first_and_can_be_undone(qtbot, window):
    """Issue 24 item 8: Restore defaults asked nothing and could not be undone."""
    panel = window.params
    emulator = _emulator(window)
    _type_into(qtbot, panel.rows[SPEED].editor, "55")
    _click(qtbot, window, panel.write_button)
    assert emulator.param(SPEED) == 55
    assert not panel.undo_defaults_button.isEnabled()

    _answer_defaults(qtbot, window, "Cancel")
    assert emulator.param(SPEED) == 55
    assert "cancelled" in panel.status_label.text()

    _answer_defaults(qtbot, window, "Restore defaults")
    assert emulator.param(SPEED) == 40
    assert panel.undo_defaults_button.isEnabled()
    _click(qtbot, window, panel.undo_defaults_button)
    assert emulator.param(SPEED) == 55
    assert panel.rows[SPEED].editor.value() == 55 and not panel.rows[SPEED].changed
    assert not panel.undo_defaults_button.isEnabled()


def test_load_from_a_blank_flash_says_so(qtbot, window):
    _click(qtbot, window, window.params.load_flash_button)
    assert "nothing is stored in the flash yet - press Store first" in (
        window.params.status_label.text())


def test_a_value_outside_the_devices_range_cant_be_typed(qtbot, window):
    panel = window.params
    spin = panel.rows[SPEED].editor
    for text in ("500", "-5", "1e9"):
        _type_into(qtbot, spin, text)
        assert 0 <= spin.value() <= 100, text
    lens = panel.rows[ParamId.LENS_FOV_CDEG].editor
    _type_into(qtbot, lens, "5")  # under the minimum of 1000
    assert lens.value() >= 1000


def test_the_pid_gains_belong_to_the_set(qtbot, window):
    panel, emulator = window.params, _emulator(window)
    kp = window.pid.axes[Axis.PITCH].kp
    window.pid_dock.show()
    window.pid_dock.raise_()
    _type_into(qtbot, kp, "6.5")
    window.params_dock.raise_()
    _click(qtbot, window, panel.write_button)
    assert emulator.pid(Axis.PITCH)[0] == 650
    assert "pitch P 6.50" in panel.pid_label.text()
    _click(qtbot, window, panel.store_button)
    assert _rebooted(emulator).pid(Axis.PITCH)[0] == 650
    qtbot.mouseClick(panel.pid_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not window.pid.visibleRegion().isEmpty(), timeout=WAIT_MS)


def test_a_profile_is_saved_and_loaded_back(qtbot, window, tmp_path, monkeypatch):
    panel, emulator = window.params, _emulator(window)
    path = tmp_path / "bench.eofparams.json"
    monkeypatch.setattr(param_panel.QFileDialog, "getSaveFileName",
                        lambda *a, **k: (str(path), ""))
    monkeypatch.setattr(param_panel.QFileDialog, "getOpenFileName",
                        lambda *a, **k: (str(path), ""))
    _type_into(qtbot, panel.rows[SPEED].editor, "70")
    _click(qtbot, window, panel.write_button)
    qtbot.mouseClick(panel.save_profile_button, Qt.MouseButton.LeftButton)
    saved = json.loads(path.read_text(encoding="utf-8"))
    assert (saved["format"], saved["version"]) == (FORMAT, VERSION)
    assert saved["device"] == {"name": identity.DEVICE_NAME,
                               "firmware": identity.FIRMWARE_VERSION, "protocol": "1.1"}
    assert saved["params"]["SPEED_LIMIT_DPS"] == 70
    assert len(saved["params"]) == len(PARAMS)
    assert saved["pids"]["yaw"] == dict(zip(("kp_centi", "ki", "kd_tenthousandths"),
                                            emulator.pid(Axis.YAW), strict=True))
    assert f"Saved {len(PARAMS)} parameters and 3 PID axes" in panel.status_label.text()

    _answer_defaults(qtbot, window, "Restore defaults")
    assert emulator.param(SPEED) == 40
    qtbot.mouseClick(panel.load_profile_button, Qt.MouseButton.LeftButton)
    assert panel.rows[SPEED].editor.value() == 70 and panel.rows[SPEED].changed
    assert emulator.param(SPEED) == 40  # loading shows; Write sends
    assert "1 value differs from the device - press Write" in panel.status_label.text()
    _click(qtbot, window, panel.write_button)
    assert emulator.param(SPEED) == 70


def _write_profile(path, *, name: str, params: dict, pids: dict | None = None) -> None:
    path.write_text(json.dumps({
        "format": FORMAT, "version": VERSION, "saved": "2026-01-01T00:00:00",
        "device": {"name": name, "firmware": "0.9", "protocol": "1.0"},
        "params": params, "pids": pids or {}}), encoding="utf-8")


def test_another_devices_profile_is_said_and_only_what_this_device_lists_is_taken(
        qtbot, window, tmp_path):
    panel = window.params
    path = tmp_path / "other.eofparams.json"
    _write_profile(path, name="Bench rig", params={"SPEED_LIMIT_DPS": 12, "WHEEL_SIZE": 3})
    assert panel.load_profile(path)
    text = panel.status_label.text()
    assert "this profile was saved from Bench rig firmware 0.9 (protocol 1.0)" in text
    assert "Left out 1 parameter this device does not list: WHEEL_SIZE" in text
    assert STATE_COLOURS["warn"] in panel.status_label.styleSheet()  # not success green
    assert panel.rows[SPEED].editor.value() == 12
    _click(qtbot, window, panel.write_button)
    assert _emulator(window).param(SPEED) == 12


def test_a_profile_with_a_value_out_of_range_is_refused_whole(qtbot, window, tmp_path):
    panel = window.params
    path = tmp_path / "wild.eofparams.json"
    _write_profile(path, name=identity.DEVICE_NAME,
                   params={"FLOW_DREF": 2, "SPEED_LIMIT_DPS": 500},
                   pids={"roll": {"kp_centi": 9999, "ki": 0, "kd_tenthousandths": 0}})
    assert not panel.load_profile(path)
    text = panel.status_label.text()
    assert text.startswith("Profile wild.eofparams.json not loaded, nothing changed: "
                           "SPEED_LIMIT_DPS = 500 is outside this device's range 0..100 deg/s")
    assert "roll PID" in text
    assert panel.rows[ParamId.FLOW_DREF].editor.value() == 1
    assert not any(row.changed for row in panel.rows.values())
    (tmp_path / "junk.json").write_text("{not json", encoding="utf-8")
    assert not panel.load_profile(tmp_path / "junk.json")
    assert "junk.json is not a parameter profile" in panel.status_label.text()


def test_a_1_0_device_gets_the_documented_list_and_no_storage(qtbot, settings, tmp_path):
    window = _open(qtbot, settings, _url(tmp_path, "protocol=1.0"))
    panel = window.params
    assert list(panel.rows) == [p for p in PARAMS if p <= ParamId.STATUS_PERIOD_MS]
    assert panel.params.documented
    text = panel.source_label.text()
    assert "can't list its parameters" in text and "documented" in text
    assert "Store, Restore defaults and Load from flash are off" in text
    for button in (panel.store_button, panel.defaults_button, panel.load_flash_button):
        assert not button.isEnabled()
        assert "can't store parameters in its flash" in button.toolTip()
    _type_into(qtbot, panel.rows[SPEED].editor, "25")
    _click(qtbot, window, panel.write_button)
    assert _emulator(window).param(SPEED) == 25
    assert panel.status_label.text() == "Wrote 1 value."
    window.close()


def test_the_same_device_back_after_an_unplug_is_read_again_keeping_the_edits(
        qtbot, settings, tmp_path):
    window = _open(qtbot, settings, _url(tmp_path, "unplug_after=2", "replug_after=0.3"))
    panel = window.params
    _type_into(qtbot, panel.rows[SPEED].editor, "55")
    _click(qtbot, window, panel.write_button)  # in force, not stored: the reboot forgets it
    assert panel.rows[SPEED].device_label.text() == "55 deg/s"
    _type_into(qtbot, panel.rows[ParamId.FLOW_DREF].editor, "3")  # an edit, not written
    with qtbot.waitSignal(window.bridge.lost, timeout=WAIT_MS):
        pass
    assert "Not connected: the values are as last read." in panel.source_label.text()
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        pass
    qtbot.waitUntil(lambda: panel.rows[SPEED].device_label.text() == "40 deg/s",
                    timeout=WAIT_MS)
    qtbot.waitUntil(lambda: not panel.busy, timeout=WAIT_MS)
    assert panel.rows[SPEED].editor.value() == 40
    dref = panel.rows[ParamId.FLOW_DREF]
    assert dref.editor.value() == 3 and dref.changed and dref.device_label.text() == "1 px"
    assert "Not connected" not in panel.source_label.text()
    window.close()


def test_roll_buttons_only_for_a_device_that_rolls(qtbot, settings, tmp_path):
    window = _open(qtbot, settings, _url(tmp_path))
    cw = window.controls.direction_buttons[Direction.CW]
    assert cw.isVisible() and window.controls.direction_buttons[Direction.CCW].isVisible()
    assert window.pid.step_axis_combo.findData(int(Axis.ROLL)) >= 0
    with qtbot.waitSignal(window.bridge.command_finished, timeout=WAIT_MS,
                          check_params_cb=lambda r: isinstance(r.command, Move)) as moved:
        qtbot.mouseClick(cw, Qt.MouseButton.LeftButton)
    assert moved.args[0].outcome == "ack"
    assert moved.args[0].command == Move(Direction.CW, 200)
    qtbot.waitUntil(lambda: abs(_emulator(window).targets_deg()["roll"] - 2.0) < 0.01,
                    timeout=WAIT_MS)
    window.close()

    old = _open(qtbot, settings, _url(tmp_path, "protocol=1.0"))
    assert not old.controls.direction_buttons[Direction.CW].isVisible()
    assert old.pid.step_axis_combo.findData(int(Axis.ROLL)) < 0
    asked = []
    old.controls.command_requested.connect(asked.append)
    old.controls.request_move(Direction.CW)  # the way a key or menu would: nothing is sent
    assert asked == []
    old.close()


# ---------------------------------------------------------------------- the jobs, without Qt


class _View:
    """Records what a job tells the panel."""

    def __init__(self) -> None:
        self.values: dict[int, int] = {}
        self.marks: dict[int, tuple[str, str]] = {}
        self.lists: list[list] = []
        self.ends: list[tuple[str, bool, bool]] = []

    def show_device_value(self, param_id, value):
        self.values[param_id] = value

    def mark(self, param_id, outcome, text, tooltip):
        self.marks[param_id] = (outcome, text)

    def show_list(self, entries, values):
        self.lists.append(entries)

    def show_pids(self):
        pass

    def finished(self, summary, ok, announce):
        self.ends.append((summary, ok, announce))


def _jobs(capabilities: int):
    sent, view = [], _View()
    jobs = ParamJobs(sent.append, view)
    jobs.new_device(capabilities)
    return jobs, sent, view


def _answer(jobs, sent, answer) -> None:
    """Answer every command sent so far and not answered, with ``answer(command)``."""
    while sent:
        command = sent.pop(0)
        outcome, code, reply = answer(command)
        jobs.show_result(CommandResult(command, outcome, code, 1, 0.001, reply))


def test_enum_names_come_from_the_description():
    assert enum_names("0: fixed, from SET_REFERENCE; 1: frame to frame") == {
        0: "fixed, from SET_REFERENCE", 1: "frame to frame"}
    assert enum_names("send every n-th frame (0: none); flow uses every frame") == {}
    assert enum_names(" -1 : below ;2:two") == {-1: "below", 2: "two"}


def test_a_device_that_claims_a_list_but_refuses_it_gets_the_documented_one():
    jobs, sent, view = _jobs(int(Capability.PARAM_INFO | Capability.PARAMS))
    assert jobs.read()
    assert sent == [GetParamInfo(0)]

    def answer(command):
        if isinstance(command, GetParamInfo):
            return "nak", NakCode.UNKNOWN_COMMAND, None
        if command.param_id <= 5:
            return "ack", None, ParamValue(command.param_id, command.param_id * 10)
        return "nak", NakCode.UNKNOWN_PARAM, None

    _answer(jobs, sent, answer)
    assert not jobs.busy
    assert [e.param_id for e in view.lists[-1]] == [1, 2, 3, 4, 5]
    assert jobs.params.documented and view.values[3] == 30
    assert view.ends == [("Read 5 parameters back.", True, True)]


def test_a_refused_write_reads_the_value_in_force_back():
    jobs, sent, view = _jobs(int(Capability.PARAMS))
    assert jobs.write({3: 55, 4: 200}, [])

    def answer(command):
        if isinstance(command, SetParam) and command.param_id == 3:
            return "ack", None, ParamValue(3, 55)
        if isinstance(command, SetParam):
            return "nak", NakCode.OUT_OF_RANGE, None
        assert isinstance(command, GetParam)
        return "ack", None, ParamValue(command.param_id, 120)

    _answer(jobs, sent, answer)
    assert view.values == {3: 55, 4: 120}
    assert view.marks[3] == ("ack", "written")
    assert view.marks[4] == ("nak", "refused: outside the range the device accepts (0..120 deg)")
    summary, ok, _ = view.ends[-1]
    assert not ok and summary.startswith("Wrote 1 value. Set PITCH_LIMIT_DEG = 200 refused")


def test_answers_to_a_cancelled_job_change_nothing():
    jobs, sent, view = _jobs(int(Capability.PARAM_INFO | Capability.PARAMS))
    jobs.read()
    old = sent.pop()
    jobs.cancel()  # the link closed
    assert jobs.owns(old) and not jobs.busy
    jobs.read()
    info = ParamInfo(0, 0, 1, 3, 0, 0, 100, 40, 40, "SPEED_LIMIT_DPS", "deg/s", "speed")
    jobs.show_result(CommandResult(old, "ack", None, 1, 0.001, info))
    assert not jobs.owns(old) and sent == [GetParamInfo(0)] and jobs.busy
    assert view.lists == [] and view.ends == []
