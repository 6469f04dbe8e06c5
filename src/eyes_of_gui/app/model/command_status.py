"""How a command and its outcome are said: words for the status bar and the panels (no Qt).

A NAK is said as a sentence with its remedy, chosen by the command, the code and the device's
mode when known ("Start flow refused: the platform is stopped - press Start first"); a timeout
or a closed link likewise. ``technical_result`` keeps the wire's words (``SetReference: NAK
(BAD_STATE)``) for tooltips and logs. The same words serve the status bar, the last-command
line under the pad, the buttons' tooltips and the PID and parameter panels; the colour of each
outcome is ``theme.OUTCOME_LEVELS``'. Pure functions, any thread.
"""

from __future__ import annotations

from typing import Any

from eyes_of_gui.protocol.messages import (
    PARAMS,
    PID_LIMITS,
    PROTOCOL_MAJOR,
    PROTOCOL_MINOR,
    Axis,
    Calibrate,
    DeviceMode,
    Direction,
    GetParam,
    GetParamInfo,
    GetPid,
    Hello,
    Message,
    Move,
    NakCode,
    ParamStorage,
    SetParam,
    SetPid,
    SetReference,
    SetTracking,
    StorageAction,
)

MAX_MOVE_STEP_DEG = 90
"""MOVE's largest step (``step_cdeg`` 0..9000, docs/protocol.md section 7)."""

_STORAGE_NAMES = {StorageAction.STORE: "Store to flash", StorageAction.LOAD: "Load from flash",
                  StorageAction.DEFAULTS: "Restore defaults"}


def _param_name(param_id: int) -> str:
    param = PARAMS.get(param_id)
    return param.name if param is not None else f"parameter {param_id}"


def _axis_name(axis: int) -> str:
    try:
        return Axis(axis).name.lower()
    except ValueError:
        return f"axis {axis}"


def command_name(command: Message) -> str:
    """``Move N 1.00°`` style name for a command, as a user would call it."""
    if isinstance(command, Move):
        try:
            direction = Direction(command.direction).name
        except ValueError:
            direction = "?"
        verb = "Roll" if direction in ("CW", "CCW") else "Move"
        return f"{verb} {direction} {command.step_cdeg / 100:.2f}°"
    if isinstance(command, SetReference):
        return "Start flow"
    if isinstance(command, SetTracking):
        return f"Tracking {'on' if command.enabled else 'off'}"
    if isinstance(command, SetPid):
        return f"Set {_axis_name(command.axis)} PID"
    if isinstance(command, GetPid):
        return f"Read {_axis_name(command.axis)} PID"
    if isinstance(command, SetParam):
        return f"Set {_param_name(command.param_id)} = {command.value}"
    if isinstance(command, GetParam):
        return f"Read {_param_name(command.param_id)}"
    if isinstance(command, GetParamInfo):
        return f"Read parameter list entry {command.index}"
    if isinstance(command, ParamStorage):
        try:
            return _STORAGE_NAMES[StorageAction(command.action)]
        except ValueError:
            return f"Parameter storage action {command.action}"
    if isinstance(command, Hello):
        return "Handshake"
    return type(command).__name__


def nak_reason(code: int | None) -> str:
    """The NAK code's name (``BAD_STATE``), or what stands for it."""
    if code is None:
        return "no code"
    try:
        return NakCode(code).name
    except ValueError:
        return f"code {code}"


def _mode(mode: int | None) -> DeviceMode | None:
    try:
        return DeviceMode(mode) if mode is not None else None
    except ValueError:
        return None


def _bad_state(command: Message, mode: DeviceMode | None) -> str:
    if isinstance(command, Move):
        return "Move refused while tracking - switch tracking off first"
    if isinstance(command, SetReference | Calibrate):
        return (f"{command_name(command)} refused: the platform is stopped - "
                "press Start first")
    if isinstance(command, SetTracking):
        if mode is DeviceMode.STREAMING:
            return "Tracking refused: flow is off - press Start flow first"
        if mode is DeviceMode.IDLE:
            return "Tracking refused: the platform is stopped - press Start, then Start flow"
        return "Tracking refused: it needs flow on - press Start, then Start flow"
    where = f" in mode {mode.name}" if mode is not None else " in the device's current mode"
    return f"{command_name(command)} refused: not allowed{where} - Stop, then try again"


def _out_of_range(command: Message) -> str:
    name = command_name(command)
    if isinstance(command, Move):
        if command.direction in (Direction.CW, Direction.CCW):
            return (f"{name} refused: this device can't move on roll (older firmware) - "
                    "update the firmware to roll")
        return (f"{name} refused: the step is larger than the device allows "
                f"(0..{MAX_MOVE_STEP_DEG}°) - use a smaller step")
    if isinstance(command, SetPid | GetPid) and command.axis not in tuple(Axis):
        return f"{name} refused: the device has no such axis (0 pitch, 1 roll, 2 yaw)"
    if isinstance(command, SetPid):
        return (f"{name} refused: a gain is outside the STorM32 range (P 0.."
                f"{PID_LIMITS.kp_centi_max / 100:.2f}, I 0..{PID_LIMITS.ki_max}, D 0.."
                f"{PID_LIMITS.kd_tenthousandths_max / 10000:.4f}) - enter a value in range")
    if isinstance(command, SetParam):
        param = PARAMS.get(command.param_id)
        span = (f" ({param.minimum}..{param.maximum} {param.unit})" if param is not None
                else "")
        return (f"{name} refused: outside the range the device accepts{span} - "
                "Read the parameters to see the device's range")
    if isinstance(command, GetParamInfo):
        return f"{name} refused: the device's list has fewer entries"
    if isinstance(command, ParamStorage):
        return f"{name} refused: the device doesn't know this storage action"
    return f"{name} refused: a value is outside the range the device accepts"


