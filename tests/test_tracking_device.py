"""The tracking laws in the emulated device: profiles, renewal, roll, slew, scenes (short runs)."""

from __future__ import annotations

import numpy as np
import pytest

from eyes_of_gui.flow.fixed import round_divide
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.experiments import _Session, track_run, tracked_step
from eyes_of_gui.sim.scene import SceneOptions, build_scene

PIXEL_DEG = 100.0 / 18


def _tracking(scene: SceneOptions, **params: int) -> _Session:
    session = _Session(EmulatorConfig(seed=1, scene=scene))
    for name, value in params.items():
        session.command(m.SetParam(m.ParamId[name], value))
    session.run(0.6)
    session.command(m.SetReference())
    session.run(0.6)
    session.command(m.SetTracking(True))
    return session


def test_the_default_profile_keeps_a_person_crossing_at_1_4_m_s_within_a_pixel_rms():
    assert m.PARAMS[m.ParamId.TRACK_CONTROL].default == 1  # predictive
    run = track_run(1, scene="walker", path="cross", control="predictive", method="paper")
    assert run.speed_deg_s == pytest.approx(53.5, abs=0.1)
    assert run.rms_error_deg < PIXEL_DEG
    assert run.tracked
    paper = track_run(1, scene="walker", path="cross", control="paper", method="paper")
    assert paper.rms_error_deg > 3 * PIXEL_DEG  # the paper's law loses the person


def test_a_tracked_step_settles_within_5_percent_in_under_a_second():
    step = tracked_step(1, "predictive")
    assert step["overshoot_pct"] < 10.0
    assert step["settle_ms"] < 1000.0


def test_the_paper_profile_is_the_papers_law():
    session = _tracking(SceneOptions(name="walker", path="step", amplitude_deg=4.0, start_s=2.0),
                        TRACK_CONTROL=0)
    session.run(2.0)
    moved = [f for f in session.flows if f.correction_yaw_cdeg]
    assert moved
    gain = m.PARAMS[m.ParamId.TRACK_GAIN_PERMILLE].default
    for report in moved:
        # The change from the commanded set-point: attitude + gain x flow x FOV / width.
        assert report.correction_dx_q == -round_divide(report.fused_dx_q * gain, 1000)
    # The paper's law sets the set-point once a frame and slews at SPEED_LIMIT_DPS (40).
    assert session.emu.gimbal.speed_limit_dps == 40.0


def test_the_predictive_law_moves_the_set_point_on_every_rc_frame_at_its_slew_limit():
    session = _tracking(SceneOptions(name="walker", path="sweep", target_speed_dps=30.0,
                                     amplitude_deg=30.0, start_s=2.0))
    gimbal = session.emu.gimbal
    assert gimbal.speed_limit_dps == m.PARAMS[m.ParamId.TRACK_SLEW_DPS].default
    session.run(1.5)
    targets = []
    for _ in range(10):
        session.emu.step(0.02)
        targets.append(gimbal.target_deg(2))
    assert len(set(targets)) >= 9  # a new yaw set-point every 20 ms, not once a frame
    session.command(m.SetTracking(False))
    session.run(0.05)
    assert gimbal.speed_limit_dps == m.PARAMS[m.ParamId.SPEED_LIMIT_DPS].default


def test_the_reference_is_renewed_so_the_flow_stays_in_range():
    # The window's flow (TRACK_TARGET 0) is what needs its reference renewed.
    session = _tracking(SceneOptions(name="walker", path="sweep", target_speed_dps=40.0,
                                     amplitude_deg=60.0, start_s=2.0), TRACK_TARGET=0)
    firmware = session.emu.firmware
    seen = set()
    for _ in range(15):
        session.run(0.2113)
        reference, _pushed, _sums = firmware.flow_state(0)
        seen.add(reference.tobytes())
    assert len(seen) >= 3
    moving = [f for f in session.flows if f.t_us > 3.2e6]
    assert max(abs(f.fused_dx) for f in moving) < 1.5
    assert session.emu.angles_deg()["yaw"] == pytest.approx(session.emu.target_direction_deg()[0],
                                                           abs=2 * PIXEL_DEG)


