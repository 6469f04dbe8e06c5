"""Every message of the Eyes OF UART protocol as a frozen dataclass, and its payload bytes.

One class per message type (``docs/protocol.md`` is the normative layout). Each class knows its
``TYPE_ID``, packs its payload with one precompiled little-endian ``struct.Struct`` and unpacks it
again; ``MESSAGE_TYPES`` maps type ids to classes for the stream decoder. Messages are wire-level
values: the struct layout bounds each field, while meaning (PID ranges, parameter limits, modes
allowed) is checked by whoever acts on the message, so a device can answer a bad value with a NAK
instead of the frame being dropped.

Pure functions and immutable values: safe from any thread (the link's reader thread decodes, the
GUI thread and the emulator encode).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import ClassVar, NamedTuple, TypeVar

import numpy as np

# Re-exported: callers import the codes and parameters from here.
from eyes_of_gui.protocol.codes import (  # noqa: F401
    Axis,
    Capability,
    DeviceMode,
    Direction,
    ErrorBits,
    FlowValid,
    MessageType,
    NakCode,
    SensorFlags,
    StatusFlags,
)
from eyes_of_gui.protocol.params import PARAMS, PARAMS_BY_NAME, Param, ParamId  # noqa: F401

PROTOCOL_MAJOR = 1
PROTOCOL_MINOR = 0
FLOW_SCALE = 256
"""Flow and image-plane values travel as integers in 1/FLOW_SCALE pixel."""

MAX_TEXT_BYTES = 64
"""Longest UTF-8 text field (firmware version, device and host names)."""

_M = TypeVar("_M", bound="Message")


class PayloadError(ValueError):
    """A payload that does not hold the message its type id announces (too short, bad text)."""


class PidLimits(NamedTuple):
    """STorM32 BGC PID register ranges, in the integer steps that travel on the wire."""

    kp_centi_max: int = 3000
    ki_max: int = 3200
    kd_tenthousandths_max: int = 8000


PID_LIMITS = PidLimits()


class Field(NamedTuple):
    """One payload field as the spec lists it: name, C type, unit and meaning.

    ``ctype`` is a C99 fixed-width type (``uint8_t`` ... ``uint64_t``, ``int8_t`` ...,
    ``float`` = IEEE 754 binary32), an array of one (``int16_t[3]``, ``uint8_t[H*W]``) or
    ``text`` (a uint8_t byte count followed by that many UTF-8 bytes). All little-endian.
    """

    name: str
    ctype: str
    unit: str
    meaning: str


class Message:
    """Base of every message: a type id and a payload codec.

    Subclasses are frozen dataclasses. Decoders accept payloads longer than the layout they know
    (a newer minor version may append fields) and reject shorter ones with ``PayloadError``.
    """

    __slots__ = ()
    TYPE_ID: ClassVar[int]
    LAYOUT: ClassVar[tuple[Field, ...]]
    """The payload's fields in wire order (the spec's table is generated from it)."""

    def encode_payload(self) -> bytes:
        """The payload bytes of this message (without header, CRC or COBS)."""
        raise NotImplementedError

    @classmethod
    def decode_payload(cls: type[_M], payload: bytes) -> _M:
        """The message held by ``payload``; ``PayloadError`` (or ``struct.error``) if it can't."""
        raise NotImplementedError


class Command(Message):
    """A host -> device message; the device answers each with ACK or NAK carrying its seq.

    ``REPLY_TYPE`` names the message the device sends just before the ACK, when there is one.
    """

    __slots__ = ()
    REPLY_TYPE: ClassVar[type[Message] | None] = None


MESSAGE_TYPES: dict[int, type[Message]] = {}


def register(cls: type[_M]) -> type[_M]:
    """Add a message class to ``MESSAGE_TYPES`` under its ``TYPE_ID`` (ids must be unique)."""
    if cls.TYPE_ID in MESSAGE_TYPES:
        raise ValueError(f"type id 0x{cls.TYPE_ID:02X} used twice")
    MESSAGE_TYPES[cls.TYPE_ID] = cls
    return cls


