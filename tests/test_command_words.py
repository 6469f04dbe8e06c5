"""Commands in words: every NAK code, a timeout and a closed link have a sentence with its
remedy, chosen by the command and the device's mode; the window says them in the status bar,
on the line under the pad and in the button's tooltip (a shown window and the emulator)."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.command_status import (
    command_name,
    describe_result,
    nak_sentence,
    technical_result,
)
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol.commands import CommandResult
from eyes_of_gui.protocol.messages import (
    Calibrate,
    DeviceMode,
    Direction,
    GetParam,
    GetParamInfo,
    GetPid,
    Move,
    Nak,
    NakCode,
    ParamStorage,
    Ping,
    SetParam,
    SetPid,
    SetReference,
    SetTracking,
    Start,
    StatusFlags,
    StorageAction,
)

IDLE_EMULATOR = "emulator://?seed=1&timing=fast&fps=60&mode=idle&scene=lab"
WAIT_MS = 10_000


def _nak(command, code: NakCode, nak: Nak | None = None) -> CommandResult:
    return CommandResult(command, "nak", int(code), 1, 0.003, None, nak)


# (command, code, mode, the sentence): at least one of each code, the brief's own examples.
SENTENCES = [
    (SetReference(), NakCode.BAD_STATE, DeviceMode.IDLE,
     "Start flow refused: the platform is stopped - press Start first"),
    (Calibrate(), NakCode.BAD_STATE, DeviceMode.IDLE,
     "Calibrate refused: the platform is stopped - press Start first"),
    (Move(Direction.N, 200), NakCode.BAD_STATE, DeviceMode.TRACKING,
     "Move refused while tracking - switch tracking off first"),
    (SetTracking(True), NakCode.BAD_STATE, DeviceMode.IDLE,
     "Tracking refused: the platform is stopped - press Start, then Start flow"),
    (SetTracking(True), NakCode.BAD_STATE, DeviceMode.STREAMING,
     "Tracking refused: flow is off - press Start flow first"),
    (SetTracking(True), NakCode.BAD_STATE, None,
     "Tracking refused: it needs flow on - press Start, then Start flow"),
    (Move(Direction.E, 9500), NakCode.OUT_OF_RANGE, DeviceMode.IDLE,
     "Move E 95.00° refused: the step is larger than the device allows (0..90°) - use a "
     "smaller step"),
    (Move(Direction.CW, 200), NakCode.OUT_OF_RANGE, DeviceMode.IDLE,
     "Roll CW 2.00° refused: this device can't move on roll (older firmware) - update the "
     "firmware to roll"),
    (SetParam(3, 500), NakCode.OUT_OF_RANGE, None,
     "Set SPEED_LIMIT_DPS = 500 refused: outside the range the device accepts (0..100 deg/s) "
     "- Read the parameters to see the device's range"),
    (SetPid(0, 9000, 0, 0), NakCode.OUT_OF_RANGE, None,
     "Set pitch PID refused: a gain is outside the STorM32 range (P 0..30.00, I 0..3200, "
     "D 0..0.8000) - enter a value in range"),
    (GetParam(99), NakCode.UNKNOWN_PARAM, None,
     "Read parameter 99 refused: the device has no such parameter (an older or different "
     "firmware) - Read the parameters for the device's own list"),
    (ParamStorage(StorageAction.LOAD), NakCode.STORAGE_ERROR, None,
     "Load from flash refused: nothing is stored in the flash yet - press Store first"),
    (ParamStorage(StorageAction.STORE), NakCode.STORAGE_ERROR, None,
     "Store to flash failed: the device could not write its flash - try again; if it fails "
     "again the flash may be worn or write-protected"),
    (ParamStorage(StorageAction.STORE), NakCode.NOT_SUPPORTED, None,
     "Store to flash refused: this device has no parameter storage"),
    (Start(), NakCode.VERSION_MISMATCH, None,
     "Start refused: the device speaks another protocol version - update the firmware or "
     "this program so their major versions match, then reconnect"),
    (GetParamInfo(0), NakCode.UNKNOWN_COMMAND, None,
     "Read parameter list entry 0 refused: the device doesn't know this command (an older "
     "firmware) - update the firmware to use it"),
    (Calibrate(), NakCode.BUSY, DeviceMode.FLOW,
     "Calibrate refused: the device is busy with a previous command - try again in a moment"),
    (Ping(), NakCode.BAD_PAYLOAD, None,
     "Ping refused: the device could not read the command (bad payload) - this program and "
     "the firmware disagree on its layout; update one of them"),
    (GetPid(1), NakCode.INTERNAL_ERROR, None,
     "Read roll PID failed on the device (internal error) - try again; if it fails again, "
     "restart the board"),
]


@pytest.mark.parametrize(("command", "code", "mode", "sentence"), SENTENCES,
                         ids=[f"{type(c).__name__}-{k.name}-{m.name if m is not None else '?'}"
                              for c, k, m, _ in SENTENCES])
def test_each_nak_is_a_sentence_with_its_remedy(command, code, mode, sentence):
    assert describe_result(_nak(command, code), mode) == sentence


def test_every_nak_code_has_a_sentence_of_its_own():
    covered = {code for _, code, _, _ in SENTENCES}
    assert covered == set(NakCode)
    for code in NakCode:
        text = nak_sentence(Start(), code)
        assert code.name not in text and "unknown to this program" not in text, text
        assert text.startswith("Start "), text
    said = {nak_sentence(Calibrate(), code, DeviceMode.FLOW) for code in NakCode}
    assert len(said) == len(NakCode)  # no two codes read the same


def test_a_code_of_a_newer_firmware_is_said_as_such():
    assert describe_result(_nak(Start(), 42)) == (  # type: ignore[arg-type]
        "Start refused (code 42, unknown to this program) - the firmware may be newer than "
        "this program; update it")


def test_version_mismatch_names_the_side_to_update():
    nak = Nak(1, 3, NakCode.VERSION_MISMATCH, 2, 0)
    assert describe_result(_nak(Start(), NakCode.VERSION_MISMATCH, nak)) == (
        "Start refused: the device speaks protocol 2.0, this program 1.1 - update this "
        "program, then reconnect")


def test_timeout_closed_and_ack():
    timeout = CommandResult(Calibrate(), "timeout", None, 4, None)
    assert describe_result(timeout) == ("Calibrate: no answer after 4 attempts - check the "
                                        "cable and the port, and that the board is powered")
    unsent = CommandResult(Start(), "closed", None, 0, None)
    assert describe_result(unsent) == "Start: not sent, no device connected - connect first"
    cut = CommandResult(Start(), "closed", None, 2, None)
    assert describe_result(cut).startswith("Start: the link closed before an answer - it may")
    ack = CommandResult(SetReference(), "ack", None, 2, 0.0124)
    assert describe_result(ack) == "Start flow: ACK in 12 ms after 2 attempts"
    assert technical_result(_nak(SetReference(), NakCode.BAD_STATE)) == (
        "SetReference: NAK (BAD_STATE)")


def test_commands_are_named_as_a_person_calls_them():
    assert command_name(Move(Direction.CCW, 150)) == "Roll CCW 1.50°"
    assert command_name(SetPid(2, 1, 2, 3)) == "Set yaw PID"
    assert command_name(GetParam(16)) == "Read TRACK_CONTROL"
    assert command_name(ParamStorage(StorageAction.DEFAULTS)) == "Restore defaults"
    assert command_name(ParamStorage(9)) == "Parameter storage action 9"


# ---------------------------------------------------------------------- in the window


@pytest.fixture
def window(qtbot, settings):
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.open_target(StartTarget(IDLE_EMULATOR, "test", True))
    qtbot.waitUntil(lambda: not window.params.busy and window.display.status is not None,
                    timeout=WAIT_MS)
    yield window
    window.close()


def _click(qtbot, window, button):
    with qtbot.waitSignal(window.bridge.command_finished, timeout=WAIT_MS,
                          check_params_cb=lambda r: window.controls.button_for(r.command)
                          is button) as finished:
        qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    return finished.args[0]


def _mode_is(window, mode: DeviceMode) -> bool:
    return window.display.status is not None and window.display.status.mode == mode


def test_the_window_says_why_a_button_was_refused_and_what_to_do(qtbot, window):
    controls = window.controls
    result = _click(qtbot, window, controls.reference_button)
    assert result.outcome == "nak" and result.code == NakCode.BAD_STATE
    said = "Start flow refused: the platform is stopped - press Start first"
    assert window.statusBar().currentMessage() == said
    assert controls.command_status_label.text() == said
    tip = controls.reference_button.toolTip()
    assert tip.startswith("Start optical flow with the current frame as reference")
    assert f"Last: {said}" in tip and "(SetReference: NAK (BAD_STATE))" in tip

    result = _click(qtbot, window, controls.tracking_button)
    assert result.outcome == "nak"
    said = "Tracking refused: the platform is stopped - press Start, then Start flow"
    assert window.statusBar().currentMessage() == said
    assert not controls.tracking_button.isChecked()

    # Start, flow, tracking: then a move is refused because the device tracks.
    assert _click(qtbot, window, controls.start_button).outcome == "ack"
    assert _click(qtbot, window, controls.reference_button).outcome == "ack"
    assert "Last: Start flow: ACK" in controls.reference_button.toolTip()
    qtbot.waitUntil(lambda: _mode_is(window, DeviceMode.FLOW), timeout=WAIT_MS)
    assert _click(qtbot, window, controls.tracking_button).outcome == "ack"
    qtbot.waitUntil(lambda: bool(window.display.status.flags & StatusFlags.TRACKING_ON),
                    timeout=WAIT_MS)
    north = controls.direction_buttons[Direction.N]
    result = _click(qtbot, window, north)
    assert result.outcome == "nak" and result.code == NakCode.BAD_STATE
    said = "Move refused while tracking - switch tracking off first"
    assert window.statusBar().currentMessage() == said
    assert f"Last: {said}" in north.toolTip()
    assert north.property("result") == "nak"
