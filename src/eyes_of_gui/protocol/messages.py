"""Every message of the Eyes OF UART protocol as a frozen dataclass, and its payload bytes.

One class per message type (``docs/protocol.md`` is the normative layout). Each payload field is
declared once, with ``wire(kind, meaning, unit)``; ``@message(type_id)`` makes the class a frozen
dataclass, derives its ``LAYOUT``, struct, ``encode_payload`` and ``decode_payload`` from those
declarations (``protocol.wire``) and registers it in ``MESSAGE_TYPES`` for the stream decoder.
STEREO_FRAME, whose images vary in size, has a codec of its own (``protocol.stereo_frame``). This
module also re-exports the codes (``protocol.codes``) and parameters (``protocol.params``).

Messages are wire-level values: the wire type bounds each field, while meaning (PID ranges,
parameter limits, modes allowed) is checked by whoever acts on the message, so a device can
answer a bad value with a NAK instead of the frame being dropped. Immutable values and pure
functions: safe from any thread (the link's reader decodes, the GUI and the emulator encode).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from eyes_of_gui.protocol.codes import (
    Axis,
    Capability,
    DeviceMode,
    Direction,
    ErrorBits,
    FlowValid,
    MessageType,
    NakCode,
    ParamKind,
    SensorFlags,
    StatusFlags,
    StorageAction,
)
from eyes_of_gui.protocol.params import PARAMS, PARAMS_BY_NAME, Param, ParamId
from eyes_of_gui.protocol.stereo_frame import SensorFrame, StereoFrame, stereo_frame_payload_bytes
from eyes_of_gui.protocol.wire import (
    MAX_TEXT_BYTES,
    MESSAGE_TYPES,
    Command,
    Field,
    Message,
    PayloadError,
    Unit,
    message,
    wire,
)

__all__ = [
    "CENTIDEGREES", "COMMAND_TYPES", "FLOW_SCALE", "FLOW_STEPS", "KD_STEPS", "KP_STEPS",
    "MAX_TEXT_BYTES", "MESSAGE_TYPES", "MOVE_MAX_STEP_CDEG", "PARAMS", "PARAMS_BY_NAME",
    "PID_LIMITS", "PROTOCOL_MAJOR", "PROTOCOL_MINOR", "Ack", "Attitude", "Axis", "Calibrate",
    "Capability", "Command", "DeviceMode", "Direction", "ErrorBits", "Field", "FlowReport",
    "FlowValid", "GetParam", "GetParamInfo", "GetPid", "Hello", "HelloReply", "Message",
    "MessageType", "Move", "Nak", "NakCode", "Param", "ParamId", "ParamInfo", "ParamKind",
    "ParamStorage", "ParamValue", "PayloadError", "PidLimits", "PidSteps", "PidValues", "Ping",
    "SensorFlags", "SensorFrame", "SetParam", "SetPid", "SetReference", "SetTracking", "Start",
    "Status", "StatusFlags", "StereoFrame", "Stop", "StorageAction", "Unit", "message",
    "stereo_frame_payload_bytes",
]

PROTOCOL_MAJOR = 1
PROTOCOL_MINOR = 1
FLOW_SCALE = 256
"""Flow and image-plane values travel as integers in 1/FLOW_SCALE pixel."""
FLOW_STEPS = Unit(f"1/{FLOW_SCALE} px", FLOW_SCALE)
CENTIDEGREES = Unit("0.01 deg", 100)


class PidLimits(NamedTuple):
    """STorM32 BGC PID register ranges, in the integer steps that travel on the wire."""

    kp_centi_max: int = 3000
    ki_max: int = 3200
    kd_tenthousandths_max: int = 8000


PID_LIMITS = PidLimits()
"""The one statement of the PID ranges: SET_PID outside them is NAKed OUT_OF_RANGE."""
MOVE_MAX_STEP_CDEG = 9000
"""The one statement of MOVE's largest step (90 deg): a larger one is NAKed OUT_OF_RANGE."""


# ---------------------------------------------------------------- device -> host