@pytest.mark.parametrize("roll_permille", [0, 250])
def test_roll_follows_the_measured_rotation(roll_permille):
    session = _Session(EmulatorConfig(seed=1, scene=SceneOptions(name="lab")))
    session.command(m.SetParam(m.ParamId.TRACK_TARGET, 0))  # the window's flow measures roll
    session.command(m.SetParam(m.ParamId.TRACK_ROLL_PERMILLE, roll_permille))
    session.run(0.5)
    session.command(m.SetReference())
    session.run(0.7)
    session.command(m.Move(m.Direction.CW, 300))  # the plate rolled 3 deg off the reference
    session.run(1.0)
    session.command(m.SetTracking(True))
    session.run(3.0)
    roll = session.emu.angles_deg()["roll"]
    if roll_permille:
        assert abs(roll) < 2.0
    else:
        assert roll == pytest.approx(3.0, abs=0.3)


def test_the_lens_parameter_scales_the_laws_angles():
    first = {}
    for fov in (10000, 15000):
        frame_s = EmulatorConfig().sensor_timing().frame_s
        session = _tracking(SceneOptions(name="walker", path="step", amplitude_deg=3.0,
                                         start_s=10 * frame_s + 1e-6),
                            TRACK_CONTROL=0, LENS_FOV_CDEG=fov)
        session.run(10 * frame_s - session.emu.t_s + 0.25)
        first[fov] = session.flows[-1]  # the frame that saw the whole step
    per_px = [f.correction_yaw_cdeg / f.fused_dx_q for f in (first[10000], first[15000])]
    assert per_px[0] == pytest.approx(0.5 * 10000 / 18 / 256, rel=0.1)
    assert per_px[1] == pytest.approx(1.5 * per_px[0], rel=0.1)


def test_predictive_tracking_is_deterministic_however_the_clock_is_stepped():
    url = "seed=3&scene=walker&path=sweep&target_speed=40&amplitude=40&start=1&mode=tracking"
    fine, coarse = (Emulator(EmulatorConfig.from_query(url)) for _ in range(2))
    setup = framing.encode(m.SetParam(m.ParamId.TRACK_RENEW_PERMILLE, 500), 1)
    fine.write(setup)
    coarse.write(setup)
    out = b""
    for _ in range(150):
        fine.step(0.02)
        out += fine.read()
    coarse.step(3.0)
    assert out + fine.read() == coarse.read()


def test_the_scenes_a_sceptic_asks_for():
    crossing = build_scene(SceneOptions(name="crossing"), seed=1)
    first, second = crossing.walker, crossing.others[0]
    assert second.distance_m == first.distance_m + 1.0
    t = np.array([3.0, 3.0 + first.trajectory.moving_s / 2, 3.0 + first.trajectory.moving_s])
    az_first, _ = first.centre(t)
    az_second, _ = second.centre(t)
    assert az_first[0] < 0 < az_second[0] and az_first[-1] > 0 > az_second[-1]
    assert abs(az_first[1]) < 1.0 and abs(az_second[1]) < 1.0  # they pass at the middle
    turn = build_scene(SceneOptions(name="walker", path="turn", amplitude_deg=60.0), seed=1)
    path = turn.walker.trajectory
    times = np.linspace(3.0, 3.0 + path.moving_s, 200)
    az, _ = turn.walker.centre(times)
    assert az.max() == pytest.approx(10.0, abs=0.1) and az[-1] == pytest.approx(-60.0, abs=0.01)
    assert turn.walker.range_m(np.array([3.0]))[0] == pytest.approx(3.0, rel=0.01)
    room = build_scene(SceneOptions(name="room"), seed=1)
    assert room.panorama is build_scene(SceneOptions(name="lab"), seed=1).panorama
    # The platform starts facing a walk that begins to one side.
    emu = Emulator(EmulatorConfig(seed=1, scene=SceneOptions(name="walker", path="cross",
                                                             amplitude_deg=60.0)))
    assert emu.angles_deg()["yaw"] == pytest.approx(-60.0)


def test_the_law_switches_while_tracking_and_a_stored_choice_survives_a_reboot(tmp_path):
    flash = tmp_path / "flash.json"
    query = f"seed=1&scene=walker&mode=tracking&flash={flash}"
    session = _Session(EmulatorConfig.from_query(query))
    session.command(m.SetParam(m.ParamId.TRACK_CONTROL, 0))
    session.run(1.0)
    gimbal = session.emu.gimbal
    assert gimbal.speed_limit_dps == 40.0
    session.command(m.SetParam(m.ParamId.TRACK_CONTROL, 1))
    session.run(1.0)
    assert gimbal.speed_limit_dps == 100.0
    session.command(m.SetParam(m.ParamId.TRACK_CONTROL, 0))
    session.command(m.ParamStorage(m.StorageAction.STORE))
    session.run(0.2)
    rebooted = Emulator(EmulatorConfig.from_query(f"seed=1&flash={flash}"))
    assert rebooted.param(m.ParamId.TRACK_CONTROL) == 0
