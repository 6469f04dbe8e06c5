"""The C firmware core as a shared library: compiled at install time, loaded once.

``pip install`` (and the editable install ``dev.py`` makes) compiles the core into this
package's folder as ``library_name()`` (the build backend in ``build_backend/``); ``load()``
loads it with ``ctypes`` and declares every entry point's argument and result types.
``EYES_OF_FIRMWARE_LIB`` names another build of it instead (``make -C firmware host`` makes
``firmware/build/host/libeyes_host.so``). A missing or unloadable library raises
``FirmwareUnavailableError``, a ``ValueError`` whose one line says what to do. The ``ctypes``
structures mirror ``firmware/core/include/eyes/eyes.h`` and ``port/host/host_port.h``.
Loading is thread-safe; the library's functions are called on the emulator core's thread.
"""

from __future__ import annotations

import ctypes
import os
import sys
import threading
from pathlib import Path


def library_name(platform: str = sys.platform) -> str:
    """The host library's file name on ``platform``, as the build backend names it."""
    return {"win32": "eyes_host.dll", "darwin": "libeyes_host.dylib"}.get(
        platform, "libeyes_host.so")


LIBRARY_PATH = Path(__file__).resolve().parent / library_name()
LIBRARY_ENV = "EYES_OF_FIRMWARE_LIB"
REINSTALL_HINT = ("install the project again, which compiles it (pip install ., or python3 "
                  "dev.py run in a source checkout)")

_lock = threading.Lock()
_loaded: dict[str, ctypes.CDLL] = {}
"""The library once loaded, under the key "host"."""


class FirmwareUnavailableError(ValueError):
    """The C core can't be built or loaded here; the message says what to do, in one line."""


class EyesConfig(ctypes.Structure):
    """``eyes_config``"""

    _fields_ = (
        ("width", ctypes.c_uint16), ("height", ctypes.c_uint16),
        ("t1_ns", ctypes.c_uint32), ("t2_ns", ctypes.c_uint32), ("t3_ns", ctypes.c_uint32),
        ("protocol_minor", ctypes.c_uint8), ("power_on_mode", ctypes.c_uint8),
        ("firmware_version", ctypes.c_char_p), ("device_name", ctypes.c_char_p),
    )


class EyesAttitude(ctypes.Structure):
    """``eyes_attitude``"""

    _fields_ = (
        ("yaw_deg", ctypes.c_double), ("pitch_deg", ctypes.c_double),
        ("roll_deg", ctypes.c_double),
        ("gyro_raw", ctypes.c_int16 * 3), ("accel_raw", ctypes.c_int16 * 3),
    )


U64 = ctypes.c_uint64
VOID_U64 = ctypes.CFUNCTYPE(None, U64)
VOID = ctypes.CFUNCTYPE(None)
ATTITUDE = ctypes.CFUNCTYPE(ctypes.c_int, U64, ctypes.c_uint)
SETPOINT = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_double)
TARGET = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_uint)
PID = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint)
CONFIG = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_int32)
WRITE = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_size_t)
BACKLOG = ctypes.CFUNCTYPE(ctypes.c_long)
FLASH = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t)


class HostCallbacks(ctypes.Structure):
    """``host_callbacks``: the port interface as Python callables."""

    _fields_ = (
        ("sensor_trigger", VOID_U64), ("sensor_reset", VOID), ("render", VOID_U64),
        ("end_frame", VOID), ("attitude", ATTITUDE), ("imu_calibrate", VOID),
        ("gimbal_setpoint", SETPOINT), ("gimbal_target", TARGET), ("gimbal_pid", PID),
        ("gimbal_config", CONFIG), ("uart_write", WRITE), ("uart_backlog", BACKLOG),
        ("flash_read", FLASH), ("flash_write", FLASH),
    )


