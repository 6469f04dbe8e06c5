"""The three-axis gimbal: brushless motors, compliant camera mounts, STorM32-style PID loops.

Each axis is a motor rotor driving the camera load through a slightly compliant mount (two
masses and a spring: the mount resonance is what a too-large D gain excites, the "high frequency
vibration" of the paper's Listing I). The motor torque follows OlliW's simplest reasonable
gimbal model, ``I e'' = -b e' + tau_M + tau_d``, with ``tau_M = tau_max * sin(u)``: the
controller output ``u`` is the commutation lead angle, so the drive saturates smoothly at 90
electrical degrees. The controller runs at 500 Hz on the IMU's estimate of the camera plate's
angle and (low-pass filtered) rate, its output acting one tick late, with the STorM32's integer
gain steps. Setpoints move at most at the RC speed limit and are clamped to the angle limits.

Integration is exact (zero-order hold) per tick in plain Python floats, three axes per loop,
because this loop is the emulator's inner loop. Runs on the emulator core's thread.
"""

from __future__ import annotations

import bisect
import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from eyes_of_gui.protocol.messages import PID_LIMITS
from eyes_of_gui.sim.imu import DLPF_TIME_CONSTANT_S, LEVEL_CORRECTION_S, Mpu6050
from eyes_of_gui.sim.linear import zoh

TICK_NS = 2_000_000
"""Controller period (500 Hz): fast enough for the 30-45 Hz mount resonances (exact ZOH)."""
TICK_S = TICK_NS * 1e-9
NOISE_BLOCK_TICKS = 4096

LEAD_PER_P = 0.6317
"""Commutation lead (rad) per rad of angle error for P = 1.00."""
LEAD_PER_I = 0.01895
"""Commutation lead (rad) per rad*s of integrated error for I = 1."""
LEAD_PER_D = 2.978
"""Commutation lead (rad) per rad/s of rate for D = 1.0000."""
MAX_LEAD_RAD = math.pi / 2
"""Beyond 90 electrical degrees the motor torque would fall: the drive is clamped there."""
HISTORY_KEEP_NS = 2_000_000_000
_LEVEL_DECAY = 1.0 - TICK_S / LEVEL_CORRECTION_S
"""Per-tick decay of the pitch/roll estimate error (the accelerometer pulls it to gravity)."""


class GimbalAxis(enum.IntEnum):
    """Axis numbering of the protocol (SET_PID axis field)."""

    PITCH = 0
    ROLL = 1
    YAW = 2


@dataclass(frozen=True)
class AxisPhysics:
    """Mechanics of one axis: the rotor, the load it carries and the mount between them."""

    name: str
    load_inertia_kgm2: float
    rotor_inertia_kgm2: float
    mount_resonance_hz: float
    mount_damping_ratio: float
    friction_nm_s: float
    max_torque_nm: float
    imbalance_nm: float
    """Gravity torque of an off-centre load, times sin(angle) (the pitch axis is never perfect)."""


PITCH_PHYSICS = AxisPhysics("pitch", 1.5e-4, 2.0e-5, 40.0, 0.05, 2.0e-4, 0.04, 1.0e-3)
ROLL_PHYSICS = AxisPhysics("roll", 1.4e-4, 2.0e-5, 45.0, 0.05, 2.0e-4, 0.04, 0.0)
YAW_PHYSICS = AxisPhysics("yaw", 3.0e-4, 2.0e-5, 30.0, 0.05, 3.0e-4, 0.04, 0.0)
AXIS_PHYSICS = (PITCH_PHYSICS, ROLL_PHYSICS, YAW_PHYSICS)


@dataclass(frozen=True)
class PidGains:
    """STorM32 PID steps, within the protocol's ``PID_LIMITS`` (a ValueError outside them)."""

    kp_centi: int
    ki: int
    kd_tenthousandths: int

    def __post_init__(self) -> None:
        kp_max, ki_max, kd_max = PID_LIMITS
        if not 0 <= self.kp_centi <= kp_max:
            raise ValueError(f"P must be 0..{kp_max} (0.00..{kp_max / 100:.2f}), got "
                             f"{self.kp_centi}")
        if not 0 <= self.ki <= ki_max:
            raise ValueError(f"I must be 0..{ki_max}, got {self.ki}")
        if not 0 <= self.kd_tenthousandths <= kd_max:
            raise ValueError(
                f"D must be 0..{kd_max} (0.0000..{kd_max / 10000:.4f}), got "
                f"{self.kd_tenthousandths}"
            )

    @property
    def kp(self) -> float:
        return self.kp_centi / 100.0

    @property
    def kd(self) -> float:
        return self.kd_tenthousandths / 10000.0


