"""STEREO_FRAME: both sensors' images of one acquisition, the message with a codec of its own.

Its images are H x W with H and W in the payload, so ``LAYOUT`` is declared here field by field
(the head, then each sensor's registers and pixels) and the two structs are made from it.
Decoding never loops over pixels: each image is a read-only ``np.frombuffer`` view of the
payload. Immutable values and pure functions, any thread.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from eyes_of_gui.protocol.codes import MessageType
from eyes_of_gui.protocol.wire import Field, Message, PayloadError, fixed_struct, message


@dataclasses.dataclass(frozen=True, slots=True, eq=False)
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


_STEREO_HEAD_FIELDS = (
    Field.of("frame_id", "u32", "acquisition counter, +1 per frame (also for frames not sent)"),
    Field.of("t_start_us", "u64", "device time the readout started", "us"),
    Field.of("t_end_us", "u64", "device time the readout ended", "us"),
    Field.of("width", "u8", "W", "px"),
    Field.of("height", "u8", "H", "px"),
)
_SENSOR_HEAD_FIELDS = (
    Field.of("squal", "u8", "sensor SQUAL register (surface quality)"),
    Field.of("flags", "u8", "SensorFlags bits"),
    Field.of("pixel_sum", "u16", "sensor Pixel_Sum register, widened"),
)
_PIXELS_FIELD = Field.of("pixels", "u8[H*W]", "row-major, row 0 at the top; low sensor_bits bits")
_STEREO_HEAD = fixed_struct(_STEREO_HEAD_FIELDS)
_SENSOR_HEAD = fixed_struct(_SENSOR_HEAD_FIELDS)


def _sensor_layout(side: str) -> tuple[Field, ...]:
    return tuple(f._replace(name=f"{side}.{f.name}")
                 for f in (*_SENSOR_HEAD_FIELDS, _PIXELS_FIELD))


def stereo_frame_payload_bytes(width: int, height: int) -> int:
    """Payload size of a STEREO_FRAME of two ``width`` x ``height`` images."""
    return _STEREO_HEAD.size + 2 * (_SENSOR_HEAD.size + width * height)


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


@message(MessageType.STEREO_FRAME)
class StereoFrame(Message):
    """Both sensors' images of one acquisition, with the device times it started and ended."""

    LAYOUT: ClassVar[tuple[Field, ...]] = (
        *_STEREO_HEAD_FIELDS, *_sensor_layout("left"), *_sensor_layout("right")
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
        if len(payload) < _STEREO_HEAD.size:
            raise PayloadError(f"STEREO_FRAME payload is {len(payload)} bytes, needs "
                               f"{_STEREO_HEAD.size}")
        frame_id, t_start_us, t_end_us, width, height = _STEREO_HEAD.unpack_from(payload)
        sensor_size = _SENSOR_HEAD.size + width * height
        if len(payload) < _STEREO_HEAD.size + 2 * sensor_size:
            raise PayloadError(f"STEREO_FRAME payload is {len(payload)} bytes, needs "
                               f"{_STEREO_HEAD.size + 2 * sensor_size} for {width}x{height}")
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