P = ctypes.c_void_p
_SIGNATURES: dict[str, tuple[object, tuple[object, ...]]] = {
    "host_instance_size": (ctypes.c_size_t, ()),
    "host_build_info": (None, (ctypes.POINTER(ctypes.c_uint32),)),
    "host_init": (None, (P, ctypes.POINTER(HostCallbacks), ctypes.POINTER(EyesConfig))),
    "host_next_event_ns": (U64, (P,)),
    "host_gimbal_horizon_ns": (U64, (P,)),
    "host_handle_events": (None, (P, U64)),
    "host_poll": (None, (P, U64)),
    "host_receive": (None, (P, U64, ctypes.c_char_p, ctypes.c_size_t)),
    "host_set_sensor_dead": (None, (P, ctypes.c_uint, ctypes.c_int)),
    "host_check_sensors": (None, (P, U64)),
    "host_set_pixels": (None, (P, ctypes.c_uint, ctypes.c_uint32, P, ctypes.c_uint32)),
    "host_set_ready": (None, (P, ctypes.c_uint32)),
    "host_set_registers": (None, (P, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint)),
    "host_attitude_buffer": (ctypes.POINTER(EyesAttitude), (P,)),
    "host_inspect": (ctypes.c_int64, (P, ctypes.c_int)),
    "host_param": (ctypes.c_int32, (P, ctypes.c_uint)),
    "host_last_flow": (ctypes.c_size_t, (P, P)),
    "host_set_param": (ctypes.c_int, (P, ctypes.c_uint, ctypes.c_int32)),
    "host_flow_state": (ctypes.c_size_t, (P, ctypes.c_uint, P, P)),
    "host_crc32": (ctypes.c_uint32, (ctypes.c_int, ctypes.c_uint32, P, ctypes.c_size_t)),
    "host_cobs_encode": (ctypes.c_size_t, (P, ctypes.c_size_t, P)),
    "host_cobs_decode": (ctypes.c_long, (P, ctypes.c_size_t)),
    "host_frame": (ctypes.c_size_t, (ctypes.c_uint8, ctypes.c_uint16, ctypes.c_uint8, P,
                                     ctypes.c_size_t, P)),
    "host_flow_fixed": (None, (P, P, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                               ctypes.c_int32, P)),
    "host_flow_streaming": (None, (P, P, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                   ctypes.c_int32, P)),
    "host_flow_shifted": (None, (P, P, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint, ctypes.c_int,
                                 ctypes.c_int, ctypes.c_int32, P)),
    "host_flow_refined": (None, (P, P, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                 ctypes.c_int32, P)),
    "host_fuse": (None, (ctypes.c_int32, ctypes.c_int32, ctypes.c_int, ctypes.c_int32,
                         ctypes.c_int32, ctypes.c_int, P)),
    "host_quaternion": (None, (ctypes.c_double, ctypes.c_double, ctypes.c_double, P)),
    "host_sin": (ctypes.c_double, (ctypes.c_double,)),
    "host_cos": (ctypes.c_double, (ctypes.c_double,)),
    "host_round_half_away": (ctypes.c_int64, (ctypes.c_double,)),
    "host_bench_flow": (ctypes.c_int64, (P, P, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                         ctypes.c_int32, ctypes.c_uint32)),
    "host_bench_refined": (ctypes.c_int64, (P, P, ctypes.c_uint, ctypes.c_uint,
                                            ctypes.c_uint32)),
    "host_bench_crc": (ctypes.c_uint32, (ctypes.c_int, P, ctypes.c_size_t, ctypes.c_uint32)),
    "host_encode": (ctypes.c_size_t, (ctypes.c_uint8, P, P, P, P, ctypes.c_int, P)),
    "host_decode_command": (None, (ctypes.c_uint8, P, ctypes.c_size_t, P)),
    "host_decode_stream": (ctypes.c_size_t, (P, ctypes.c_size_t, P, ctypes.c_size_t, P)),
}

# host_inspect keys, in host_port.h's order
(INSPECT_MODE, INSPECT_FLAGS, INSPECT_ERROR_BITS, INSPECT_RUNNING, INSPECT_TRACKING,
 INSPECT_REFERENCE_SET, INSPECT_FRAME_ID, INSPECT_FRAMES_CAPTURED, INSPECT_FRAMES_DROPPED,
 INSPECT_COMMANDS_RECEIVED, INSPECT_FRAME_START_NS, INSPECT_FRAME_NS, INSPECT_PIXELS_READ,
 INSPECT_TX_SEQ, INSPECT_DUP_COUNT, INSPECT_DECODER_BYTES, INSPECT_DECODER_FRAMES,
 INSPECT_DECODER_CRC_ERRORS, INSPECT_DECODER_FRAMING_ERRORS, INSPECT_DECODER_OVERSIZE,
 INSPECT_DECODER_SYNC_BYTES, INSPECT_FLOW_ON, INSPECT_CALIBRATED, INSPECT_AT_LIMIT) = range(24)


def load() -> ctypes.CDLL:
    """The host library, loaded once per process: ``EYES_OF_FIRMWARE_LIB``'s, else the one
    installed in this package."""
    with _lock:
        if "host" in _loaded:
            return _loaded["host"]
        override = os.environ.get(LIBRARY_ENV)
        path = Path(override) if override else LIBRARY_PATH
        if not path.is_file():
            where = (f"{LIBRARY_ENV} names {path}, which is not a file" if override else
                     f"the C core's host library is not installed ({path} is missing): "
                     f"{REINSTALL_HINT}")
            raise FirmwareUnavailableError(where)
        try:
            library = ctypes.CDLL(str(path))
        except OSError as exc:
            raise FirmwareUnavailableError(f"cannot load the C core's host library {path}: "
                                           f"{exc}") from None
        for name, (restype, argtypes) in _SIGNATURES.items():
            function = getattr(library, name)
            function.restype = restype
            function.argtypes = argtypes
        _loaded["host"] = library
        return library


def build_info(library: ctypes.CDLL) -> tuple[int, int, int, int]:
    """(EYES_MAX_WIDTH, EYES_MAX_HEIGHT, sizeof(eyes_core), EYES_DUP_MEMORY) of the build."""
    out = (ctypes.c_uint32 * 4)()
    library.host_build_info(out)
    return out[0], out[1], out[2], out[3]
