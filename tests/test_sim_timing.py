"""Sensor readout timing: the paper's eq. 15-16 and the state machine's phases."""

from __future__ import annotations

import pytest

from eyes_of_gui.sim.timing import FsmState, fast_timing, paper_timing


def test_paper_frame_takes_211_3_ms_and_gives_4_73_fps():
    timing = paper_timing()
    assert (timing.width, timing.height) == (18, 18)
    assert timing.frame_ns == (50_000 + 600_000) * 324 + 700_000 == 211_300_000
    assert timing.fps == pytest.approx(4.732, rel=0.01)


def test_pixels_are_latched_one_per_slot_after_the_trigger():
    timing = paper_timing()
    assert timing.pixel_read_offset_ns(0) == 700_000 + 50_000
    assert timing.pixel_read_offset_ns(1) - timing.pixel_read_offset_ns(0) == 650_000
    assert timing.pixels_read_by(0) == 0
    assert timing.pixels_read_by(timing.pixel_read_offset_ns(0) - 1) == 0
    assert timing.pixels_read_by(timing.pixel_read_offset_ns(0)) == 1
    assert timing.pixels_read_by(timing.pixel_read_offset_ns(36)) == 37
    assert timing.pixels_read_by(timing.frame_ns) == 324


def test_state_machine_phases_follow_table_one():
    timing = paper_timing()
    assert timing.state_at(0) is FsmState.TRIGGER_FRAME
    assert timing.state_at(699_999) is FsmState.TRIGGER_FRAME
    assert timing.state_at(700_000) is FsmState.REQ_READ_FRAME
    assert timing.state_at(749_999) is FsmState.REQ_READ_FRAME
    assert timing.state_at(750_000) is FsmState.READING_FRAME
    assert timing.state_at(1_349_999) is FsmState.READING_FRAME
    assert timing.state_at(1_350_000) is FsmState.REQ_READ_FRAME
    assert timing.state_at(timing.frame_ns) is FsmState.PROCESSING


@pytest.mark.parametrize(("fps", "size"), [(500.0, 18), (300.0, 30), (200.0, 64), (997.0, 18)])
def test_fast_profile_frame_period_is_exact(fps, size):
    timing = fast_timing(fps, size)
    assert timing.frame_ns == round(1e9 / fps)
    assert timing.pixel_count == size * size
    assert timing.t1_ns > 0 and timing.t2_ns > 0


def test_impossible_fast_profiles_are_refused():
    with pytest.raises(ValueError, match="cannot be read"):
        fast_timing(20_000.0, 150)
    with pytest.raises(ValueError, match="fps"):
        fast_timing(0.0)
    with pytest.raises(ValueError, match="3x3"):
        fast_timing(100.0, 2)


@pytest.mark.parametrize(("width", "height"), [(0, 18), (18, 0), (2, 18), (0, 0)])
def test_a_sensor_too_small_for_the_flow_is_refused(width, height):
    with pytest.raises(ValueError, match="at least 3x3"):
        fast_timing(500.0, width, height)


@pytest.mark.parametrize(("width", "height"), [(256, 18), (18, 256), (181, 181)])
def test_a_sensor_whose_stereo_frame_does_not_fit_one_protocol_frame_is_refused(width, height):
    with pytest.raises(ValueError, match="does not fit one protocol frame"):
        fast_timing(1.0, width, height)