def _pack_text(text: str, field: str) -> bytes:
    raw = text.encode("utf-8")
    if len(raw) > MAX_TEXT_BYTES:
        raise ValueError(f"{field} is {len(raw)} bytes in UTF-8, at most {MAX_TEXT_BYTES}")
    return bytes((len(raw),)) + raw


def _unpack_text(payload: bytes, offset: int) -> tuple[str, int]:
    if offset >= len(payload):
        raise PayloadError("text field missing")
    end = offset + 1 + payload[offset]
    if end > len(payload):
        raise PayloadError("text field longer than the payload")
    return payload[offset + 1:end].decode("utf-8", errors="replace"), end


def _need(payload: bytes, size: int, name: str) -> None:
    if len(payload) < size:
        raise PayloadError(f"{name} payload is {len(payload)} bytes, needs {size}")


class _EmptyCommand(Command):
    """A command without payload."""

    __slots__ = ()

    def encode_payload(self) -> bytes:
        return b""

    @classmethod
    def decode_payload(cls: type[_M], payload: bytes) -> _M:
        return cls()


# ---------------------------------------------------------------- device -> host


_HELLO_REPLY = struct.Struct("<BBBBBBIH")


@register
@dataclass(frozen=True, slots=True)
class HelloReply(Message):
    """The device's identity and geometry, answering HELLO (followed by the ACK)."""

    TYPE_ID: ClassVar[int] = MessageType.HELLO_REPLY
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("protocol_major", "uint8_t", "", "protocol major version; must equal the host's (1)"),
        Field("protocol_minor", "uint8_t", "", "protocol minor version (0)"),
        Field("sensor_width", "uint8_t", "px", "image width W of each sensor (18)"),
        Field("sensor_height", "uint8_t", "px", "image height H of each sensor (18)"),
        Field("sensor_bits", "uint8_t", "bit", "significant bits per pixel (6)"),
        Field("sensor_count", "uint8_t", "", "number of image sensors (2)"),
        Field("capabilities", "uint32_t", "", "Capability bits"),
        Field("max_payload", "uint16_t", "byte", "largest payload the device sends or accepts"),
        Field('firmware_version', 'text', '', 'e.g. "1.0.0"'),
        Field('device_name', 'text', '', 'e.g. "Eyes OF"'),
    )
    protocol_major: int
    protocol_minor: int
    firmware_version: str
    sensor_width: int
    sensor_height: int
    sensor_bits: int
    sensor_count: int
    capabilities: int
    max_payload: int
    device_name: str

    def encode_payload(self) -> bytes:
        return (
            _HELLO_REPLY.pack(
                self.protocol_major, self.protocol_minor, self.sensor_width,
                self.sensor_height, self.sensor_bits, self.sensor_count,
                self.capabilities, self.max_payload,
            )
            + _pack_text(self.firmware_version, "firmware_version")
            + _pack_text(self.device_name, "device_name")
        )

    @classmethod
    def decode_payload(cls, payload: bytes) -> HelloReply:
        _need(payload, _HELLO_REPLY.size, "HELLO_REPLY")
        major, minor, width, height, bits, count, caps, max_payload = _HELLO_REPLY.unpack_from(
            payload
        )
        firmware, offset = _unpack_text(payload, _HELLO_REPLY.size)
        name, _ = _unpack_text(payload, offset)
        return cls(major, minor, firmware, width, height, bits, count, caps, max_payload, name)


_STEREO_HEAD = struct.Struct("<IQQBB")
_SENSOR_HEAD = struct.Struct("<BBH")


def stereo_frame_payload_bytes(width: int, height: int) -> int:
    """Payload size of a STEREO_FRAME of two ``width`` x ``height`` images."""
    return _STEREO_HEAD.size + 2 * (_SENSOR_HEAD.size + width * height)


