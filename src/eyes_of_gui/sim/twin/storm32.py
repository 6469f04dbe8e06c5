"""The STorM32 BGC as the port uses it: RC inputs from TIM3's PWM, serial RC commands on USART1.

RC inputs (absolute mode): a pulse of 1500 us is 0 deg, 1000 and 2000 us the axis's min and
max, here the gimbal's limits; each 20 ms PWM period's pulse widths (TIM3 CH1 pitch, CH2 roll,
CH3 yaw, read only when the pin is routed to the timer) set the gimbal's targets, which
``sim/gimbal.py``'s physics then follows.

Serial, OlliW's STorM32 "RC commands" (STorM32-BGC wiki, Serial Communication): a command is
0xFA, length, command, data, CRC-16/X.25 (over length, command and data, low byte first); the
answer starts with 0xFB. Modelled: CMD_GETDATAFIELDS (6, a 16-bit field mask) answered with the
mask and, in bit order, the fields IMU1GYRO (0x0004), IMU1ACC (0x0008) and IMU1ANGLES (0x0020,
pitch, roll, yaw in 0.01 deg), int16 little-endian, from the gimbal's IMU estimate and the
MPU6050's raw sample; CMD_SETPARAMETER (4) answered CMD_ACK (150) with code 0. A frame with
a bad CRC is answered CMD_ACK with an error code (``ACK_CRC``); bytes between frames are
skipped. The answer goes out 100 us after the command's last byte, on the USART's RX line at
its rate. One thread.
"""

from __future__ import annotations

import math
import struct
from collections import Counter

from eyes_of_gui.sim.gimbal import Gimbal, GimbalAxis
from eyes_of_gui.sim.twin.machine import CLOCK_HZ, Machine
from eyes_of_gui.sim.twin.usart import Usart

START_COMMAND, START_ANSWER = 0xFA, 0xFB
CMD_SETPARAMETER, CMD_GETDATAFIELDS, CMD_ACK = 4, 6, 150
FIELD_IMU1GYRO, FIELD_IMU1ACC, FIELD_IMU1ANGLES = 0x0004, 0x0008, 0x0020
ACK_OK, ACK_CRC = 0, 4
ANSWER_DELAY_TICKS = 100 * CLOCK_HZ // 1_000_000
CHANNEL_AXIS = {1: GimbalAxis.PITCH, 2: GimbalAxis.ROLL, 3: GimbalAxis.YAW}
RC_CENTRE_US, RC_HALF_SPAN_US = 1500.0, 500.0


def crc_x25(data: bytes) -> int:
    """CRC-16/X.25 as the STorM32 computes it (the X.25 accumulate step, init 0xFFFF)."""
    crc = 0xFFFF
    for byte in data:
        tmp = (byte ^ crc) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def answer(command: int, data: bytes) -> bytes:
    body = bytes((len(data), command)) + data
    return bytes((START_ANSWER,)) + body + struct.pack("<H", crc_x25(body))


class Storm32:
    """The gimbal controller on the board's USART1 and TIM3 outputs."""

    def __init__(self, machine: Machine, usart: Usart, gimbal: Gimbal, imu_raw) -> None:
        self.machine = machine
        self.usart = usart
        self.gimbal = gimbal
        self.imu_raw = imu_raw
        self._frame = bytearray()
        self.commands: Counter[int] = Counter()
        self.crc_errors = 0
        self.parameters: dict[int, int] = {}
        self.rc_frames = 0
        self.pulses_us: dict[int, float] = {}

    # ---------------------------------------------------------------- RC inputs

    def on_pwm_period(self, widths_us: dict[int, float], routed: dict[int, bool]) -> None:
        self.rc_frames += 1
        self.gimbal.advance_to(max(self.machine.t_ns, self.gimbal.t_ns))
        for channel, axis in CHANNEL_AXIS.items():
            if channel not in widths_us or not routed.get(channel):
                continue
            width = widths_us[channel]
            self.pulses_us[channel] = width
            if not 900.0 <= width <= 2100.0:
                continue  # outside an RC pulse: the input ignores it
            fraction = max(-1.0, min(1.0, (width - RC_CENTRE_US) / RC_HALF_SPAN_US))
            self.gimbal.set_target_deg(axis, fraction * self.gimbal.limits_deg[axis])

    # ---------------------------------------------------------------- serial

    def byte_from_mcu(self, byte: int, tick: int) -> None:
        frame = self._frame
        if not frame:
            if byte == START_COMMAND:
                frame.append(byte)
            return
        frame.append(byte)
        if len(frame) >= 3 and len(frame) == 3 + frame[1] + 2:
            self._command(bytes(frame))
            frame.clear()

    def _command(self, frame: bytes) -> None:
        length, command = frame[1], frame[2]
        body = frame[1:3 + length]
        crc = struct.unpack_from("<H", frame, 3 + length)[0]
        if crc != crc_x25(body):
            self.crc_errors += 1
            self._send(answer(CMD_ACK, bytes((ACK_CRC,))))
            return
        self.commands[command] += 1
        data = frame[3:3 + length]
        if command == CMD_GETDATAFIELDS and length == 2:
            self._send(answer(CMD_GETDATAFIELDS, self._data_fields(struct.unpack("<H", data)[0])))
        elif command == CMD_SETPARAMETER and length == 4:
            number, value = struct.unpack("<HH", data)
            self.parameters[number] = value
            self._send(answer(CMD_ACK, bytes((ACK_OK,))))

    def _data_fields(self, mask: int) -> bytes:
        t_ns = self.machine.t_ns
        gimbal = self.gimbal
        gimbal.advance_to(max(t_ns, gimbal.t_ns))
        sample = gimbal.sample(gimbal.t_ns)
        raw = self.imu_raw(sample.rates_dps, sample.true_pitch_rad, sample.true_roll_rad)
        out = bytearray(struct.pack("<H", mask))
        if mask & FIELD_IMU1GYRO:
            out += struct.pack("<3h", *raw.gyro)
        if mask & FIELD_IMU1ACC:
            out += struct.pack("<3h", *raw.accel)
        if mask & FIELD_IMU1ANGLES:
            angles = (sample.pitch_deg, sample.roll_deg, sample.yaw_deg)
            out += struct.pack("<3h", *(_centidegrees(a) for a in angles))
        return bytes(out)

    def _send(self, data: bytes) -> None:
        machine = self.machine
        machine.schedule(machine.now + ANSWER_DELAY_TICKS, lambda: self.usart.receive(data))


def _centidegrees(angle_deg: float) -> int:
    wrapped = math.remainder(angle_deg, 360.0)
    return max(-32768, min(32767, round(wrapped * 100)))
