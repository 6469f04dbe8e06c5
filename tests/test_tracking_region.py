"""The default profile in an ordinary room: the target told from the background (TRACK_TARGET 1,
the moving region), holding still on still things, and the end stops never silent."""

from __future__ import annotations

import numpy as np
import pytest

from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.codes import ErrorBits
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.experiments import _Session, track_run
from eyes_of_gui.sim.scene import SceneOptions

PIXEL_DEG = 100.0 / 18


class _StatusSession(_Session):
    """A session that keeps the STATUS stream too."""

    def __init__(self, config: EmulatorConfig) -> None:
        super().__init__(config)
        self.status: list[tuple[float, int]] = []

    def drain(self) -> None:
        for decoded in self.decoder.feed(self.emu.read()):
            message = decoded.message
            if isinstance(message, m.Attitude):
                self.attitude.append(message)
            elif isinstance(message, m.Status):
                self.status.append((message.t_us * 1e-6, message.error_bits))


def _tracking(scene: SceneOptions, **params: int) -> _StatusSession:
    session = _StatusSession(EmulatorConfig(seed=1, scene=scene))
    for name, value in params.items():
        session.command(m.SetParam(m.ParamId[name], value))
    session.run(0.6)
    session.command(m.SetReference())
    session.run(0.6)
    session.command(m.SetTracking(True))
    return session


def test_the_default_profile_finds_the_target_as_the_moving_region():
    from eyes_of_gui.sim.experiments import DEFAULT_PROFILE

    assert m.PARAMS[m.ParamId.TRACK_CONTROL].default == 1
    assert m.PARAMS[m.ParamId.TRACK_TARGET].default == 1
    assert DEFAULT_PROFILE == ("predictive", "region")


@pytest.mark.parametrize("scene", ["sun", "walker"])
def test_a_still_light_source_or_person_is_held_within_half_a_degree(scene):
    # The window's flow over-reads a sub-pixel light source and the predictive law oscillated
    # around it (yaw -4.0..+8.7 deg); nothing moves here, so nothing is followed.
    session = _tracking(SceneOptions(name=scene, path="still"))
    session.run(10.0, dt_s=0.2)
    att = session.attitude_arrays()
    counted = att["t_s"] > 2.0
    assert np.sqrt(np.mean(att["yaw_deg"][counted] ** 2)) < 0.5
    assert np.sqrt(np.mean(att["pitch_deg"][counted] ** 2)) < 0.5


def test_a_walker_in_front_of_a_photograph_is_tracked_where_the_window_flow_loses_them():
    region = track_run(1, scene="walker", path="cross", control="predictive", method="region",
                       photo="hopper")
    assert region.speed_deg_s == pytest.approx(53.5, abs=0.1)
    assert region.rms_error_deg < PIXEL_DEG
    assert region.tracked
    flow = track_run(1, scene="walker", path="cross", control="predictive", method="paper",
                     photo="hopper")
    assert flow.rms_error_deg > 5 * PIXEL_DEG  # the background's flow wins


def test_the_textured_room_keeps_the_walker_in_view():
    run = track_run(1, scene="room", path="cross", control="predictive", method="region")
    assert run.rms_error_deg < 2 * PIXEL_DEG
    flow = track_run(1, scene="room", path="cross", control="predictive", method="paper")
    assert flow.rms_error_deg > 5 * PIXEL_DEG


def test_an_empty_textured_room_does_not_drift_after_calibration():
    session = _StatusSession(EmulatorConfig(seed=1, scene=SceneOptions(name="lab")))
    session.command(m.Calibrate())
    session.run(3.0)
    session.command(m.SetReference())
    session.run(0.6)
    session.command(m.SetTracking(True))
    start = session.emu.gimbal.angle_deg(2)
    session.run(60.0, dt_s=0.5)
    assert abs(session.emu.gimbal.angle_deg(2) - start) < 1.0


def test_an_axis_held_at_its_limit_is_reported_while_another_axis_moves():
    session = _StatusSession(EmulatorConfig(seed=1, scene=SceneOptions(name="lab")))
    session.command(m.SetParam(m.ParamId.STATUS_PERIOD_MS, 50))
    session.command(m.SetParam(m.ParamId.YAW_LIMIT_DEG, 10))
    session.command(m.Move(int(m.Direction.E), 2000))  # 20 deg: clamped at 10
    session.run(0.5)
    session.command(m.Move(int(m.Direction.N), 100))  # pitch 1 deg, within its limit
    session.run(0.5)
    last = [bits for t, bits in session.status if t > session.emu.t_s - 0.2]
    assert last and all(bits & ErrorBits.GIMBAL_LIMIT for bits in last)
    session.command(m.Move(int(m.Direction.W), 1500))  # yaw back inside
    session.run(0.5)
    last = [bits for t, bits in session.status if t > session.emu.t_s - 0.2]
    assert last and not any(bits & ErrorBits.GIMBAL_LIMIT for bits in last)


def test_the_law_does_not_wind_up_against_a_limit_and_says_it_is_there():
    # The person walks 40 deg either side at 10 deg/s; yaw may go 20 deg either way.
    session = _tracking(SceneOptions(name="walker", path="walk", amplitude_deg=40.0,
                                     target_speed_dps=10.0, start_s=2.0),
                        YAW_LIMIT_DEG=20, STATUS_PERIOD_MS=50)
    session.run(14.0, dt_s=0.1)
    att = session.attitude_arrays()
    t = att["t_s"]
    az, _ = session.emu.scene.target_direction(t)
    assert att["yaw_deg"].max() < 21.0  # the set-point is held at 20; the head overshoots a bit
    beyond = [bits for s, bits in session.status
              if float(np.interp(s, t, az)) > 28.0]
    assert beyond and all(bits & ErrorBits.GIMBAL_LIMIT for bits in beyond)
    # Coming back (the person passes the limit again at 8.0 s and 10 deg at 9.0 s): followed
    # at once, not after the time it took to go out there.
    back = (t > 8.5) & (t < 10.0)
    assert np.abs(att["yaw_deg"][back] - az[back]).max() < 2 * PIXEL_DEG