@dataclass(frozen=True, slots=True, eq=False)
class SensorFrame:
    """One sensor's image in a STEREO_FRAME (not a message by itself).

    ``pixels`` is an (H, W) uint8 array, row-major, row 0 at the top; values use the low
    ``sensor_bits`` bits (0..63 on the ADNS-2610). Arrays decoded from the wire are read-only.
    """

    pixels: np.ndarray
    squal: int
    pixel_sum: int
    flags: int

    def __post_init__(self) -> None:
        pixels = self.pixels
        if not isinstance(pixels, np.ndarray) or pixels.dtype != np.uint8:
            pixels = np.asarray(pixels, dtype=np.uint8)
            object.__setattr__(self, "pixels", pixels)
        if pixels.ndim != 2:
            raise ValueError(f"pixels must be (H, W), got shape {pixels.shape}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SensorFrame):
            return NotImplemented
        return (
            self.squal == other.squal
            and self.pixel_sum == other.pixel_sum
            and self.flags == other.flags
            and np.array_equal(self.pixels, other.pixels)
        )

    __hash__ = None  # type: ignore[assignment]  # holds an array


def _sensor_from_wire(payload: bytes, offset: int, shape: tuple[int, int]) -> SensorFrame:
    squal, flags, pixel_sum = _SENSOR_HEAD.unpack_from(payload, offset)
    count = shape[0] * shape[1]
    pixels = np.frombuffer(payload, np.uint8, count, offset + _SENSOR_HEAD.size).reshape(shape)
    frame = object.__new__(SensorFrame)
    # The array is a read-only view of the immutable payload, already (H, W) uint8.
    object.__setattr__(frame, "pixels", pixels)
    object.__setattr__(frame, "squal", squal)
    object.__setattr__(frame, "pixel_sum", pixel_sum)
    object.__setattr__(frame, "flags", flags)
    return frame


@register
@dataclass(frozen=True, slots=True)
class StereoFrame(Message):
    """Both sensors' images of one acquisition, with the device times it started and ended."""

    TYPE_ID: ClassVar[int] = MessageType.STEREO_FRAME
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field(
            "frame_id", "uint32_t", "",
            "acquisition counter, +1 per frame (also for frames not sent)",
        ),
        Field("t_start_us", "uint64_t", "us", "device time the readout started"),
        Field("t_end_us", "uint64_t", "us", "device time the readout ended"),
        Field("width", "uint8_t", "px", "W"),
        Field("height", "uint8_t", "px", "H"),
        Field("left.squal", "uint8_t", "", "sensor SQUAL register (surface quality)"),
        Field("left.flags", "uint8_t", "", "SensorFlags bits"),
        Field("left.pixel_sum", "uint16_t", "", "sensor Pixel_Sum register, widened"),
        Field(
            "left.pixels", "uint8_t[H*W]", "",
            "row-major, row 0 at the top; low sensor_bits bits",
        ),
        Field("right.squal", "uint8_t", "", "sensor SQUAL register (surface quality)"),
        Field("right.flags", "uint8_t", "", "SensorFlags bits"),
        Field("right.pixel_sum", "uint16_t", "", "sensor Pixel_Sum register, widened"),
        Field(
            "right.pixels", "uint8_t[H*W]", "",
            "row-major, row 0 at the top; low sensor_bits bits",
        ),
    )
    frame_id: int
    t_start_us: int
    t_end_us: int
    left: SensorFrame
    right: SensorFrame

    def __post_init__(self) -> None:
        if self.left.pixels.shape != self.right.pixels.shape:
            raise ValueError(
                f"left and right pixels differ in shape: {self.left.pixels.shape} "
                f"vs {self.right.pixels.shape}"
            )

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of each sensor's image."""
        return self.left.pixels.shape  # type: ignore[return-value]

    def encode_payload(self) -> bytes:
        height, width = self.left.pixels.shape
        parts = [_STEREO_HEAD.pack(self.frame_id, self.t_start_us, self.t_end_us, width, height)]
        for sensor in (self.left, self.right):
            parts.append(_SENSOR_HEAD.pack(sensor.squal, sensor.flags, sensor.pixel_sum))
            parts.append(np.ascontiguousarray(sensor.pixels).tobytes())
        return b"".join(parts)

    @classmethod
    def decode_payload(cls, payload: bytes) -> StereoFrame:
        _need(payload, _STEREO_HEAD.size, "STEREO_FRAME")
        frame_id, t_start_us, t_end_us, width, height = _STEREO_HEAD.unpack_from(payload)
        sensor_size = _SENSOR_HEAD.size + width * height
        _need(payload, _STEREO_HEAD.size + 2 * sensor_size, "STEREO_FRAME")
        if not isinstance(payload, bytes):
            payload = bytes(payload)
        shape = (height, width)
        left = _sensor_from_wire(payload, _STEREO_HEAD.size, shape)
        right = _sensor_from_wire(payload, _STEREO_HEAD.size + sensor_size, shape)
        frame = object.__new__(cls)
        object.__setattr__(frame, "frame_id", frame_id)
        object.__setattr__(frame, "t_start_us", t_start_us)
        object.__setattr__(frame, "t_end_us", t_end_us)
        object.__setattr__(frame, "left", left)
        object.__setattr__(frame, "right", right)
        return frame


