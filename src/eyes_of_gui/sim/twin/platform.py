"""The twin as an emulated platform: the NUCLEO board running its image among the scene, the
sensors and the gimbal, behind the same clock-injected API as ``sim.core.Emulator``.

``NucleoTwin(config)`` builds the scene, the gimbal with its IMU (seeded from ``config.seed``
as the emulator does), the board with the image of ``image.nucleo_image()``, and plugs in the
sensors (``dead_sensor`` leaves one out: unplugged) and the STorM32. ``advance_to`` runs the
firmware in virtual time, ``write``/``read`` are the ST-Link's virtual COM port. The line runs
at the image's 921600 baud whatever the host opens it at (a USB CDC port has no rate).
No threads and no wall clock: ``pacing.WallClockDevice`` paces it for real-time hosts.
"""

from __future__ import annotations

import numpy as np

from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.gimbal import Gimbal, GimbalAxis
from eyes_of_gui.sim.imu import Mpu6050
from eyes_of_gui.sim.scene import build_scene
from eyes_of_gui.sim.twin.board import Nucleo
from eyes_of_gui.sim.twin.image import nucleo_image
from eyes_of_gui.sim.twin.scene_feed import HISTORY_KEEP_NS, SceneFeed

NS_PER_S = 1_000_000_000
OUTPUT_LOOKAHEAD_NS = 1_000_000
"""How far ``next_output_ns`` looks when no byte is on the wire yet (the twin cannot know)."""


class NucleoTwin:
    """One emulated NUCLEO-L476RG platform with an injected clock (time starts at power-on)."""

    def __init__(self, config: EmulatorConfig | None = None, image: bytes | None = None) -> None:
        self.config = config or EmulatorConfig()
        seeds = np.random.SeedSequence(self.config.seed).spawn(5)
        imu_rng, tick_rng, left_rng, right_rng, _ = (np.random.default_rng(s) for s in seeds)
        self.scene = build_scene(self.config.scene, self.config.seed)
        self.imu = Mpu6050(imu_rng, tick_rng)
        self.gimbal = Gimbal(self.imu)
        target = self.scene.target
        if target is not None and target.trajectory.initial_az_deg():
            self.gimbal.place(GimbalAxis.YAW, target.trajectory.initial_az_deg())
        self.feed = SceneFeed(self.scene, self.gimbal, (left_rng, right_rng))
        self.board = Nucleo(image if image is not None else nucleo_image())
        plugged = tuple(side for side in (0, 1) if side not in self.config.faults.dead_sides
                        or self.config.faults.dead_after_s > 0)
        self.board.attach_parts(self.feed, self.gimbal, self.imu.raw_sample, plugged)

    # ------------------------------------------------------------------ clock

    @property
    def t_ns(self) -> int:
        return self.board.t_ns

    @property
    def t_s(self) -> float:
        return self.t_ns / NS_PER_S

    def step(self, dt_s: float) -> None:
        if dt_s < 0:
            raise ValueError(f"time only moves forward, got dt_s={dt_s}")
        self.advance_to(self.t_ns + round(dt_s * NS_PER_S))

    def advance_to(self, t_ns: int) -> None:
        if t_ns > self.t_ns:
            self.board.run_until_ns(t_ns)
            self.gimbal.advance_to(max(self.gimbal.t_ns, self.t_ns))
            # the gimbal's history is kept for the cameras' recent past only (idle runs too)
            self.gimbal.forget_before(self.t_ns - HISTORY_KEEP_NS)

    def next_output_ns(self) -> int:
        received = self.board.host.received
        if received:
            return max(received[0][0], self.t_ns)
        return self.t_ns + OUTPUT_LOOKAHEAD_NS

    def run_until_output(self, limit_s: float = 10.0) -> None:
        """Advance until a byte is readable, or ``limit_s`` of device time."""
        limit = self.t_ns + round(limit_s * NS_PER_S)
        while self.in_waiting == 0 and self.t_ns < limit:
            self.advance_to(min(self.next_output_ns(), limit))

    # ------------------------------------------------------------------ bytes

    def write(self, data: bytes) -> int:
        self.board.write(bytes(data))
        return len(data)

    def read(self, max_bytes: int | None = None) -> bytes:
        return self.board.read(max_bytes)

    @property
    def in_waiting(self) -> int:
        now = self.t_ns
        return sum(1 for t, _ in self.board.host.received if t <= now)

    # ------------------------------------------------------------------ faults, inspection

    def fail_sensor(self, side: int) -> None:
        """Unplug a sensor (``dead_sensor`` with ``dead_after``): its SDIO floats to the pull-up."""
        for sensor in list(self.board.sensors):
            if sensor.side == side:
                sensor.unplug()
                self.board.sensors.remove(sensor)

    def sensor_violations(self) -> dict[str, int]:
        return self.board.sensor_violations()

    def angles_deg(self) -> dict[str, float]:
        g = self.gimbal
        return {axis.name.lower(): g.angle_deg(axis) for axis in GimbalAxis}