@message(MessageType.HELLO_REPLY)
class HelloReply(Message):
    """The device's identity and geometry, answering HELLO (followed by the ACK).

    ``firmware_version`` comes third here, where callers pass it; on the wire it follows the
    fixed-size fields, like every text field.
    """

    protocol_major: int = wire("u8", "protocol major version; must equal the host's (1)")
    protocol_minor: int = wire("u8", "protocol minor version (1)")
    firmware_version: str = wire("text", 'e.g. "1.0.0"')
    sensor_width: int = wire("u8", "image width W of each sensor (18)", "px")
    sensor_height: int = wire("u8", "image height H of each sensor (18)", "px")
    sensor_bits: int = wire("u8", "significant bits per pixel (6)", "bit")
    sensor_count: int = wire("u8", "number of image sensors (2)")
    capabilities: int = wire("u32", "Capability bits")
    max_payload: int = wire("u16", "largest payload the device sends or accepts", "byte")
    device_name: str = wire("text", 'e.g. "Eyes OF"')
    command_seq: int | None = wire("u16", "seq of the HELLO this answers", since=1)


@message(MessageType.FLOW)
class FlowReport(Message):
    """Optical flow of one frame pair and the correction the platform applies for it.

    ``*_q`` values are in 1/FLOW_SCALE px: per-sensor and fused (mean of both) displacement,
    ``rotation_q`` = left dy - right dy (rotation about the x axis, Fig. 7 of the paper), and the
    image-plane correction (the GUI's green arrow). ``correction_pitch_cdeg`` and
    ``correction_yaw_cdeg`` are the gimbal setpoint changes made for this frame. Each has a
    float property in px or deg: ``left_dx`` ... ``correction_yaw_deg``.
    """

    frame_id: int = wire("u32", "frame the flow ends at (the later frame of the pair)")
    t_us: int = wire("u64", "device time the flow was computed", "us")
    left_dx_q: int = wire("i32", "left sensor displacement, x (right +)", FLOW_STEPS,
                          scaled="left_dx")
    left_dy_q: int = wire("i32", "left sensor displacement, y (down +)", FLOW_STEPS,
                          scaled="left_dy")
    right_dx_q: int = wire("i32", "right sensor displacement, x", FLOW_STEPS, scaled="right_dx")
    right_dy_q: int = wire("i32", "right sensor displacement, y", FLOW_STEPS, scaled="right_dy")
    fused_dx_q: int = wire("i32", "(left + right) / 2, x", FLOW_STEPS, scaled="fused_dx")
    fused_dy_q: int = wire("i32", "(left + right) / 2, y", FLOW_STEPS, scaled="fused_dy")
    rotation_q: int = wire("i32", "left dy - right dy (rotation about the x axis)", FLOW_STEPS,
                           scaled="rotation")
    valid_flags: int = wire("u8", "FlowValid bits")
    correction_dx_q: int = wire("i32", "image shift the tracking law makes, x (the green arrow)",
                                FLOW_STEPS, scaled="correction_dx")
    correction_dy_q: int = wire("i32", "image shift the tracking law makes, y (down +)", FLOW_STEPS,
                                scaled="correction_dy")
    correction_pitch_cdeg: int = wire("i32", "pitch setpoint change for this frame",
                                      CENTIDEGREES, scaled="correction_pitch_deg")
    correction_yaw_cdeg: int = wire("i32", "yaw setpoint change for this frame", CENTIDEGREES,
                                    scaled="correction_yaw_deg")

    @property
    def left_valid(self) -> bool:
        return bool(self.valid_flags & FlowValid.LEFT_VALID)

    @property
    def right_valid(self) -> bool:
        return bool(self.valid_flags & FlowValid.RIGHT_VALID)

    @property
    def fused_valid(self) -> bool:
        return bool(self.valid_flags & FlowValid.FUSED_VALID)


@message(MessageType.ATTITUDE)
class Attitude(Message):
    """Gimbal attitude from the IMU: quaternion, Euler angles and the raw MPU6050 samples.

    ``pitch_deg``, ``roll_deg`` and ``yaw_deg`` are the angles in degrees.
    """

    t_us: int = wire("u64", "device time of the IMU sample", "us")
    quat_w: float = wire("f32", "attitude quaternion, scalar part (IEEE 754 binary32)")
    quat_x: float = wire("f32", "quaternion x")
    quat_y: float = wire("f32", "quaternion y")
    quat_z: float = wire("f32", "quaternion z")
    pitch_cdeg: int = wire("i32", "pitch", CENTIDEGREES, scaled="pitch_deg")
    roll_cdeg: int = wire("i32", "roll", CENTIDEGREES, scaled="roll_deg")
    yaw_cdeg: int = wire("i32", "yaw", CENTIDEGREES, scaled="yaw_deg")
    gyro_raw: tuple[int, int, int] = wire(
        "i16[3]", "MPU6050 gyro x, y, z; 131 LSB per deg/s (+-250 deg/s)", "LSB")
    accel_raw: tuple[int, int, int] = wire(
        "i16[3]", "MPU6050 accel x, y, z; 16384 LSB per g (+-2 g)", "LSB")