_FLOW = struct.Struct("<IQ7iB4i")


@register
@dataclass(frozen=True, slots=True)
class FlowReport(Message):
    """Optical flow of one frame pair and the correction the platform applies for it.

    ``*_q`` values are in 1/FLOW_SCALE px: per-sensor and fused (mean of both) displacement,
    ``rotation_q`` = left dy - right dy (rotation about the x axis, Fig. 7 of the paper), and the
    image-plane correction (the GUI's green arrow). ``correction_pitch_cdeg`` and
    ``correction_yaw_cdeg`` are the gimbal setpoint changes made for this frame.
    """

    TYPE_ID: ClassVar[int] = MessageType.FLOW
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("frame_id", "uint32_t", "", "frame the flow ends at (the later frame of the pair)"),
        Field("t_us", "uint64_t", "us", "device time the flow was computed"),
        Field("left_dx_q", "int32_t", "1/256 px", "left sensor displacement, x (right +)"),
        Field("left_dy_q", "int32_t", "1/256 px", "left sensor displacement, y (down +)"),
        Field("right_dx_q", "int32_t", "1/256 px", "right sensor displacement, x"),
        Field("right_dy_q", "int32_t", "1/256 px", "right sensor displacement, y"),
        Field("fused_dx_q", "int32_t", "1/256 px", "(left + right) / 2, x"),
        Field("fused_dy_q", "int32_t", "1/256 px", "(left + right) / 2, y"),
        Field(
            "rotation_q", "int32_t", "1/256 px",
            "left dy - right dy (rotation about the x axis)",
        ),
        Field("valid_flags", "uint8_t", "", "FlowValid bits"),
        Field(
            "correction_dx_q", "int32_t", "1/256 px",
            "image-plane correction applied, x (the green arrow)",
        ),
        Field("correction_dy_q", "int32_t", "1/256 px", "image-plane correction applied, y"),
        Field(
            "correction_pitch_cdeg", "int32_t", "0.01 deg",
            "pitch setpoint change for this frame",
        ),
        Field("correction_yaw_cdeg", "int32_t", "0.01 deg", "yaw setpoint change for this frame"),
    )
    frame_id: int
    t_us: int
    left_dx_q: int
    left_dy_q: int
    right_dx_q: int
    right_dy_q: int
    fused_dx_q: int
    fused_dy_q: int
    rotation_q: int
    valid_flags: int
    correction_dx_q: int
    correction_dy_q: int
    correction_pitch_cdeg: int
    correction_yaw_cdeg: int

    def encode_payload(self) -> bytes:
        return _FLOW.pack(
            self.frame_id, self.t_us, self.left_dx_q, self.left_dy_q, self.right_dx_q,
            self.right_dy_q, self.fused_dx_q, self.fused_dy_q, self.rotation_q,
            self.valid_flags, self.correction_dx_q, self.correction_dy_q,
            self.correction_pitch_cdeg, self.correction_yaw_cdeg,
        )

    @classmethod
    def decode_payload(cls, payload: bytes) -> FlowReport:
        return cls(*_FLOW.unpack_from(payload))

    @property
    def left_dx(self) -> float:
        return self.left_dx_q / FLOW_SCALE

    @property
    def left_dy(self) -> float:
        return self.left_dy_q / FLOW_SCALE

    @property
    def right_dx(self) -> float:
        return self.right_dx_q / FLOW_SCALE

    @property
    def right_dy(self) -> float:
        return self.right_dy_q / FLOW_SCALE

    @property
    def fused_dx(self) -> float:
        return self.fused_dx_q / FLOW_SCALE

    @property
    def fused_dy(self) -> float:
        return self.fused_dy_q / FLOW_SCALE

    @property
    def rotation(self) -> float:
        """Left dy minus right dy, in px."""
        return self.rotation_q / FLOW_SCALE

    @property
    def correction_dx(self) -> float:
        return self.correction_dx_q / FLOW_SCALE

    @property
    def correction_dy(self) -> float:
        return self.correction_dy_q / FLOW_SCALE

    @property
    def correction_pitch_deg(self) -> float:
        return self.correction_pitch_cdeg / 100.0

    @property
    def correction_yaw_deg(self) -> float:
        return self.correction_yaw_cdeg / 100.0

    @property
    def left_valid(self) -> bool:
        return bool(self.valid_flags & FlowValid.LEFT_VALID)

    @property
    def right_valid(self) -> bool:
        return bool(self.valid_flags & FlowValid.RIGHT_VALID)

    @property
    def fused_valid(self) -> bool:
        return bool(self.valid_flags & FlowValid.FUSED_VALID)


