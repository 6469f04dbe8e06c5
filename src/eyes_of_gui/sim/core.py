"""The clock-injected emulator core: the whole platform behind ``write`` and ``read``.

``Emulator(config)`` builds the scene, the two sensors, the gimbal with its IMU, the UART and
the device's firmware (the C core, ``device.binding.CFirmware``), all seeded from
``config.seed``; then ``step(dt_s)`` advances device time, event by event (the core's frame
ends, 20 ms RC frames, telemetry ticks; the gimbal's 500 Hz controller between them),
``write(data)`` hands host bytes to the firmware at the current device time and
``read()`` returns the bytes the host has received by then. Same seed, same calls: same bytes.

No threads and no wall clock here: the ``emulator://`` transport and the pty/TCP servers pace
it in real time, tests and experiments drive it directly (as fast as the CPU allows).
"""

from __future__ import annotations

import logging

import numpy as np

from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.device.binding import CFirmware
from eyes_of_gui.sim.gimbal import Gimbal, GimbalAxis
from eyes_of_gui.sim.imu import Mpu6050
from eyes_of_gui.sim.parameter_flash import ParameterFlash
from eyes_of_gui.sim.scene import build_scene
from eyes_of_gui.sim.timing import FsmState
from eyes_of_gui.sim.uart import Uart

logger = logging.getLogger(__name__)

NS_PER_S = 1_000_000_000


class Emulator:
    """One emulated Eyes OF platform with an injected clock (device time starts at 0)."""

    def __init__(self, config: EmulatorConfig | None = None) -> None:
        self.config = config or EmulatorConfig()
        seeds = np.random.SeedSequence(self.config.seed).spawn(5)
        imu_rng, tick_rng, left_rng, right_rng, wire_rng = (
            np.random.default_rng(s) for s in seeds)
        self.timing = self.config.sensor_timing()
        self.scene = build_scene(self.config.scene, self.config.seed)
        self.imu = Mpu6050(imu_rng, tick_rng)
        self.gimbal = Gimbal(self.imu)
        target = self.scene.target
        if target is not None and target.trajectory.initial_az_deg():
            # A walk that starts off to one side: the platform starts looking at the person.
            self.gimbal.place(GimbalAxis.YAW, target.trajectory.initial_az_deg())
        self.uart = Uart(self.config.baud, self.config.faults, wire_rng)
        self.firmware = CFirmware(
            timing=self.timing, scene=self.scene, gimbal=self.gimbal, imu=self.imu,
            uart=self.uart, sensor_rngs=(left_rng, right_rng), power_on_mode=self.config.mode,
            protocol_minor=self.config.protocol_minor, flash=ParameterFlash(self.config.flash),
        )
        self._t_ns = 0
        self.firmware.handle_events(0)

    # ------------------------------------------------------------------ clock

    @property
    def t_ns(self) -> int:
        """Device time in nanoseconds since power-on."""
        return self._t_ns

    @property
    def t_s(self) -> float:
        return self._t_ns / NS_PER_S

    def step(self, dt_s: float) -> None:
        """Advance device time by ``dt_s`` seconds (>= 0)."""
        if dt_s < 0:
            raise ValueError(f"time only moves forward, got dt_s={dt_s}")
        self.advance_to(self._t_ns + round(dt_s * NS_PER_S))

    def advance_to(self, t_ns: int) -> None:
        """Run every event up to device time ``t_ns``."""
        firmware = self.firmware
        gimbal = self.gimbal
        while True:
            t_event = firmware.next_event_ns
            if t_event > t_ns:
                break
            if gimbal.t_ns < t_event:
                # Run the gimbal in long stretches: its inputs only change on RC frames.
                gimbal.advance_to(max(t_event, min(t_ns, firmware.gimbal_horizon_ns)))
            self._t_ns = max(self._t_ns, t_event)
            firmware.handle_events(t_event)
        gimbal.advance_to(t_ns)
        self._t_ns = max(self._t_ns, t_ns)
        firmware.t_ns = self._t_ns

    def next_output_ns(self) -> int:
        """Device time when the host will next have a new byte to read."""
        queued = self.uart.next_byte_ns()
        if queued is not None:
            return max(queued, self._t_ns)
        return max(self.firmware.next_event_ns, self._t_ns)

    def run_until_output(self, limit_s: float = 10.0) -> None:
        """Advance until a whole new frame is readable, or ``limit_s`` of device time."""
        limit = self._t_ns + round(limit_s * NS_PER_S)
        while self.uart.available(self._t_ns) == 0 and self._t_ns < limit:
            done = self.uart.next_frame_done_ns()
            target = done if done is not None else self.firmware.next_event_ns
            self.advance_to(max(min(target, limit), self._t_ns + 1))

    # ------------------------------------------------------------------ bytes

    def write(self, data: bytes) -> int:
        """Host -> device bytes, received at the current device time."""
        self.firmware.receive(self._t_ns, bytes(data))
        return len(data)

    def read(self, max_bytes: int | None = None) -> bytes:
        """Device -> host bytes received by now (at most ``max_bytes``)."""
        return self.uart.read(self._t_ns, max_bytes)

    @property
    def in_waiting(self) -> int:
        return self.uart.available(self._t_ns)

    # ------------------------------------------------------------------ inspection

    @property
    def mode(self) -> m.DeviceMode:
        return self.firmware.mode

    @property
    def fsm_state(self) -> FsmState:
        return self.firmware.fsm_state

    @property
    def reference_set(self) -> bool:
        return self.firmware.reference_set

    @property
    def tracking(self) -> bool:
        return self.firmware.tracking

    @property
    def frame_id(self) -> int:
        """Id the next completed frame will carry."""
        return self.firmware.frame_id

    def angles_deg(self) -> dict[str, float]:
        """True camera-plate angles (not the IMU estimate)."""
        g = self.gimbal
        return {axis.name.lower(): g.angle_deg(axis) for axis in GimbalAxis}

    def estimated_deg(self) -> dict[str, float]:
        g = self.gimbal
        return {axis.name.lower(): g.estimated_deg(axis) for axis in GimbalAxis}

    def targets_deg(self) -> dict[str, float]:
        """Setpoints the gimbal is moving to."""
        g = self.gimbal
        return {axis.name.lower(): g.target_deg(axis) for axis in GimbalAxis}

    def pid(self, axis: int) -> tuple[int, int, int]:
        gains = self.gimbal.gains(axis)
        return gains.kp_centi, gains.ki, gains.kd_tenthousandths

    def param(self, param_id: int) -> int:
        return self.firmware.params[param_id]

    def target_direction_deg(self) -> tuple[float, float]:
        """Where the scene's target is now, seen from the platform (azimuth, elevation)."""
        az, el = self.scene.target_direction(np.array([self.t_s]))
        return float(az[0]), float(el[0])

    def fail_sensor(self, side: int) -> None:
        """The sensor on ``side`` (0 left, 1 right) stops answering (fault injection)."""
        self.firmware.fail_sensor(side)


def build_platform(config: EmulatorConfig) -> Emulator:
    """The platform ``config`` asks for: this emulator, or the NUCLEO twin for ``board=nucleo``
    (``sim.twin.platform.NucleoTwin``, the same clock-injected API)."""
    if config.board == "nucleo":
        from eyes_of_gui.sim.twin.platform import NucleoTwin  # noqa: PLC0415 - unicorn on demand

        return NucleoTwin(config)  # type: ignore[return-value]
    return Emulator(config)
