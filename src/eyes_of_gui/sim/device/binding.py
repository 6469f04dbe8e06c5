"""``CFirmware``: the emulated device's firmware, which is the C core, through the host port.

What ``sim.core.Emulator``, the pacing and the experiments use (``next_event_ns``,
``gimbal_horizon_ns``, ``handle_events``, ``receive``, ``fail_sensor``, the inspection
properties). Everything the firmware decides, the C core decides: modes, commands and their
answers, parameters and the flash record, the pipelined flow, the tracking law, the telemetry's
bytes. What stays in Python is the physical world the port functions reach: the sensors'
pixels (``Readout``: optics, exposure, noise), the gimbal and its IMU, the UART's wire and the
parameter flash's medium (``ParameterFlash``). Callbacks that raise are re-raised here after
the C call returns. Runs on the thread that drives the emulator core.
"""

from __future__ import annotations

import ctypes
import logging
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np
from cobs import cobs

from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.camera import LEFT_MOUNT, RIGHT_MOUNT, Camera, CameraRig
from eyes_of_gui.sim.device import library as lib_
from eyes_of_gui.sim.gimbal import Gimbal, GimbalAxis, PidGains
from eyes_of_gui.sim.imu import Mpu6050
from eyes_of_gui.sim.parameter_flash import ParameterFlash, StorageError
from eyes_of_gui.sim.readout import Readout
from eyes_of_gui.sim.scene import Scene
from eyes_of_gui.sim.sensor import Adns2610
from eyes_of_gui.sim.timing import FsmState, SensorTiming
from eyes_of_gui.sim.uart import Uart

logger = logging.getLogger(__name__)

FIRMWARE_VERSION = "eyes-of-firmware 1.1 (C core)"
DEVICE_NAME = "Eyes OF emulator"
POWER_ON_MODES = {"idle": 0, "streaming": 1, "flow": 2, "tracking": 3}
NS_PER_US = 1000
RC_PERIOD_NS = 20_000_000
"""The core drives the STorM32's RC inputs with 50 Hz PWM (EYES_RC_PERIOD_NS): set-points
change on these edges."""

class _Params(Mapping[int, int]):
    """The parameters in force, read from the core: ``firmware.params[ParamId.X]``."""

    def __init__(self, firmware: CFirmware) -> None:
        self._fw = firmware

    def __getitem__(self, param_id: int) -> int:
        if param_id not in m.PARAMS:
            raise KeyError(param_id)
        return int(self._fw.lib.host_param(self._fw.instance, param_id))

    def __iter__(self) -> Iterator[int]:
        return iter(m.PARAMS)

    def __len__(self) -> int:
        return len(m.PARAMS)