_ATTITUDE = struct.Struct("<Q4f3i3h3h")


@register
@dataclass(frozen=True, slots=True)
class Attitude(Message):
    """Gimbal attitude from the IMU: quaternion, Euler angles and the raw MPU6050 samples."""

    TYPE_ID: ClassVar[int] = MessageType.ATTITUDE
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("t_us", "uint64_t", "us", "device time of the IMU sample"),
        Field("quat_w", "float", "", "attitude quaternion, scalar part (IEEE 754 binary32)"),
        Field("quat_x", "float", "", "quaternion x"),
        Field("quat_y", "float", "", "quaternion y"),
        Field("quat_z", "float", "", "quaternion z"),
        Field("pitch_cdeg", "int32_t", "0.01 deg", "pitch"),
        Field("roll_cdeg", "int32_t", "0.01 deg", "roll"),
        Field("yaw_cdeg", "int32_t", "0.01 deg", "yaw"),
        Field(
            "gyro_raw", "int16_t[3]", "LSB",
            "MPU6050 gyro x, y, z; 131 LSB per deg/s (+-250 deg/s)",
        ),
        Field("accel_raw", "int16_t[3]", "LSB", "MPU6050 accel x, y, z; 16384 LSB per g (+-2 g)"),
    )
    t_us: int
    quat_w: float
    quat_x: float
    quat_y: float
    quat_z: float
    pitch_cdeg: int
    roll_cdeg: int
    yaw_cdeg: int
    gyro_raw: tuple[int, int, int]
    accel_raw: tuple[int, int, int]

    def encode_payload(self) -> bytes:
        return _ATTITUDE.pack(
            self.t_us, self.quat_w, self.quat_x, self.quat_y, self.quat_z, self.pitch_cdeg,
            self.roll_cdeg, self.yaw_cdeg, *self.gyro_raw, *self.accel_raw,
        )

    @classmethod
    def decode_payload(cls, payload: bytes) -> Attitude:
        v = _ATTITUDE.unpack_from(payload)
        return cls(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8:11], v[11:14])

    @property
    def pitch_deg(self) -> float:
        return self.pitch_cdeg / 100.0

    @property
    def roll_deg(self) -> float:
        return self.roll_cdeg / 100.0

    @property
    def yaw_deg(self) -> float:
        return self.yaw_cdeg / 100.0


_STATUS = struct.Struct("<QBBHIIII")