DEFAULT_GAINS = (PidGains(200, 20, 500), PidGains(200, 20, 500), PidGains(200, 20, 575))
"""The emulated platform after Listing I's tuning: about critically damped on every axis."""


class AttitudeSample(NamedTuple):
    """What the IMU reports at one instant: estimated Euler angles and the true Euler rates."""

    yaw_deg: float
    pitch_deg: float
    roll_deg: float
    rates_dps: tuple[float, float, float]
    """(yaw, pitch, roll) rates."""
    true_pitch_rad: float
    true_roll_rad: float


class _Axis:
    """Discretised mechanics and controller state of one axis (rad, rad/s)."""

    __slots__ = (
        "ad", "bd", "est_error", "filtered_rate", "gains", "integral_lead", "lead", "physics",
        "setpoint", "state", "target",
    )

    def __init__(self, physics: AxisPhysics, gains: PidGains) -> None:
        self.physics = physics
        ir, il = physics.rotor_inertia_kgm2, physics.load_inertia_kgm2
        omega = 2 * math.pi * physics.mount_resonance_hz
        stiffness = omega * omega / (1 / ir + 1 / il)
        damping = 2 * physics.mount_damping_ratio * omega / (1 / ir + 1 / il)
        b = physics.friction_nm_s
        # States: rotor angle, rotor rate, load angle, load rate. Inputs: motor torque on the
        # rotor, disturbance torque on the load.
        a = np.array([
            [0.0, 1.0, 0.0, 0.0],
            [-stiffness / ir, -(b + damping) / ir, stiffness / ir, damping / ir],
            [0.0, 0.0, 0.0, 1.0],
            [stiffness / il, damping / il, -stiffness / il, -damping / il],
        ])
        inputs = np.array([[0.0, 0.0], [1.0 / ir, 0.0], [0.0, 0.0], [0.0, 1.0 / il]])
        ad, bd = zoh(a, inputs, TICK_S)
        self.ad = tuple(float(v) for v in ad.ravel())
        self.bd = tuple(float(v) for v in bd.ravel())
        self.state = [0.0, 0.0, 0.0, 0.0]
        self.gains = gains
        self.integral_lead = 0.0
        self.filtered_rate = 0.0
        self.est_error = 0.0
        self.lead = 0.0
        self.setpoint = 0.0
        self.target = 0.0
        self.set_gains(gains)

    def set_gains(self, gains: PidGains) -> None:
        """New gains act from the next tick; the integral term keeps its value (no bump)."""
        self.gains = gains
        if gains.ki == 0:
            self.integral_lead = 0.0