def _storage_error(command: Message) -> str:
    name = command_name(command)
    if isinstance(command, ParamStorage) and command.action == StorageAction.LOAD:
        return f"{name} refused: nothing is stored in the flash yet - press Store first"
    if isinstance(command, ParamStorage) and command.action == StorageAction.STORE:
        return (f"{name} failed: the device could not write its flash - try again; if it "
                "fails again the flash may be worn or write-protected")
    return f"{name} failed: the device's parameter flash could not be used - try again"


def _version_mismatch(command: Message, nak: Any) -> str:
    name = command_name(command)
    major = getattr(nak, "device_major", None)
    if major is not None:
        side = "this program" if major > PROTOCOL_MAJOR else "the firmware"
        return (f"{name} refused: the device speaks protocol {major}."
                f"{getattr(nak, 'device_minor', 0)}, this program {PROTOCOL_MAJOR}."
                f"{PROTOCOL_MINOR} - update {side}, then reconnect")
    return (f"{name} refused: the device speaks another protocol version - update the "
            "firmware or this program so their major versions match, then reconnect")


def nak_sentence(command: Message, code: int | None, mode: int | None = None,
                 nak: Any = None) -> str:
    """The sentence for a NAK of ``command`` with ``code``, with its remedy where there is one.

    ``mode`` is the device's mode (``DeviceMode``) when the NAK came, if known; ``nak`` the
    NAK message itself (from 1.1 it names the device's protocol version).
    """
    name = command_name(command)
    try:
        known = NakCode(code) if code is not None else None
    except ValueError:
        known = None
    if known is NakCode.BAD_STATE:
        return _bad_state(command, _mode(mode))
    if known is NakCode.OUT_OF_RANGE:
        return _out_of_range(command)
    if known is NakCode.STORAGE_ERROR:
        return _storage_error(command)
    if known is NakCode.VERSION_MISMATCH:
        return _version_mismatch(command, nak)
    if known is NakCode.UNKNOWN_COMMAND:
        return (f"{name} refused: the device doesn't know this command (an older firmware) - "
                "update the firmware to use it")
    if known is NakCode.UNKNOWN_PARAM:
        return (f"{name} refused: the device has no such parameter (an older or different "
                "firmware) - Read the parameters for the device's own list")
    if known is NakCode.NOT_SUPPORTED:
        if isinstance(command, ParamStorage):
            return f"{name} refused: this device has no parameter storage"
        return f"{name} refused: this device does not implement it"
    if known is NakCode.BUSY:
        return (f"{name} refused: the device is busy with a previous command - "
                "try again in a moment")
    if known is NakCode.BAD_PAYLOAD:
        return (f"{name} refused: the device could not read the command (bad payload) - "
                "this program and the firmware disagree on its layout; update one of them")
    if known is NakCode.INTERNAL_ERROR:
        return (f"{name} failed on the device (internal error) - try again; if it fails "
                "again, restart the board")
    return (f"{name} refused ({nak_reason(code)}, unknown to this program) - the firmware may "
            "be newer than this program; update it")


def describe_result(result: Any, mode: int | None = None) -> str:
    """One line for a ``CommandResult``: the round trip of an ACK, the sentence of anything
    else (``mode``: the device's mode when it came, if known)."""
    name = command_name(result.command)
    if result.outcome == "ack":
        rtt = ""
        if result.rtt_s is not None:
            rtt_ms = result.rtt_s * 1e3
            rtt = f" in {rtt_ms:.0f} ms" if rtt_ms >= 1.0 else f" in {rtt_ms:.1f} ms"
        retries = f" after {result.attempts} attempts" if result.attempts > 1 else ""
        return f"{name}: ACK{rtt}{retries}"
    if result.outcome == "nak":
        return nak_sentence(result.command, result.code, mode, getattr(result, "nak", None))
    if result.outcome == "closed":
        return f"{name}: not sent, no device connected - connect first" if (
            result.attempts == 0) else (
            f"{name}: the link closed before an answer - it may or may not have been carried "
            "out; reconnect and check")
    return (f"{name}: no answer after {result.attempts} attempts - check the cable and the "
            "port, and that the board is powered")


def technical_result(result: Any) -> str:
    """The wire's words for a result: ``SetReference: NAK (BAD_STATE)``, ``Start: ACK``."""
    name = type(result.command).__name__
    if result.outcome == "nak":
        return f"{name}: NAK ({nak_reason(result.code)})"
    if result.outcome == "ack":
        return f"{name}: ACK"
    return f"{name}: {result.outcome} after {result.attempts} attempts"


def result_tooltip(base: str, result: Any, mode: int | None = None) -> str:
    """A button's tooltip after a result: what it does, then what became of it last time."""
    return (f"{base}\nLast: {describe_result(result, mode)}\n"
            f"({technical_result(result)})")