@message(MessageType.STATUS)
class Status(Message):
    """Periodic device state: mode, flags, current errors and counters since boot."""

    t_us: int = wire("u64", "device time", "us")
    mode: int = wire("u8", "DeviceMode")
    flags: int = wire("u8", "StatusFlags bits")
    error_bits: int = wire("u16", "ErrorBits present now")
    frames_captured: int = wire("u32", "frames acquired since boot")
    frames_dropped: int = wire("u32", "frames not sent for lack of UART time since boot")
    commands_received: int = wire("u32", "command frames answered since boot, ACK or NAK (A-9)")
    frame_period_us: int = wire("u32", "time between two frames' starts (measured or nominal)",
                                "us")


@message(MessageType.ACK)
class Ack(Message):
    """The command with this seq and type was accepted (sent again for a duplicate)."""

    command_seq: int = wire("u16", "seq of the command")
    command_type: int = wire("u8", "type id of the command")


@message(MessageType.NAK)
class Nak(Message):
    """The command with this seq and type was refused; ``code`` is a ``NakCode``."""

    command_seq: int = wire("u16", "seq of the command")
    command_type: int = wire("u8", "type id of the command")
    code: int = wire("u8", "NakCode")
    device_major: int | None = wire("u8", "the device's protocol major version", since=1)
    device_minor: int | None = wire("u8", "the device's protocol minor version", since=1)


KP_STEPS = Unit("0.01", 100)
KD_STEPS = Unit("0.0001", 10_000)


def _gain_range(gain: str, maximum: int, unit: Unit) -> str:
    """E.g. "P gain, 0..3000 = 0.00..30.00": the range in steps and in whole units."""
    places = len(str(unit.steps)) - 1
    return f"{gain} gain, 0..{maximum} = {0:.{places}f}..{maximum / unit.steps:.{places}f}"


@dataclasses.dataclass(frozen=True, slots=True)
class PidSteps:
    """One axis' PID gains in STorM32 steps: the payload of SET_PID and PID_VALUES.

    ``ki`` is both the wire step and the gain (STorM32 I steps are 1); ``kp`` and ``kd`` are the
    float gains of ``kp_centi`` and ``kd_tenthousandths``.
    """

    axis: int = wire("u8", "Axis")
    kp_centi: int = wire("u16", _gain_range("P", PID_LIMITS.kp_centi_max, KP_STEPS), KP_STEPS,
                         scaled="kp")
    ki: int = wire("u16", f"I gain, 0..{PID_LIMITS.ki_max}", "1")
    kd_tenthousandths: int = wire(
        "u16", _gain_range("D", PID_LIMITS.kd_tenthousandths_max, KD_STEPS), KD_STEPS,
        scaled="kd")


@message(MessageType.PID_VALUES)
class PidValues(PidSteps, Message):
    """One axis' PID gains in STorM32 steps (answers GET_PID and SET_PID)."""

    command_seq: int | None = wire("u16", "seq of the command this answers", since=1)


@message(MessageType.PARAM_VALUE)
class ParamValue(Message):
    """The current value of one parameter (answers GET_PARAM and SET_PARAM)."""

    param_id: int = wire("u16", "ParamId")
    value: int = wire("i32", "in the parameter's unit")
    command_seq: int | None = wire("u16", "seq of the command this answers", since=1)


