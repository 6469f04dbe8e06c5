"""The C core's pure functions, callable from Python: what the tests and benchmarks hold against
the spec and ``eyes_of_gui.flow`` (CRC-32, COBS, frames, the command decoder and the stream
decoder, the message encoders, the flow in its three forms, stereo fusion, the quaternion, the
predictive tracking law).

Thin ``ctypes`` wrappers over ``port/host/host_port.c``'s entry points; numpy frames are
passed as contiguous ``uint8`` buffers. The functions that keep work space in the library
(flow, stream decoding) are not thread-safe. Any thread otherwise.
"""

from __future__ import annotations

import ctypes
from typing import NamedTuple

import numpy as np

from eyes_of_gui.sim.device import library

DECODE_OK, DECODE_NOT_COMMAND, DECODE_BAD_PAYLOAD = 0, 1, 2
FLOW_REASONS = ("valid", "uniform", "uniform current", "aperture", "no convergence",
                "bad size", "range")
CRC_BITWISE, CRC_TABLE, CRC_SLICE4, CRC_DEFAULT = 0, 1, 2, 3


def _lib() -> ctypes.CDLL:
    return library.load()


def _buffer(data: bytes | bytearray) -> ctypes.Array:
    return (ctypes.c_uint8 * max(1, len(data))).from_buffer_copy(bytes(data) or b"\x00")


def crc32(data: bytes, crc: int = 0, impl: int = CRC_DEFAULT) -> int:
    return int(_lib().host_crc32(impl, crc, _buffer(data), len(data)))