@register
@dataclass(frozen=True, slots=True)
class Status(Message):
    """Periodic device state: mode, flags, current errors and counters since boot."""

    TYPE_ID: ClassVar[int] = MessageType.STATUS
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("t_us", "uint64_t", "us", "device time"),
        Field("mode", "uint8_t", "", "DeviceMode"),
        Field("flags", "uint8_t", "", "StatusFlags bits"),
        Field("error_bits", "uint16_t", "", "ErrorBits present now"),
        Field("frames_captured", "uint32_t", "", "frames acquired since boot"),
        Field("frames_dropped", "uint32_t", "", "frames not sent for lack of UART time since boot"),
        Field(
            "commands_received", "uint32_t", "",
            "valid command frames since boot (duplicates included)",
        ),
        Field("frame_period_us", "uint32_t", "us", "measured time between the last two frames"),
    )
    t_us: int
    mode: int
    flags: int
    error_bits: int
    frames_captured: int
    frames_dropped: int
    commands_received: int
    frame_period_us: int

    def encode_payload(self) -> bytes:
        return _STATUS.pack(
            self.t_us, self.mode, self.flags, self.error_bits, self.frames_captured,
            self.frames_dropped, self.commands_received, self.frame_period_us,
        )

    @classmethod
    def decode_payload(cls, payload: bytes) -> Status:
        return cls(*_STATUS.unpack_from(payload))


_ACK = struct.Struct("<HB")
_NAK = struct.Struct("<HBB")


@register
@dataclass(frozen=True, slots=True)
class Ack(Message):
    """The command with this seq and type was accepted (sent again for a duplicate)."""

    TYPE_ID: ClassVar[int] = MessageType.ACK
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("command_seq", "uint16_t", "", "seq of the command"),
        Field("command_type", "uint8_t", "", "type id of the command"),
    )
    command_seq: int
    command_type: int

    def encode_payload(self) -> bytes:
        return _ACK.pack(self.command_seq, self.command_type)

    @classmethod
    def decode_payload(cls, payload: bytes) -> Ack:
        return cls(*_ACK.unpack_from(payload))


@register
@dataclass(frozen=True, slots=True)
class Nak(Message):
    """The command with this seq and type was refused; ``code`` is a ``NakCode``."""

    TYPE_ID: ClassVar[int] = MessageType.NAK
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("command_seq", "uint16_t", "", "seq of the command"),
        Field("command_type", "uint8_t", "", "type id of the command"),
        Field("code", "uint8_t", "", "NakCode"),
    )
    command_seq: int
    command_type: int
    code: int

    def encode_payload(self) -> bytes:
        return _NAK.pack(self.command_seq, self.command_type, self.code)

    @classmethod
    def decode_payload(cls, payload: bytes) -> Nak:
        return cls(*_NAK.unpack_from(payload))


_PID = struct.Struct("<BHHH")


@register
@dataclass(frozen=True, slots=True)
class PidValues(Message):
    """One axis' PID gains in STorM32 steps (answers GET_PID and SET_PID).

    ``ki`` is both the wire step and the gain (STorM32 I steps are 1); ``kp`` and ``kd`` are the
    float gains of ``kp_centi`` and ``kd_tenthousandths``.
    """

    TYPE_ID: ClassVar[int] = MessageType.PID_VALUES
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("axis", "uint8_t", "", "Axis"),
        Field("kp_centi", "uint16_t", "0.01", "P gain, 0..3000 = 0.00..30.00"),
        Field("ki", "uint16_t", "1", "I gain, 0..3200"),
        Field("kd_tenthousandths", "uint16_t", "0.0001", "D gain, 0..8000 = 0.0000..0.8000"),
    )
    axis: int
    kp_centi: int
    ki: int
    kd_tenthousandths: int

    def encode_payload(self) -> bytes:
        return _PID.pack(self.axis, self.kp_centi, self.ki, self.kd_tenthousandths)

    @classmethod
    def decode_payload(cls, payload: bytes) -> PidValues:
        return cls(*_PID.unpack_from(payload))

    @property
    def kp(self) -> float:
        return self.kp_centi / 100.0

    @property
    def kd(self) -> float:
        return self.kd_tenthousandths / 10000.0


_PARAM_ID = struct.Struct("<H")
_PARAM_VALUE = struct.Struct("<Hi")


