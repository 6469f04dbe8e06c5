"""The firmware's transmit side: sequence numbers, the transmit buffer, the ATTITUDE report.

``Transmitter.send`` frames a message with the next sequence number and queues it on the UART
at the firmware's time; a droppable message (STEREO_FRAME) that does not fit behind what is
already queued in the 4 KiB buffer is refused instead, and the caller counts it. Every message
sent is also handed to the listeners (the experiments record through them).
``attitude_report`` is the 100 Hz IMU report. Runs on the emulator core's thread.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.firmware.units import NS_PER_US, round_half_away
from eyes_of_gui.sim.gimbal import Gimbal
from eyes_of_gui.sim.imu import Mpu6050, euler_to_quaternion
from eyes_of_gui.sim.uart import Uart

TX_BUFFER_BYTES = 4096
"""Transmit buffer: a STEREO_FRAME that does not fit behind what is queued is dropped."""


class Transmitter:
    """Frames messages with consecutive sequence numbers onto the UART."""

    def __init__(self, uart: Uart) -> None:
        self._uart = uart
        self._seq = 0
        self._listeners: list[Callable[[m.Message], None]] = []

    def add_listener(self, listener: Callable[[m.Message], None]) -> None:
        self._listeners.append(listener)

    def send(self, t_ns: int, message: m.Message, *, droppable: bool = False) -> bool:
        """Queue ``message`` at ``t_ns``; False when it was droppable and did not fit."""
        frame = framing.encode(message, self._seq)
        if droppable and self._uart.backlog_bytes(t_ns) + len(frame) > TX_BUFFER_BYTES:
            return False
        self._seq = (self._seq + 1) & 0xFFFF
        self._uart.send(t_ns, frame)
        for listener in self._listeners:
            listener(message)
        return True


def attitude_report(t_ns: int, gimbal: Gimbal, imu: Mpu6050) -> m.Attitude:
    """The IMU's attitude estimate and raw samples at ``t_ns`` (angles in centidegrees)."""
    sample = gimbal.sample(t_ns)
    yaw, pitch, roll = sample.yaw_deg, sample.pitch_deg, sample.roll_deg
    w, x, y, z = euler_to_quaternion(math.radians(yaw), math.radians(pitch), math.radians(roll))
    raw = imu.raw_sample(sample.rates_dps, sample.true_pitch_rad, sample.true_roll_rad)
    return m.Attitude(
        t_us=t_ns // NS_PER_US,
        quat_w=w, quat_x=x, quat_y=y, quat_z=z,
        pitch_cdeg=round_half_away(pitch * 100),
        roll_cdeg=round_half_away(roll * 100),
        yaw_cdeg=round_half_away(yaw * 100),
        gyro_raw=raw.gyro,
        accel_raw=raw.accel,
    )