def cobs_encode(data: bytes) -> bytes:
    out = (ctypes.c_uint8 * (len(data) + len(data) // 254 + 2))()
    n = _lib().host_cobs_encode(_buffer(data), len(data), out)
    return bytes(out[:n])


def cobs_decode(data: bytes) -> bytes | None:
    """The decoded bytes, or None for invalid COBS."""
    buf = _buffer(data)
    n = _lib().host_cobs_decode(buf, len(data))
    return None if n < 0 else bytes(buf[:n])


def frame(type_id: int, seq: int, payload: bytes, flags: int = 0) -> bytes:
    """A whole wire frame (both delimiters) built by the core."""
    out = (ctypes.c_uint8 * (len(payload) + len(payload) // 254 + 16))()
    n = _lib().host_frame(type_id, seq, flags, _buffer(payload), len(payload), out)
    return bytes(out[:n])


def encode(type_id: int, fields: list[int], *, floats: tuple[float, ...] = (),
           texts: tuple[str, ...] = (), pixels: bytes = b"", minor: int = 1) -> bytes:
    """A device -> host payload from its fields (see host_encode in host_port.h)."""
    ints = (ctypes.c_int64 * max(1, len(fields)))(*fields)
    dbl = (ctypes.c_double * 4)(*floats)
    encoded = [t.encode("utf-8") for t in texts]
    strs = (ctypes.c_char_p * 3)(*encoded)
    out = (ctypes.c_uint8 * 70000)()
    n = _lib().host_encode(type_id, ints, dbl, strs, _buffer(pixels), minor, out)
    return bytes(out[:n])


def decode_command(type_id: int, payload: bytes) -> tuple[int, ...]:
    """(result, fields...) of the core's command decoder."""
    out = (ctypes.c_int64 * 8)()
    _lib().host_decode_command(type_id, _buffer(payload), len(payload), out)
    return tuple(out)


class StreamResult(NamedTuple):
    frames: list[tuple[int, int, int, int]]
    """(type, seq, flags, payload length) of each intact frame, in order."""
    bytes: int
    delivered: int
    crc_errors: int
    framing_errors: int
    oversize: int
    sync_bytes: int


def decode_stream(data: bytes, max_frames: int = 100_000) -> StreamResult:
    frames = (ctypes.c_int64 * (4 * max_frames))()
    stats = (ctypes.c_int64 * 6)()
    n = _lib().host_decode_stream(_buffer(data), len(data), frames, max_frames, stats)
    rows = [tuple(frames[4 * i:4 * i + 4]) for i in range(n)]
    return StreamResult(rows, *stats)  # type: ignore[arg-type]


def _frame_pair(reference: np.ndarray, current: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ref = np.ascontiguousarray(reference, dtype=np.uint8)
    cur = np.ascontiguousarray(current, dtype=np.uint8)
    if ref.shape != cur.shape or ref.ndim != 2:
        raise ValueError("two frames of the same (H, W) shape")
    return ref, cur


class FixedResult(NamedTuple):
    dx_q: int
    dy_q: int
    code: int
    a: int
    b: int
    c: int
    d: int
    e: int
    det: int


def flow_fixed(reference: np.ndarray, current: np.ndarray, dref: int = 1,
               aperture_k: int = 10) -> FixedResult:
    """The core's integer flow of a whole pair (``eyes_flow_fixed``)."""
    ref, cur = _frame_pair(reference, current)
    out = (ctypes.c_int64 * 9)()
    _lib().host_flow_fixed(ref.ctypes.data, cur.ctypes.data, ref.shape[1], ref.shape[0], dref,
                           aperture_k, out)
    return FixedResult(*out)


class StreamingResult(NamedTuple):
    dx_q: int
    dy_q: int
    code: int
    partial_sums: int
    first_sum_at: int


def flow_streaming(reference: np.ndarray, current: np.ndarray, dref: int = 1,
                   aperture_k: int = 10) -> StreamingResult:
    """The current frame pushed pixel by pixel into the core's accumulator, then solved."""
    ref, cur = _frame_pair(reference, current)
    out = (ctypes.c_int64 * 5)()
    _lib().host_flow_streaming(ref.ctypes.data, cur.ctypes.data, ref.shape[1], ref.shape[0],
                               dref, aperture_k, out)
    return StreamingResult(*out)


def flow_shifted(reference: np.ndarray, current: np.ndarray, dref: int, shift: tuple[int, int],
                 aperture_k: int = 10) -> tuple[int, int, int]:
    """(dx_q, dy_q, code) of the paper's method around a whole-pixel shift (x, y)."""
    ref, cur = _frame_pair(reference, current)
    out = (ctypes.c_int64 * 3)()
    _lib().host_flow_shifted(ref.ctypes.data, cur.ctypes.data, ref.shape[1], ref.shape[0], dref,
                             shift[0], shift[1], aperture_k, out)
    return out[0], out[1], int(out[2])


class RefinedResult(NamedTuple):
    dx: float
    dy: float
    code: int
    iterations: int


def flow_refined(reference: np.ndarray, current: np.ndarray, dref: int = 1,
                 aperture_k: int = 10) -> RefinedResult:
    ref, cur = _frame_pair(reference, current)
    out = (ctypes.c_double * 4)()
    _lib().host_flow_refined(ref.ctypes.data, cur.ctypes.data, ref.shape[1], ref.shape[0],
                             dref, aperture_k, out)
    return RefinedResult(out[0], out[1], int(out[2]), int(out[3]))


def fuse(left: tuple[int, int, bool], right: tuple[int, int, bool]) -> tuple[int, ...]:
    """(dx_q, dy_q, rotation_q, valid, both) of the core's stereo fusion."""
    out = (ctypes.c_int32 * 5)()
    _lib().host_fuse(left[0], left[1], int(left[2]), right[0], right[1], int(right[2]), out)
    return tuple(out)


def quaternion(yaw_deg: float, pitch_deg: float, roll_deg: float) -> tuple[float, ...]:
    out = (ctypes.c_float * 4)()
    _lib().host_quaternion(yaw_deg, pitch_deg, roll_deg, out)
    return tuple(out)


def sin(x: float) -> float:
    return float(_lib().host_sin(x))


def cos(x: float) -> float:
    return float(_lib().host_cos(x))


def round_half_away(x: float) -> int:
    return int(_lib().host_round_half_away(x))


# ---------------------------------------------------------------- the predictive tracking law

_I64 = ctypes.c_int64


class TrackingGains(ctypes.Structure):
    """``eyes_tracking_gains``: the predictive law's parameters, in their integer units."""

    _fields_ = tuple((name, _I64) for name in (
        "alpha_permille", "beta_permille", "lead_us", "renew_permille", "roll_permille",
        "fov_cdeg", "width", "pitch_limit_cdeg", "yaw_limit_cdeg"))

    def __init__(self, *, alpha_permille: int = 1000, beta_permille: int = 950,
                 lead_us: int = 75_000, renew_permille: int = 750, roll_permille: int = 100,
                 fov_cdeg: int = 10_000, width: int = 18, pitch_limit_cdeg: int = 12_000,
                 yaw_limit_cdeg: int = 18_000) -> None:
        super().__init__(alpha_permille, beta_permille, lead_us, renew_permille, roll_permille,
                         fov_cdeg, width, pitch_limit_cdeg, yaw_limit_cdeg)


class FrameMeasurement(ctypes.Structure):
    """``eyes_measurement``: what the law takes from one frame (the attitude at its exposure
    in cdeg, the fused flow in 1/256 px, the method's accurate range ``range_q``)."""

    _fields_ = (("t_exposure_us", _I64), ("pitch_cdeg", _I64), ("roll_cdeg", _I64),
                ("yaw_cdeg", _I64), ("fused_dx_q", _I64), ("fused_dy_q", _I64),
                ("rotation_q", _I64), ("fused_valid", ctypes.c_uint8),
                ("rotation_valid", ctypes.c_uint8), ("range_q", _I64))


class AxisFilter(ctypes.Structure):
    """``eyes_axis_filter``: one axis's bearing (cdeg), rate (cdeg/s) and, fed by the moving
    region, acceleration (cdeg/s^2) at ``t_us``."""

    _fields_ = (("bearing_cdeg", _I64), ("rate_cdeg_s", _I64), ("t_us", _I64),
                ("pending_cdeg_s", _I64), ("residual_cdeg", _I64), ("accel_cdeg_s2", _I64),
                ("ready", ctypes.c_uint8))


class TargetFix(ctypes.Structure):
    """``eyes_target_fix``: the moving region's bearing at ``t_us`` (the middle of two
    exposures), or none (``valid`` 0)."""

    _fields_ = (("valid", ctypes.c_uint8), ("t_us", _I64), ("yaw_cdeg", _I64),
                ("pitch_cdeg", _I64), ("weight_q8", _I64))


class _Predictive(ctypes.Structure):
    _fields_ = (("pitch", AxisFilter), ("yaw", AxisFilter), ("roll", AxisFilter),
                ("offset_dx_q", _I64), ("offset_dy_q", _I64), ("offset_rotation_q", _I64),
                ("invalid_frames", ctypes.c_uint32), ("has_position", ctypes.c_uint8),
                ("position_dx_q", _I64), ("position_dy_q", _I64), ("motion_dx_q", _I64),
                ("motion_dy_q", _I64), ("has_next_offsets", ctypes.c_uint8),
                ("next_dx_q", _I64), ("next_dy_q", _I64), ("restart", ctypes.c_uint8))


_P = ctypes.POINTER
_TRACKING_SIGNATURES = {
    "eyes_predictive_reset": (None, (_P(_Predictive),)),
    "eyes_predictive_measure": (ctypes.c_int, (_P(_Predictive), _P(FrameMeasurement),
                                               _P(TrackingGains))),
    "eyes_predictive_rebase": (None, (_P(_Predictive), _P(FrameMeasurement))),
    "eyes_predictive_observe": (None, (_P(_Predictive), _P(TargetFix), _P(FrameMeasurement),
                                       _P(TrackingGains))),
    "eyes_predictive_shift": (None, (_P(_Predictive), _P(ctypes.c_int), _P(ctypes.c_int))),
    "eyes_predictive_setpoints": (ctypes.c_int, (_P(_Predictive), _I64, _P(TrackingGains),
                                                 _P(_I64), _P(_I64), _P(ctypes.c_int),
                                                 _P(_I64))),
    "eyes_predictive_image_correction": (None, (_P(_Predictive), _P(FrameMeasurement), _I64,
                                                _P(TrackingGains), _P(_I64), _P(_I64))),
}


def _tracking_lib() -> ctypes.CDLL:
    lib = _lib()
    for name, (restype, argtypes) in _TRACKING_SIGNATURES.items():
        function = getattr(lib, name)
        function.restype, function.argtypes = restype, argtypes
    return lib


class PredictiveLaw:
    """The core's predictive tracking law (``tracking.h``) on a state of its own."""

    def __init__(self) -> None:
        self._lib = _tracking_lib()
        self._law = _Predictive()
        self._lib.eyes_predictive_reset(self._law)

    @property
    def pitch(self) -> AxisFilter:
        return self._law.pitch

    @property
    def yaw(self) -> AxisFilter:
        return self._law.yaw

    @property
    def roll(self) -> AxisFilter:
        return self._law.roll

    @property
    def offset_dx_q(self) -> int:
        return int(self._law.offset_dx_q)

    def measure(self, frame: FrameMeasurement, gains: TrackingGains) -> bool:
        """One frame; True when the reference should be renewed to this frame."""
        return bool(self._lib.eyes_predictive_measure(self._law, frame, gains))

    def rebase(self, frame: FrameMeasurement) -> None:
        self._lib.eyes_predictive_rebase(self._law, frame)

    def observe(self, fix: TargetFix, frame: FrameMeasurement, gains: TrackingGains) -> None:
        """One frame with TRACK_TARGET 1: the moving region's fix (or none) for ``frame``."""
        self._lib.eyes_predictive_observe(self._law, fix, frame, gains)

    def shift(self) -> tuple[int, int]:
        kx, ky = ctypes.c_int(), ctypes.c_int()
        self._lib.eyes_predictive_shift(self._law, kx, ky)
        return kx.value, ky.value

    def setpoints(self, t_us: int, gains: TrackingGains) -> tuple[int, int | None, int] | None:
        """(pitch, roll, yaw) set-points in cdeg for an RC frame at ``t_us`` (roll None
        before a rotation was measured); None before the first measurement."""
        pitch, roll, yaw, has_roll = _I64(), _I64(), _I64(), ctypes.c_int()
        if not self._lib.eyes_predictive_setpoints(self._law, t_us, gains, pitch, roll,
                                                   has_roll, yaw):
            return None
        return pitch.value, roll.value if has_roll.value else None, yaw.value