@message(MessageType.PARAM_INFO, since=1)
class ParamInfo(Message):
    """One entry of the device's parameter list (answers GET_PARAM_INFO; 1.1)."""

    command_seq: int = wire("u16", "seq of the GET_PARAM_INFO this answers")
    index: int = wire("u16", "position in the list, 0 .. count - 1")
    count: int = wire("u16", "number of parameters the device has")
    param_id: int = wire("u16", "ParamId (the id GET_PARAM / SET_PARAM take)")
    kind: int = wire("u8", "ParamKind")
    minimum: int = wire("i32", "smallest value SET_PARAM accepts")
    maximum: int = wire("i32", "largest value SET_PARAM accepts")
    default: int = wire("i32", "value after PARAM_STORAGE DEFAULTS")
    value: int = wire("i32", "value in force now")
    name: str = wire("text", 'e.g. "SPEED_LIMIT_DPS"')
    unit: str = wire("text", 'e.g. "deg/s"')
    description: str = wire("text", "one line for a tooltip")


# ---------------------------------------------------------------- host -> device


@message(MessageType.HELLO, reply=HelloReply)
class Hello(Command):
    """Open a session: the host's protocol version and name; answered by HELLO_REPLY and ACK."""

    protocol_major: int = wire("u8", "host's protocol major version (1)", default=PROTOCOL_MAJOR)
    protocol_minor: int = wire("u8", "host's minor (1)", default=PROTOCOL_MINOR)
    host_name: str = wire("text", 'e.g. "eyes-of-gui"', default="")


@message(MessageType.PING)
class Ping(Command):
    """Check the link; only the ACK answers."""


@message(MessageType.START)
class Start(Command):
    """Start acquiring and streaming (IDLE -> STREAMING)."""


@message(MessageType.STOP)
class Stop(Command):
    """Stop acquiring, flow and tracking (any mode -> IDLE)."""


@message(MessageType.SET_REFERENCE)
class SetReference(Command):
    """Take the next frame as reference and start computing flow against it (-> FLOW)."""


@message(MessageType.CALIBRATE)
class Calibrate(Command):
    """Recalibrate the IMU's gyro and take the next frame as the reference; mode unchanged."""


@message(MessageType.MOVE)
class Move(Command):
    """Turn the gimbal one step in a ``Direction``, in centidegrees."""

    direction: int = wire("u8", "Direction")
    step_cdeg: int = wire("u16", "step size", CENTIDEGREES)


@message(MessageType.SET_TRACKING)
class SetTracking(Command):
    """Switch tracking (the gimbal follows the fused flow) on or off."""

    enabled: bool = wire("bool", "1 on, 0 off (any non-zero is on)")


@message(MessageType.SET_PID, reply=PidValues)
class SetPid(PidSteps, Command):
    """Set one axis' PID gains in STorM32 steps; the device answers PID_VALUES, then ACK."""

    @classmethod
    def from_gains(cls, axis: int, kp: float, ki: float, kd: float) -> SetPid:
        """Round float gains to the wire's integer steps (ranges: ``PID_LIMITS``)."""
        return cls(axis, round(kp * KP_STEPS.steps), round(ki), round(kd * KD_STEPS.steps))


@message(MessageType.GET_PID, reply=PidValues)
class GetPid(Command):
    """Ask for one axis' PID gains; the device answers PID_VALUES, then ACK."""

    axis: int = wire("u8", "Axis")


@message(MessageType.GET_PARAM, reply=ParamValue)
class GetParam(Command):
    """Ask for one parameter; the device answers PARAM_VALUE, then ACK (NAK UNKNOWN_PARAM)."""

    param_id: int = wire("u16", "ParamId")


@message(MessageType.SET_PARAM, reply=ParamValue)
class SetParam(Command):
    """Set one parameter; the device answers PARAM_VALUE with the value now in force, then ACK."""

    param_id: int = wire("u16", "ParamId")
    value: int = wire("i32", "in the parameter's unit")


@message(MessageType.GET_PARAM_INFO, reply=ParamInfo, since=1)
class GetParamInfo(Command):
    """Ask for entry ``index`` of the parameter list; PARAM_INFO, then ACK (1.1)."""

    index: int = wire("u16", "0 .. count - 1 (NAK OUT_OF_RANGE beyond)")


@message(MessageType.PARAM_STORAGE, since=1)
class ParamStorage(Command):
    """Store the parameters and PIDs in flash, load them back, or restore defaults (1.1)."""

    action: int = wire("u8", "StorageAction")


COMMAND_TYPES: dict[int, type[Command]] = {
    type_id: cls for type_id, cls in MESSAGE_TYPES.items() if issubclass(cls, Command)
}