@register
@dataclass(frozen=True, slots=True)
class ParamValue(Message):
    """The current value of one parameter (answers GET_PARAM and SET_PARAM)."""

    TYPE_ID: ClassVar[int] = MessageType.PARAM_VALUE
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("param_id", "uint16_t", "", "ParamId"),
        Field("value", "int32_t", "", "in the parameter's unit"),
    )
    param_id: int
    value: int

    def encode_payload(self) -> bytes:
        return _PARAM_VALUE.pack(self.param_id, self.value)

    @classmethod
    def decode_payload(cls, payload: bytes) -> ParamValue:
        return cls(*_PARAM_VALUE.unpack_from(payload))


# ---------------------------------------------------------------- host -> device


_HELLO = struct.Struct("<BB")


@register
@dataclass(frozen=True, slots=True)
class Hello(Command):
    """Open a session: the host's protocol version and name; answered by HELLO_REPLY and ACK."""

    TYPE_ID: ClassVar[int] = MessageType.HELLO
    REPLY_TYPE: ClassVar[type[Message] | None] = HelloReply
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("protocol_major", "uint8_t", "", "host's protocol major version (1)"),
        Field("protocol_minor", "uint8_t", "", "host's minor (0)"),
        Field('host_name', 'text', '', 'e.g. "eyes-of-gui"'),
    )
    protocol_major: int = PROTOCOL_MAJOR
    protocol_minor: int = PROTOCOL_MINOR
    host_name: str = ""

    def encode_payload(self) -> bytes:
        return _HELLO.pack(self.protocol_major, self.protocol_minor) + _pack_text(
            self.host_name, "host_name"
        )

    @classmethod
    def decode_payload(cls, payload: bytes) -> Hello:
        _need(payload, _HELLO.size, "HELLO")
        major, minor = _HELLO.unpack_from(payload)
        name, _ = _unpack_text(payload, _HELLO.size)
        return cls(major, minor, name)


@register
@dataclass(frozen=True, slots=True)
class Ping(_EmptyCommand):
    """Check the link; only the ACK answers."""

    TYPE_ID: ClassVar[int] = MessageType.PING
    LAYOUT: ClassVar[tuple[Field, ...]] = ()


@register
@dataclass(frozen=True, slots=True)
class Start(_EmptyCommand):
    """Start acquiring and streaming (IDLE -> STREAMING)."""

    TYPE_ID: ClassVar[int] = MessageType.START
    LAYOUT: ClassVar[tuple[Field, ...]] = ()


@register
@dataclass(frozen=True, slots=True)
class Stop(_EmptyCommand):
    """Stop acquiring, flow and tracking (any mode -> IDLE)."""

    TYPE_ID: ClassVar[int] = MessageType.STOP
    LAYOUT: ClassVar[tuple[Field, ...]] = ()


@register
@dataclass(frozen=True, slots=True)
class SetReference(_EmptyCommand):
    """Take the next frame as reference and start computing flow against it (-> FLOW)."""

    TYPE_ID: ClassVar[int] = MessageType.SET_REFERENCE
    LAYOUT: ClassVar[tuple[Field, ...]] = ()


@register
@dataclass(frozen=True, slots=True)
class Calibrate(_EmptyCommand):
    """Store the current frame as the reference position to track movement against."""

    TYPE_ID: ClassVar[int] = MessageType.CALIBRATE
    LAYOUT: ClassVar[tuple[Field, ...]] = ()


_MOVE = struct.Struct("<BH")


@register
@dataclass(frozen=True, slots=True)
class Move(Command):
    """Turn the gimbal one step in a ``Direction``, in centidegrees."""

    TYPE_ID: ClassVar[int] = MessageType.MOVE
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("direction", "uint8_t", "", "Direction"),
        Field("step_cdeg", "uint16_t", "0.01 deg", "step size"),
    )
    direction: int
    step_cdeg: int

    def encode_payload(self) -> bytes:
        return _MOVE.pack(self.direction, self.step_cdeg)

    @classmethod
    def decode_payload(cls, payload: bytes) -> Move:
        return cls(*_MOVE.unpack_from(payload))


_BOOL = struct.Struct("<B")