class CFirmware:
    """The device side of the protocol, run by the C core (see the module docstring)."""

    def __init__(self, *, timing: SensorTiming, scene: Scene, gimbal: Gimbal, imu: Mpu6050,
                 uart: Uart, sensor_rngs: tuple[np.random.Generator, np.random.Generator],
                 power_on_mode: str = "streaming", protocol_minor: int = m.PROTOCOL_MINOR,
                 flash: ParameterFlash | None = None) -> None:
        self.lib = lib_.load()
        max_width, max_height, _core_bytes, _dup = lib_.build_info(self.lib)
        if timing.width > max_width or timing.height > max_height:
            raise lib_.FirmwareUnavailableError(
                f"the firmware core is built for sensors up to {max_width}x{max_height}, not "
                f"{timing.width}x{timing.height} (make -C firmware with larger EYES_MAX_WIDTH "
                "and EYES_MAX_HEIGHT)")
        self.timing = timing
        self.gimbal = gimbal
        self.imu = imu
        self.uart = uart
        self.protocol_minor = protocol_minor
        self.flash = flash if flash is not None else ParameterFlash()
        width, height = timing.width, timing.height
        self.cameras = (Camera(width, height, LEFT_MOUNT), Camera(width, height, RIGHT_MOUNT))
        self.sensors = (Adns2610(width, height, sensor_rngs[0]),
                        Adns2610(width, height, sensor_rngs[1]))
        self._readout = Readout(timing, scene, gimbal, CameraRig(self.cameras), self.sensors)
        self.t_ns = 0
        self._now_ns = 0
        self._error: BaseException | None = None
        self._listeners: list[Callable[[m.Message], None]] = []
        self._delivered = [0, 0]
        self._frame: tuple[Any, ...] | None = None
        self.instance = ctypes.create_string_buffer(self.lib.host_instance_size())
        self._attitude_out = self.lib.host_attitude_buffer(self.instance).contents
        self._callbacks = self._make_callbacks()
        firmware_version, device_name = FIRMWARE_VERSION, DEVICE_NAME  # read at each boot
        self._config = lib_.EyesConfig(
            width, height, timing.t1_ns, timing.t2_ns, timing.t3_ns, protocol_minor,
            POWER_ON_MODES[power_on_mode], firmware_version.encode("utf-8"),
            device_name.encode("utf-8"))
        self._call(self.lib.host_init, ctypes.byref(self._callbacks), ctypes.byref(self._config))
        self.params: Mapping[int, int] = _Params(self)
        self._handle = self.lib.host_handle_events

    # ------------------------------------------------------------------ calling the core

    def _call(self, function: Callable[..., Any], *args: Any) -> Any:
        result = function(self.instance, *args)
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        return result

    def _guard(self, function: Callable[..., Any], default: Any = None) -> Callable[..., Any]:
        """``function`` as a callback that never lets an exception into C: the first one is
        kept and re-raised by ``_call``."""
        def callback(*args: Any) -> Any:
            try:
                return function(*args)
            except BaseException as exc:
                if self._error is None:
                    self._error = exc
                return default
        return callback

    def _make_callbacks(self) -> lib_.HostCallbacks:
        g = self._guard
        return lib_.HostCallbacks(
            lib_.VOID_U64(g(self._sensor_trigger)), lib_.VOID(g(lambda: None)),
            lib_.VOID_U64(g(self._render)), lib_.VOID(g(self._end_frame)),
            lib_.ATTITUDE(g(self._attitude, -1)), lib_.VOID(g(self.gimbal.calibrate_imu)),
            lib_.SETPOINT(g(self.gimbal.set_target_deg)),
            lib_.TARGET(g(self.gimbal.target_deg, 0.0)), lib_.PID(g(self._gimbal_pid)),
            lib_.CONFIG(g(self._gimbal_config)), lib_.WRITE(g(self._uart_write)),
            lib_.BACKLOG(g(lambda: self.uart.backlog_bytes(self._now_ns), 0)),
            lib_.FLASH(g(self._flash_read, -1)), lib_.FLASH(g(self._flash_write, -1)),
        )

    # ------------------------------------------------------------------ the port, in Python

    def _sensor_trigger(self, t_ns: int) -> None:
        self._readout.begin(t_ns)
        self._delivered = [0, 0]

    def _sink(self, side: int, values: np.ndarray) -> None:
        chunk = np.ascontiguousarray(values, dtype=np.uint8)
        self.lib.host_set_pixels(self.instance, side, self._delivered[side], chunk.ctypes.data,
                                 chunk.size)
        self._delivered[side] += chunk.size

    def _render(self, t_ns: int) -> None:
        self._readout.read_until(t_ns, self._sink)
        self.lib.host_set_ready(self.instance, min(self._delivered))

    def _end_frame(self) -> None:
        frames = self._readout.finish(self._sink)
        for side, frame in enumerate(frames):
            self.lib.host_set_registers(self.instance, side, frame.squal, frame.pixel_sum)
        self._frame = (self.frame_id, self._readout.frame_start_ns // NS_PER_US,
                       self._now_ns // NS_PER_US, *frames)

    def _attitude(self, t_ns: int, what: int) -> int:
        a = self._attitude_out
        if what & 2:
            sample = self.gimbal.sample(t_ns)
            raw = self.imu.raw_sample(sample.rates_dps, sample.true_pitch_rad,
                                      sample.true_roll_rad)
            a.yaw_deg, a.pitch_deg, a.roll_deg = sample.yaw_deg, sample.pitch_deg, sample.roll_deg
            a.gyro_raw[:] = raw.gyro
            a.accel_raw[:] = raw.accel
        else:
            estimated = self.gimbal.estimated_at_deg
            a.yaw_deg = estimated(GimbalAxis.YAW, t_ns)
            a.pitch_deg = estimated(GimbalAxis.PITCH, t_ns)
            a.roll_deg = estimated(GimbalAxis.ROLL, t_ns)
        return 0

    def _gimbal_pid(self, axis: int, kp: int, ki: int, kd: int) -> None:
        self.gimbal.set_gains(axis, PidGains(kp, ki, kd))

    def _gimbal_config(self, setting: int, axis: int, value: int) -> None:
        if setting == 0:
            self.gimbal.speed_limit_dps = float(value)
        elif setting == 1:
            self.gimbal.limits_deg[axis] = float(value)
        else:
            self.gimbal.motors_enabled[axis] = bool(value)

    def _uart_write(self, data: int, length: int) -> None:
        frame = ctypes.string_at(data, length)
        self.uart.send(self._now_ns, frame)
        if self._listeners:
            message = _decode_own(frame)
            for listener in self._listeners:
                listener(message)

    def _flash_read(self, buf: int, capacity: int) -> int:
        record = self.flash.stored
        if record is None:
            return 0
        if len(record) > capacity:
            return -1
        ctypes.memmove(buf, record, len(record))
        return len(record)

    def _flash_write(self, buf: int, length: int) -> int:
        try:
            self.flash.store(ctypes.string_at(buf, length))
        except StorageError as exc:
            logger.warning("STORE refused: %s", exc)
            return -1
        return 0

    # ------------------------------------------------------------------ the Firmware interface

    @property
    def next_event_ns(self) -> int:
        return int(self.lib.host_next_event_ns(self.instance))

    @property
    def gimbal_horizon_ns(self) -> int:
        return int(self.lib.host_gimbal_horizon_ns(self.instance))

    def handle_events(self, t_ns: int) -> None:
        self.t_ns = self._now_ns = t_ns
        self._handle(self.instance, t_ns)
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    def poll(self, t_ns: int) -> None:
        """One turn of the board's main loop at ``t_ns``: what is due, and the pixels latched
        by then read into the flow sums (the emulator's events need only ``handle_events``)."""
        self.t_ns = self._now_ns = t_ns
        self._call(self.lib.host_poll, t_ns)

    def receive(self, t_ns: int, data: bytes) -> None:
        self.t_ns = self._now_ns = t_ns
        self._call(self.lib.host_receive, t_ns, data, len(data))

    def fail_sensor(self, side: int) -> None:
        """Fault injection: sensor ``side`` (0 left, 1 right) stops answering; the core finds
        out through the port and says so in a STATUS at once."""
        self.sensors[side].failed = True
        self.lib.host_set_sensor_dead(self.instance, side, 1)
        self._now_ns = self.t_ns
        self._call(self.lib.host_check_sensors, self.t_ns)

    def set_param(self, param_id: int, value: int) -> None:
        """Set a parameter as SET_PARAM does, without a message (an operator's change on the
        device itself); ``ValueError`` for an unknown id or a value out of its range."""
        if self.lib.host_set_param(self.instance, param_id, value) != 0:
            raise ValueError(f"no parameter {param_id} or {value} out of its range")

    def flow_state(self, side: int) -> tuple[np.ndarray | None, int, int]:
        """Sensor ``side``'s flow accumulator: its reference frame (None without one), the
        pixels of the current frame pushed into it and the partial sums done (Fig. 6)."""
        count = self.timing.width * self.timing.height
        reference = np.zeros(count, dtype=np.uint8)
        counters = (ctypes.c_uint32 * 2)()
        size = self.lib.host_flow_state(self.instance, side, reference.ctypes.data, counters)
        frame = reference.reshape(self.timing.height, self.timing.width) if size else None
        return frame, int(counters[0]), int(counters[1])

    def add_listener(self, listener: Callable[[m.Message], None]) -> None:
        """Also hand every message sent to ``listener``."""
        self._listeners.append(listener)

    def _inspect(self, what: int) -> int:
        return int(self.lib.host_inspect(self.instance, what))

    @property
    def mode(self) -> m.DeviceMode:
        return m.DeviceMode(self._inspect(lib_.INSPECT_MODE))

    @property
    def status_flags(self) -> int:
        return self._inspect(lib_.INSPECT_FLAGS)

    @property
    def error_bits(self) -> int:
        return self._inspect(lib_.INSPECT_ERROR_BITS)

    @property
    def running(self) -> bool:
        return bool(self._inspect(lib_.INSPECT_RUNNING))

    @property
    def flow_on(self) -> bool:
        return bool(self._inspect(lib_.INSPECT_FLOW_ON))

    @property
    def tracking(self) -> bool:
        return bool(self._inspect(lib_.INSPECT_TRACKING))

    @property
    def reference_set(self) -> bool:
        return bool(self._inspect(lib_.INSPECT_REFERENCE_SET))

    @property
    def calibrated(self) -> bool:
        return bool(self._inspect(lib_.INSPECT_CALIBRATED))

    @property
    def frame_id(self) -> int:
        return self._inspect(lib_.INSPECT_FRAME_ID)

    @property
    def frames_captured(self) -> int:
        return self._inspect(lib_.INSPECT_FRAMES_CAPTURED)

    @property
    def frames_dropped(self) -> int:
        return self._inspect(lib_.INSPECT_FRAMES_DROPPED)

    @property
    def commands_received(self) -> int:
        return self._inspect(lib_.INSPECT_COMMANDS_RECEIVED)

    @property
    def frame_start_ns(self) -> int:
        return self._inspect(lib_.INSPECT_FRAME_START_NS)

    @property
    def fsm_state(self) -> FsmState:
        """The acquisition state machine's state now."""
        if not self.running:
            return FsmState.SENSOR_RESET
        return self.timing.state_at(self.t_ns - self.frame_start_ns)

    @property
    def pixels_read(self) -> int:
        """Pixels of the current frame latched so far."""
        if not self.running:
            return 0
        return self.timing.pixels_read_by(self.t_ns - self.frame_start_ns)

    @property
    def pixel_deg(self) -> float:
        """Angle per pixel of the control law: FOV / width."""
        return self.cameras[0].pixel_deg

    @property
    def last_flow(self) -> m.FlowReport | None:
        out = ctypes.create_string_buffer(64)
        length = self.lib.host_last_flow(self.instance, out)
        return m.FlowReport.decode_payload(out.raw[:length]) if length else None

    @property
    def last_frame(self) -> m.StereoFrame | None:
        if self._frame is None:
            return None
        return m.StereoFrame(*self._frame)


def _decode_own(frame: bytes) -> m.Message:
    """The message in one of the core's own wire frames."""
    body = cobs.decode(frame.strip(b"\x00"))
    kind = m.MESSAGE_TYPES[body[1]]
    return kind.decode_payload(body[4:-4])
