"""The device's flow: pipelined during readout, identical to a pixel-by-pixel computation."""

from __future__ import annotations

import numpy as np
import pytest

from eyes_of_gui.flow import StreamingFlow, estimate_flow_fixed
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.gimbal import GimbalAxis


def _flowing(seed: int = 5) -> Emulator:
    emu = Emulator(EmulatorConfig.from_query(f"seed={seed}&scene=lab"))
    emu.step(0.1)
    emu.write(framing.encode(m.SetReference(), 1))
    emu.step(0.5)
    emu.write(framing.encode(m.Move(m.Direction.W, 250), 2))
    emu.write(framing.encode(m.Move(m.Direction.S, 150), 3))
    return emu


def test_the_reported_flow_equals_a_pixel_by_pixel_computation_of_the_same_frames():
    emu = _flowing()
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(4):
        emu.step(emu.timing.frame_s)
        report = emu.firmware.last_flow
        frame = emu.firmware.last_frame
        assert report is not None and frame is not None and report.frame_id == frame.frame_id
        for side, sensor in enumerate((frame.left, frame.right)):
            reference, _pushed, _sums = emu.firmware.flow_state(side)
            assert reference is not None
            one_by_one = StreamingFlow(reference)
            for value in sensor.pixels.ravel().tolist():
                one_by_one.push(value)
            chunked = StreamingFlow(reference)
            flat = sensor.pixels.ravel()
            cuts = np.sort(rng.choice(np.arange(1, flat.size), 6, replace=False))
            for part in np.split(flat, cuts):
                chunked.push_many(part)
            expected = one_by_one.fixed_result()
            assert chunked.fixed_result() == expected
            assert estimate_flow_fixed(reference, sensor.pixels) == expected
            reported = (report.left_dx_q, report.left_dy_q) if side == 0 else (
                report.right_dx_q, report.right_dy_q)
            assert reported == (expected.dx_q, expected.dy_q)
            checked += 1
    assert checked == 8
    assert report.fused_dx > 0.2 and report.fused_dy < -0.1


def test_the_sums_grow_while_the_frame_is_read():
    emu = _flowing()
    emu.step(emu.timing.frame_s)
    start = emu.firmware.frame_start_ns + emu.timing.frame_ns
    emu.advance_to(start)
    assert emu.firmware.frame_start_ns == start
    for pixels in (10, 37, 38, 200, 323):
        emu.advance_to(start + emu.timing.pixel_read_offset_ns(pixels - 1))
        emu.firmware.poll(emu.t_ns)  # the board's main loop reads what has arrived
        states = [emu.firmware.flow_state(side) for side in (0, 1)]
        assert all(reference is not None and pushed == pixels
                   for reference, pushed, _sums in states)
        # Fig. 6: no neighbourhood is complete before the 38th pixel (index 37) arrives.
        first_sum_at = StreamingFlow(states[0][0]).pixels_before_first_sum
        if pixels <= first_sum_at:
            assert states[0][2] == 0
        else:
            assert states[0][2] > 0


def test_each_pixel_is_taken_when_it_is_read():
    quiet = Emulator(EmulatorConfig.from_query("seed=9&scene=lab"))
    knocked = Emulator(EmulatorConfig.from_query("seed=9&scene=lab"))
    frame_ns = quiet.timing.frame_ns
    halfway_ns = frame_ns + frame_ns // 2
    for emu in (quiet, knocked):
        emu.advance_to(halfway_ns)
    knocked.gimbal.disturb(GimbalAxis.YAW, angle_deg=6.0)
    for emu in (quiet, knocked):
        emu.advance_to(2 * frame_ns)
    a = quiet.firmware.last_frame.left.pixels.ravel()
    b = knocked.firmware.last_frame.left.pixels.ravel()
    read_before = quiet.timing.pixels_read_by(halfway_ns - frame_ns)
    # (the pixel read within a millisecond of the knock interpolates across it)
    assert np.array_equal(a[:read_before - 2], b[:read_before - 2])
    after = np.abs(a[read_before + 2:].astype(int) - b[read_before + 2:])
    assert after.mean() > 1.0
    assert np.count_nonzero(after) > after.size // 2


def test_refined_method_reports_larger_motions():
    emu = Emulator(EmulatorConfig.from_query("seed=5&scene=lab"))
    emu.write(framing.encode(m.SetParam(m.ParamId.FLOW_METHOD, 1), 1))
    emu.step(0.1)
    emu.write(framing.encode(m.SetReference(), 2))
    emu.step(0.5)
    emu.write(framing.encode(m.Move(m.Direction.W, 900), 3))
    emu.step(1.5)
    refined = emu.firmware.last_flow
    assert refined is not None and refined.fused_valid
    assert refined.fused_dx == pytest.approx(9.0 / 7.0, rel=0.35)