@register
@dataclass(frozen=True, slots=True)
class SetTracking(Command):
    """Switch tracking (the gimbal follows the fused flow) on or off."""

    TYPE_ID: ClassVar[int] = MessageType.SET_TRACKING
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("enabled", "uint8_t", "", "1 on, 0 off (any non-zero is on)"),
    )
    enabled: bool

    def encode_payload(self) -> bytes:
        return _BOOL.pack(1 if self.enabled else 0)

    @classmethod
    def decode_payload(cls, payload: bytes) -> SetTracking:
        (value,) = _BOOL.unpack_from(payload)
        return cls(value != 0)


@register
@dataclass(frozen=True, slots=True)
class SetPid(Command):
    """Set one axis' PID gains in STorM32 steps; the device answers PID_VALUES, then ACK."""

    TYPE_ID: ClassVar[int] = MessageType.SET_PID
    REPLY_TYPE: ClassVar[type[Message] | None] = PidValues
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("axis", "uint8_t", "", "Axis"),
        Field("kp_centi", "uint16_t", "0.01", "P gain, 0..3000 = 0.00..30.00"),
        Field("ki", "uint16_t", "1", "I gain, 0..3200"),
        Field("kd_tenthousandths", "uint16_t", "0.0001", "D gain, 0..8000 = 0.0000..0.8000"),
    )
    axis: int
    kp_centi: int
    ki: int
    kd_tenthousandths: int

    @classmethod
    def from_gains(cls, axis: int, kp: float, ki: float, kd: float) -> SetPid:
        """Round float gains (P 0..30, I 0..3200, D 0..0.8) to the wire's integer steps."""
        return cls(axis, round(kp * 100), round(ki), round(kd * 10000))

    def encode_payload(self) -> bytes:
        return _PID.pack(self.axis, self.kp_centi, self.ki, self.kd_tenthousandths)

    @classmethod
    def decode_payload(cls, payload: bytes) -> SetPid:
        return cls(*_PID.unpack_from(payload))


_AXIS = struct.Struct("<B")


@register
@dataclass(frozen=True, slots=True)
class GetPid(Command):
    """Ask for one axis' PID gains; the device answers PID_VALUES, then ACK."""

    TYPE_ID: ClassVar[int] = MessageType.GET_PID
    REPLY_TYPE: ClassVar[type[Message] | None] = PidValues
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("axis", "uint8_t", "", "Axis"),
    )
    axis: int

    def encode_payload(self) -> bytes:
        return _AXIS.pack(self.axis)

    @classmethod
    def decode_payload(cls, payload: bytes) -> GetPid:
        return cls(*_AXIS.unpack_from(payload))


@register
@dataclass(frozen=True, slots=True)
class GetParam(Command):
    """Ask for one parameter; the device answers PARAM_VALUE, then ACK (NAK UNKNOWN_PARAM)."""

    TYPE_ID: ClassVar[int] = MessageType.GET_PARAM
    REPLY_TYPE: ClassVar[type[Message] | None] = ParamValue
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("param_id", "uint16_t", "", "ParamId"),
    )
    param_id: int

    def encode_payload(self) -> bytes:
        return _PARAM_ID.pack(self.param_id)

    @classmethod
    def decode_payload(cls, payload: bytes) -> GetParam:
        return cls(*_PARAM_ID.unpack_from(payload))


@register
@dataclass(frozen=True, slots=True)
class SetParam(Command):
    """Set one parameter; the device answers PARAM_VALUE with the value now in force, then ACK."""

    TYPE_ID: ClassVar[int] = MessageType.SET_PARAM
    REPLY_TYPE: ClassVar[type[Message] | None] = ParamValue
    LAYOUT: ClassVar[tuple[Field, ...]] = (
        Field("param_id", "uint16_t", "", "ParamId"),
        Field("value", "int32_t", "", "in the parameter's unit"),
    )
    param_id: int
    value: int

    def encode_payload(self) -> bytes:
        return _PARAM_VALUE.pack(self.param_id, self.value)

    @classmethod
    def decode_payload(cls, payload: bytes) -> SetParam:
        return cls(*_PARAM_VALUE.unpack_from(payload))


COMMAND_TYPES: dict[int, type[Command]] = {
    type_id: cls for type_id, cls in MESSAGE_TYPES.items() if issubclass(cls, Command)
}
