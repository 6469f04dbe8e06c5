"""The gimbal model: paper Fig. 14 step responses, the tuning story of Listing I, limits."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from eyes_of_gui.sim.gimbal import DEFAULT_GAINS, Gimbal, GimbalAxis, PidGains
from eyes_of_gui.sim.imu import Mpu6050
from eyes_of_gui.sim.linear import expm, zoh
from eyes_of_gui.step_fit import fit_first_order

STEP_DEG = 5.0
DT_MS = 2


def _gimbal(seed: int = 0) -> Gimbal:
    return Gimbal(Mpu6050(np.random.default_rng(seed)))


@functools.cache
def _step(axis: GimbalAxis, kp_centi: int, ki: int, kd: int, seconds: float = 2.0) -> np.ndarray:
    """True load angle every 2 ms after a 5 deg setpoint step (noise included)."""
    gimbal = _gimbal()
    gimbal.set_gains(axis, PidGains(kp_centi, ki, kd))
    gimbal.advance_to(300_000_000)
    gimbal.set_setpoint_deg(axis, STEP_DEG)
    start = gimbal.t_ns
    out = []
    for i in range(int(seconds * 1000 / DT_MS)):
        gimbal.advance_to(start + (i + 1) * DT_MS * 1_000_000)
        out.append(gimbal.angle_deg(axis))
    return np.array(out)


def _default(axis: GimbalAxis, **change: int) -> np.ndarray:
    g = DEFAULT_GAINS[axis]
    values = {"kp_centi": g.kp_centi, "ki": g.ki, "kd": g.kd_tenthousandths, **change}
    return _step(axis, values["kp_centi"], values["ki"], values["kd"])


def _oscillation(y: np.ndarray, window_s: float = 0.8, band_deg: float = 0.15
                 ) -> tuple[float, int]:
    """(frequency in Hz, number of swings) of the error about the setpoint, with hysteresis."""
    error = y[: int(window_s * 1000 / DT_MS)] - STEP_DEG
    state = 0
    swings: list[float] = []
    for index, value in enumerate(error):
        side = 1 if value > band_deg else -1 if value < -band_deg else 0
        if side and side != state:
            if state:
                swings.append(index * DT_MS / 1000)
            state = side
    if len(swings) < 2:
        return 0.0, len(swings)
    return 1.0 / (2.0 * float(np.mean(np.diff(swings)))), len(swings)


def _dominant_hz(y: np.ndarray) -> float:
    centred = (y - y.mean()) * np.hanning(len(y))
    spectrum = np.abs(np.fft.rfft(centred))
    return float(np.fft.rfftfreq(len(y), DT_MS / 1000)[1 + int(np.argmax(spectrum[1:]))])


def _time_constant(y: np.ndarray) -> float:
    t = (np.arange(len(y)) + 1) * DT_MS / 1000
    window = t < 1.5
    return fit_first_order(t[window], y[window], 0.0, y0=0.0).tau_s


def test_expm_and_zoh_are_exact_on_known_systems():
    theta = 0.7
    rotation = expm(np.array([[0.0, -theta], [theta, 0.0]]))
    assert rotation == pytest.approx(np.array([[math.cos(theta), -math.sin(theta)],
                                               [math.sin(theta), math.cos(theta)]]), abs=1e-12)
    assert expm(np.array([[40.0]]))[0, 0] == pytest.approx(math.exp(40.0), rel=1e-12)
    ad, bd = zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), 0.1)
    assert ad == pytest.approx(np.array([[1.0, 0.1], [0.0, 1.0]]))
    assert bd[:, 0] == pytest.approx([0.005, 0.1])


def test_default_steps_are_about_critically_damped_with_the_papers_time_constants():
    taus = {axis: _time_constant(_default(axis)) for axis in GimbalAxis}
    assert taus[GimbalAxis.YAW] == pytest.approx(0.154, rel=0.2)
    assert taus[GimbalAxis.PITCH] == pytest.approx(taus[GimbalAxis.ROLL], rel=0.1)
    assert taus[GimbalAxis.YAW] > taus[GimbalAxis.PITCH]
    for axis in GimbalAxis:
        y = _default(axis)
        assert y.max() < STEP_DEG * 1.08
        assert _oscillation(y)[1] < 2
        assert abs(y[-1] - STEP_DEG) < 0.2


@pytest.mark.parametrize("axis", list(GimbalAxis))
def test_too_much_d_makes_the_axis_vibrate_at_high_frequency(axis):
    g = DEFAULT_GAINS[axis]
    y = _default(axis, kd=g.kd_tenthousandths * 4)
    tail = y[len(y) // 2:]
    assert _dominant_hz(tail) > 20.0
    # A sustained vibration, not a decaying transient: the second second still shakes.
    assert tail.std() > 20 * _default(axis)[len(y) // 2:].std()
    assert tail.std() > 0.2


@pytest.mark.parametrize("axis", list(GimbalAxis))
def test_too_much_p_makes_a_low_frequency_oscillation(axis):
    y = _default(axis, kp_centi=3000)
    frequency, swings = _oscillation(y)
    assert 4.0 < frequency < 15.0
    assert swings >= 3
    assert y.max() > STEP_DEG * 1.3
    high_d = _default(axis, kd=DEFAULT_GAINS[axis].kd_tenthousandths * 4)
    assert frequency < _dominant_hz(high_d[len(high_d) // 2:]) / 2


@pytest.mark.parametrize("axis", list(GimbalAxis))
def test_too_much_i_makes_the_axis_drift(axis):
    y = _default(axis, ki=3200)
    frequency, _swings = _oscillation(y)
    assert 0.0 < frequency < 5.0
    assert y.max() > STEP_DEG * 1.5
    tail = y[len(y) // 2:]
    assert np.abs(tail - STEP_DEG).max() > 1.0


def test_setpoint_moves_at_the_rc_speed_limit_and_stays_within_the_angle_limits():
    gimbal = _gimbal()
    gimbal.speed_limit_dps = 40.0
    assert gimbal.set_target_deg(GimbalAxis.YAW, 10.0) == 10.0
    gimbal.advance_to(125_000_000)
    assert gimbal.setpoint_deg(GimbalAxis.YAW) == pytest.approx(5.0, abs=0.05)
    gimbal.advance_to(260_000_000)
    assert gimbal.setpoint_deg(GimbalAxis.YAW) == pytest.approx(10.0)
    assert gimbal.set_target_deg(GimbalAxis.ROLL, 60.0) == 45.0
    assert gimbal.at_limit
    assert gimbal.set_target_deg(GimbalAxis.PITCH, -130.0) == -120.0
    assert gimbal.set_target_deg(GimbalAxis.PITCH, 0.0) == 0.0
    assert gimbal.at_limit  # roll is still held at its limit
    assert gimbal.set_target_deg(GimbalAxis.ROLL, 10.0) == 10.0
    assert not gimbal.at_limit


def test_an_axis_at_its_limit_stays_flagged_while_another_axis_moves_freely():
    gimbal = _gimbal()
    gimbal.set_target_deg(GimbalAxis.YAW, 200.0)
    gimbal.set_target_deg(GimbalAxis.PITCH, 1.0)
    assert gimbal.axes_at_limit == [False, False, True]
    assert gimbal.at_limit
    gimbal.set_target_deg(GimbalAxis.YAW, 170.0)
    assert not gimbal.at_limit


def test_no_speed_limit_when_it_is_zero():
    gimbal = _gimbal()
    gimbal.speed_limit_dps = 0.0
    gimbal.set_target_deg(GimbalAxis.PITCH, 20.0)
    gimbal.advance_to(2_000_000)
    assert gimbal.setpoint_deg(GimbalAxis.PITCH) == pytest.approx(20.0)


def test_pid_steps_follow_the_storm32_ranges():
    gains = PidGains(400, 100, 500)
    assert (gains.kp, gains.ki, gains.kd) == (4.0, 100, 0.05)
    for bad in ((3001, 0, 0), (0, 3201, 0), (0, 0, 8001), (-1, 0, 0)):
        with pytest.raises(ValueError):
            PidGains(*bad)


def test_calibration_stops_the_yaw_estimate_drifting():
    gimbal = _gimbal(seed=3)
    gimbal.advance_to(20_000_000_000)
    drift_before = abs(gimbal.estimated_deg(GimbalAxis.YAW) - gimbal.angle_deg(GimbalAxis.YAW))
    gimbal.calibrate_imu()
    start = gimbal.estimated_deg(GimbalAxis.YAW) - gimbal.angle_deg(GimbalAxis.YAW)
    gimbal.advance_to(40_000_000_000)
    after = gimbal.estimated_deg(GimbalAxis.YAW) - gimbal.angle_deg(GimbalAxis.YAW)
    assert drift_before > 0.05
    assert abs(after - start) < drift_before / 3


def test_attitude_samples_agree_with_the_state():
    gimbal = _gimbal()
    gimbal.set_target_deg(GimbalAxis.YAW, 10.0)
    gimbal.advance_to(300_000_000)
    sample = gimbal.sample(gimbal.t_ns)
    assert sample.yaw_deg == pytest.approx(gimbal.estimated_deg(GimbalAxis.YAW), abs=1e-6)
    assert sample.rates_dps[0] == pytest.approx(gimbal.rate_dps(GimbalAxis.YAW), abs=1.0)
    earlier = gimbal.sample(gimbal.t_ns - 100_000_000)
    assert earlier.yaw_deg < sample.yaw_deg


def test_estimates_at_recorded_times_interpolate_the_history_as_numpy_does():
    gimbal = _gimbal()
    gimbal.set_target_deg(GimbalAxis.YAW, 10.0)
    gimbal.advance_to(300_000_000)
    times = gimbal._history_t
    for t_ns in (times[0] - 1, times[0], times[3], times[3] + 1_234_567, times[-1],
                 times[-1] + 5):
        for axis in GimbalAxis:
            angle = float(np.interp(float(t_ns), times, gimbal._history[axis]))
            expected = math.degrees(angle + gimbal._est_error_at(axis, t_ns))
            assert gimbal.estimated_at_deg(axis, t_ns) == expected