class Gimbal:
    """Three axes (pitch, roll, yaw) under one controller clock; angles in degrees at the API."""

    def __init__(self, imu: Mpu6050, physics: tuple[AxisPhysics, ...] = AXIS_PHYSICS,
                 gains: tuple[PidGains, ...] = DEFAULT_GAINS) -> None:
        self.imu = imu
        self._axes = [_Axis(p, g) for p, g in zip(physics, gains, strict=True)]
        self.t_ns = 0
        self.speed_limit_dps = 40.0
        self.limits_deg = [120.0, 45.0, 180.0]
        self.motors_enabled = [True, True, True]
        self.axes_at_limit = [False, False, False]
        """Per axis: its last target was clamped to the angle limit (until its next one)."""
        self._noise_angle: list[list[float]] = []
        self._noise_gyro: list[list[float]] = []
        self._noise_index = NOISE_BLOCK_TICKS
        self._history_t: list[int] = [0]
        self._history: list[list[float]] = [[0.0], [0.0], [0.0]]
        self._epoch_ns = 0
        self._epoch_est = [0.0, 0.0, 0.0]
        self._bias_rad = self._axis_bias()

    def _axis_bias(self) -> list[float]:
        """Residual gyro bias per axis (rad/s): body y -> pitch, x -> roll, z -> yaw near level."""
        bias = [math.radians(b) for b in self.imu.residual_bias_dps]
        return [bias[1], bias[0], bias[2]]

    def calibrate_imu(self) -> None:
        """Gyro offset calibration (CALIBRATE): the estimates drift far less from now on."""
        for index, ax in enumerate(self._axes):
            self._epoch_est[index] = ax.est_error
        self._epoch_ns = self.t_ns
        self.imu.calibrate()
        self._bias_rad = self._axis_bias()

    def _est_error_at(self, axis: int, t_ns: int) -> float:
        """The estimate's error of one axis at ``t_ns``."""
        return self._est_errors_at(t_ns)[axis]

    def _est_errors_at(self, t_ns: int) -> tuple[float, float, float]:
        """The estimate's error of each axis (pitch, roll, yaw) at ``t_ns``: the closed form of
        the per-tick recursion."""
        ticks = max(0.0, (t_ns - self._epoch_ns) / TICK_NS)
        (pitch_bias, roll_bias, yaw_bias), (pitch, roll, yaw) = self._bias_rad, self._epoch_est
        decay = _LEVEL_DECAY ** ticks
        pitch_settled = pitch_bias * LEVEL_CORRECTION_S
        roll_settled = roll_bias * LEVEL_CORRECTION_S
        return (pitch_settled + (pitch - pitch_settled) * decay,
                roll_settled + (roll - roll_settled) * decay,
                yaw + yaw_bias * TICK_S * ticks)

    # ------------------------------------------------------------------ commands

    def gains(self, axis: int) -> PidGains:
        return self._axes[axis].gains

    def set_gains(self, axis: int, gains: PidGains) -> None:
        self._axes[axis].set_gains(gains)

    def set_target_deg(self, axis: int, angle_deg: float) -> float:
        """Where the axis should go, reached at the RC speed limit; returns the clamped angle."""
        limit = self.limits_deg[axis]
        clamped = max(-limit, min(limit, angle_deg))
        self.axes_at_limit[axis] = clamped != angle_deg
        self._axes[axis].target = math.radians(clamped)
        return clamped

    @property
    def at_limit(self) -> bool:
        """Some axis is held at its angle limit (GIMBAL_LIMIT)."""
        return any(self.axes_at_limit)

    def set_setpoint_deg(self, axis: int, angle_deg: float) -> None:
        """Jump the controller's setpoint (a unit step, bypassing the RC speed limit)."""
        limit = self.limits_deg[axis]
        value = math.radians(max(-limit, min(limit, angle_deg)))
        self._axes[axis].target = value
        self._axes[axis].setpoint = value

    def place(self, axis: int, angle_deg: float) -> None:
        """Start an axis at rest at ``angle_deg`` (before anything ran: the power-on pose)."""
        value = math.radians(angle_deg)
        ax = self._axes[axis]
        ax.state = [value, 0.0, value, 0.0]
        ax.setpoint = ax.target = value
        self._history[axis] = [value] * len(self._history_t)

    def target_deg(self, axis: int) -> float:
        return math.degrees(self._axes[axis].target)

    def setpoint_deg(self, axis: int) -> float:
        return math.degrees(self._axes[axis].setpoint)

    def angle_deg(self, axis: int) -> float:
        """True angle of the camera load."""
        return math.degrees(self._axes[axis].state[2])

    def rate_dps(self, axis: int) -> float:
        return math.degrees(self._axes[axis].state[3])

    def estimated_deg(self, axis: int) -> float:
        """The IMU's estimate of the load angle (what the controller and telemetry see)."""
        ax = self._axes[axis]
        return math.degrees(ax.state[2] + ax.est_error)

    def lead_rad(self, axis: int) -> float:
        """Last commutation lead commanded on this axis."""
        return self._axes[axis].lead

    def disturb(self, axis: int, angle_deg: float = 0.0, rate_dps: float = 0.0) -> None:
        """Displace an axis by hand (a knock on the platform)."""
        state = self._axes[axis].state
        state[0] += math.radians(angle_deg)
        state[2] += math.radians(angle_deg)
        state[1] += math.radians(rate_dps)
        state[3] += math.radians(rate_dps)

    # ------------------------------------------------------------------ history

    def orientation_at(self, t_ns: np.ndarray) -> np.ndarray:
        """True (yaw, pitch, roll) in rad at the given past times, shape (3, len(t_ns))."""
        times = np.asarray(self._history_t, dtype=np.float64)
        out = np.empty((3, len(t_ns)))
        query = np.asarray(t_ns, dtype=np.float64)
        for row, axis in enumerate((GimbalAxis.YAW, GimbalAxis.PITCH, GimbalAxis.ROLL)):
            out[row] = np.interp(query, times, self._history[axis])
        return out

    def estimated_at_deg(self, axis: int, t_ns: int) -> float:
        """The IMU's estimate of an axis at a recorded time."""
        angle = _interp(t_ns, self._history_t, self._history[axis])
        return math.degrees(angle + self._est_error_at(axis, t_ns))

    def sample(self, t_ns: int) -> AttitudeSample:
        """Estimated angles and true rates at a recorded time (``t_ns`` <= the gimbal's time)."""
        times = self._history_t
        pitch_s, roll_s, yaw_s = self._history
        if len(times) < 2:
            yaw, pitch, roll = yaw_s[-1], pitch_s[-1], roll_s[-1]
            axes = self._axes
            to_dps = 180.0 / math.pi
            rates = (axes[2].state[3] * to_dps, axes[0].state[3] * to_dps,
                     axes[1].state[3] * to_dps)
        else:
            # Samples are one tick apart, so the interval ending at or after t_ns is found by
            # arithmetic. It never reaches past t_ns by a whole tick: the result must not depend
            # on how far ahead the gimbal has already run (rates are backward differences).
            i = max(0, min(-((times[0] - t_ns) // TICK_NS) - 1, len(times) - 2))
            frac = (t_ns - times[i]) / TICK_NS
            d_yaw = yaw_s[i + 1] - yaw_s[i]
            d_pitch = pitch_s[i + 1] - pitch_s[i]
            d_roll = roll_s[i + 1] - roll_s[i]
            yaw = yaw_s[i] + d_yaw * frac
            pitch = pitch_s[i] + d_pitch * frac
            roll = roll_s[i] + d_roll * frac
            to_dps = 180.0 / math.pi / TICK_S
            rates = (d_yaw * to_dps, d_pitch * to_dps, d_roll * to_dps)
        est_pitch, est_roll, est_yaw = self._est_errors_at(t_ns)
        degrees = math.degrees
        return AttitudeSample(degrees(yaw + est_yaw), degrees(pitch + est_pitch),
                              degrees(roll + est_roll), rates, pitch, roll)

    def forget_before(self, t_ns: int) -> None:
        """Drop recorded orientations older than ``t_ns`` (keeping one sample before it)."""
        times = self._history_t
        keep = min(max(bisect.bisect_right(times, t_ns) - 1, 0), len(times) - 1)
        if keep:
            del times[:keep]
            for series in self._history:
                del series[:keep]

    # ------------------------------------------------------------------ dynamics

    def advance_to(self, t_ns: int) -> None:
        """Run the controller ticks up to ``t_ns`` (a tick at time t uses the state at t)."""
        ticks = (t_ns - self.t_ns) // TICK_NS
        if ticks <= 0:
            return
        axes = self._axes
        bias = self._bias_rad
        step_rad = math.radians(self.speed_limit_dps) * TICK_S if self.speed_limit_dps > 0 else 0.0
        filter_gain = 1.0 - math.exp(-TICK_S / DLPF_TIME_CONSTANT_S)
        level_gain = TICK_S / LEVEL_CORRECTION_S
        hist_t = self._history_t
        t = self.t_ns
        done = 0
        while done < ticks:
            if self._noise_index >= NOISE_BLOCK_TICKS:
                self._noise_angle, self._noise_gyro = self.imu.tick_noise(NOISE_BLOCK_TICKS)
                self._noise_index = 0
            start = self._noise_index
            count = min(ticks - done, NOISE_BLOCK_TICKS - start)
            for index in range(len(axes)):
                self._run_axis(index, start, count, step_rad=step_rad, filter_gain=filter_gain,
                               level=0.0 if index == GimbalAxis.YAW else level_gain,
                               bias=bias[index])
            self._noise_index = start + count
            done += count
        hist_t.extend(range(t + TICK_NS, t + (ticks + 1) * TICK_NS, TICK_NS))
        self.t_ns = t + ticks * TICK_NS
        if len(hist_t) > 2 * HISTORY_KEEP_NS // TICK_NS:
            self.forget_before(self.t_ns - HISTORY_KEEP_NS)

    def _run_axis(self, index: int, start: int, count: int, *, step_rad: float,
                  filter_gain: float, level: float, bias: float) -> None:
        """``count`` controller ticks of one axis, noise samples ``start`` onward.

        Axes do not interact, so each runs its ticks with everything in local variables.
        """
        ax = self._axes[index]
        g = ax.gains
        kp = g.kp * LEAD_PER_P
        ki_dt = g.ki * LEAD_PER_I * TICK_S
        kd = g.kd * LEAD_PER_D
        tmax = ax.physics.max_torque_nm if self.motors_enabled[index] else 0.0
        imbalance = ax.physics.imbalance_nm
        a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15 = ax.ad
        b0, b1, b2, b3, b4, b5, b6, b7 = ax.bd
        tr, wr, tl, wl = ax.state
        sp, target, est = ax.setpoint, ax.target, ax.est_error
        rate, integral, lead = ax.filtered_rate, ax.integral_lead, ax.lead
        noise_angle = self._noise_angle[index]
        noise_gyro = self._noise_gyro[index]
        bias_step = bias * TICK_S
        angles = self._history[index]
        append = angles.append
        sin = math.sin
        for k in range(start, start + count):
            # RC input: the setpoint slews toward the target at the speed limit.
            if sp != target:
                if step_rad <= 0.0 or abs(target - sp) <= step_rad:
                    sp = target
                elif target > sp:
                    sp += step_rad
                else:
                    sp -= step_rad
            est += bias_step - level * est
            rate += filter_gain * (wl + bias + noise_gyro[k] - rate)
            error = sp - (tl + est + noise_angle[k])
            # The integral is kept as its share of the lead, clamped to the drive's range.
            integral += ki_dt * error
            if integral > MAX_LEAD_RAD:
                integral = MAX_LEAD_RAD
            elif integral < -MAX_LEAD_RAD:
                integral = -MAX_LEAD_RAD
            # This tick's torque comes from the lead computed on the previous tick.
            torque = tmax * sin(lead)
            lead = kp * error + integral - kd * rate
            if lead > MAX_LEAD_RAD:
                lead = MAX_LEAD_RAD
            elif lead < -MAX_LEAD_RAD:
                lead = -MAX_LEAD_RAD
            disturbance = -imbalance * sin(tl) if imbalance else 0.0
            tr, wr, tl, wl = (
                a0 * tr + a1 * wr + a2 * tl + a3 * wl + b0 * torque + b1 * disturbance,
                a4 * tr + a5 * wr + a6 * tl + a7 * wl + b2 * torque + b3 * disturbance,
                a8 * tr + a9 * wr + a10 * tl + a11 * wl + b4 * torque + b5 * disturbance,
                a12 * tr + a13 * wr + a14 * tl + a15 * wl + b6 * torque + b7 * disturbance,
            )
            append(tl)
        ax.state = [tr, wr, tl, wl]
        ax.setpoint, ax.est_error = sp, est
        if not tmax:
            integral = lead = 0.0  # a motor switched off winds nothing up
        ax.filtered_rate, ax.integral_lead, ax.lead = rate, integral, lead


def _interp(t_ns: int, times: list[int], values: list[float]) -> float:
    """``np.interp(t_ns, times, values)`` with the same arithmetic, without making arrays of
    the whole history for one point."""
    j = bisect.bisect_right(times, t_ns) - 1
    if j < 0:
        return values[0]
    if j >= len(times) - 1 or times[j] == t_ns:
        return values[j]
    x0 = float(times[j])
    slope = (values[j + 1] - values[j]) / (float(times[j + 1]) - x0)
    return slope * (float(t_ns) - x0) + values[j]
