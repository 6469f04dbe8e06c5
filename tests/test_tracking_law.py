"""The predictive tracking law's integer arithmetic (docs/tracking.md): the C core's law on a
state of its own, without the emulator."""

from __future__ import annotations

import numpy as np
import pytest

from eyes_of_gui.flow import estimate_flow_fixed
from eyes_of_gui.flow.fixed import estimate_flow_fixed_shifted
from eyes_of_gui.flow.synthetic import make_pairs
from eyes_of_gui.sim.device.pure import (
    FrameMeasurement,
    PredictiveLaw,
    TargetFix,
    TrackingGains,
)

pytestmark = pytest.mark.usefixtures("c_core")

FRAME_US = 211_300
PAPER_RANGE_Q = 256  # the paper's method at dref 1: accurate to 1 px


def _gains(**changes: int) -> TrackingGains:
    return TrackingGains(**changes)


def _frame(t_us: int, yaw: int = 0, dx: int = 0, *, valid: bool = True) -> FrameMeasurement:
    return FrameMeasurement(t_us, 0, 0, yaw, dx, 0, 0, valid, False, PAPER_RANGE_Q)


def _yaw_at(law: PredictiveLaw, t_us: int, gains: TrackingGains) -> int:
    """The yaw filter's bearing extrapolated to ``t_us`` (the set-point less the lead)."""
    points = law.setpoints(t_us - gains.lead_us, gains)
    assert points is not None
    return points[2]


def test_the_worked_example_of_docs_tracking_md():
    gains, law = _gains(), PredictiveLaw()
    law.measure(_frame(105_650, yaw=1000), gains)  # the first measurement: taken as it is
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s) == (1000, 0)
    # A target moving 20 deg/s: 4226 cdeg one frame on. The rate increment waits.
    law.measure(_frame(105_650 + FRAME_US, yaw=5226), gains)
    assert law.yaw.residual_cdeg == 4226
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s, law.yaw.pending_cdeg_s) == (5226, 0, 19000)
    # The next residual confirms it (same sign, at least half): the rate takes it.
    law.measure(_frame(105_650 + 2 * FRAME_US, yaw=9452), gains)
    assert law.yaw.residual_cdeg == 4226
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s) == (9452, 19000)
    assert _yaw_at(law, 105_650 + 2 * FRAME_US + 100_000, gains) == 9452 + 1900


def test_a_step_is_not_taken_for_motion_but_a_ramp_is():
    gains, step, ramp = _gains(), PredictiveLaw(), PredictiveLaw()
    for k in range(8):
        t = 105_650 + k * FRAME_US
        step.measure(_frame(t, yaw=0 if k < 2 else 400), gains)
        ramp.measure(_frame(t, yaw=0 if k < 2 else 2000 * (k - 1)), gains)
    assert step.yaw.rate_cdeg_s == 0 and step.yaw.bearing_cdeg == 400
    assert ramp.yaw.rate_cdeg_s == pytest.approx(2000 * 1_000_000 / FRAME_US, rel=0.02)


def test_the_bearing_is_the_attitude_plus_the_flow_through_the_lens():
    law = PredictiveLaw()
    # Content one pixel to the right of where it was: the target is 5.556 deg to the right.
    law.measure(_frame(105_650, yaw=1000, dx=256), _gains())
    assert law.yaw.bearing_cdeg == 1000 + 556


def test_the_reference_is_renewed_past_the_share_of_the_range_and_the_offset_kept():
    gains, law = _gains(), PredictiveLaw()
    assert not law.measure(_frame(105_650, dx=150), gains)
    assert law.measure(_frame(105_650 + FRAME_US, dx=200), gains)  # > 0.75 px
    law.rebase(_frame(105_650 + FRAME_US, dx=200))
    assert law.offset_dx_q == 200
    # Measured against the new reference, the same target is still 200/256 px right.
    law.measure(_frame(105_650 + 2 * FRAME_US, dx=0), gains)
    assert law.yaw.bearing_cdeg == 434


def test_without_a_flow_it_coasts_then_holds():
    gains, law = _gains(), PredictiveLaw()
    for k in range(4):
        law.measure(_frame(105_650 + k * FRAME_US, yaw=1000 * k), gains)
    rate = law.yaw.rate_cdeg_s
    assert rate > 0
    t = 105_650 + 4 * FRAME_US
    assert law.measure(_frame(t, valid=False), gains)  # renewed where the target should be
    assert law.yaw.rate_cdeg_s == rate
    for k in (5, 6):
        law.measure(_frame(105_650 + k * FRAME_US, valid=False), gains)
    assert law.yaw.rate_cdeg_s == 0
    held = law.yaw.bearing_cdeg
    assert law.setpoints(105_650 + 20 * FRAME_US, gains)[2] == held


def test_the_shift_follows_the_targets_motion_in_the_image():
    gains, law = _gains(), PredictiveLaw()
    law.measure(_frame(105_650, dx=100), gains)
    assert law.shift() == (0, 0)
    law.measure(_frame(105_650 + FRAME_US, dx=300), gains)
    assert law.shift() == (2, 0)  # 300 + 200 expected: 1.95 px
    law.rebase(_frame(105_650 + FRAME_US, dx=300))
    assert law.shift() == (1, 0)  # against the new reference: 0.78 px


def test_the_shifted_paper_method_is_the_paper_method_at_zero_and_accurate_beyond_a_pixel():
    pairs = make_pairs(120, seed=5, max_shift_px=2.5)
    plain, shifted = [], []
    for ref, cur, (sx, sy) in zip(pairs.references, pairs.currents, pairs.shifts_px,
                                  strict=True):
        fixed = estimate_flow_fixed(ref, cur, 1)
        same = estimate_flow_fixed_shifted(ref, cur, 1, (0, 0), 10)
        assert (same.dx_q, same.dy_q, same.valid) == (fixed.dx_q, fixed.dy_q, fixed.valid)
        moved = estimate_flow_fixed_shifted(ref, cur, 1, (round(sx), round(sy)), 10)
        if fixed.valid and moved.valid and np.hypot(sx, sy) > 1.5:
            plain.append(np.hypot(fixed.dx_q / 256 - sx, fixed.dy_q / 256 - sy))
            shifted.append(np.hypot(moved.dx_q / 256 - sx, moved.dy_q / 256 - sy))
    assert len(shifted) > 20
    assert np.sqrt(np.mean(np.square(shifted))) < 0.15 < np.sqrt(np.mean(np.square(plain)))


# ---------------------------------------------------------------- the moving region's filter


def _fix(t_us: int, yaw: int) -> TargetFix:
    return TargetFix(1, t_us, yaw, 0, 20 * 256)


def _observed(law: PredictiveLaw, fixes: list[tuple[int, int]], gains: TrackingGains) -> None:
    for t_mid, yaw in fixes:
        law.observe(_fix(t_mid, yaw), _frame(t_mid + FRAME_US // 2), gains)


def test_the_region_filters_worked_example_of_docs_tracking_md():
    gains, law = _gains(), PredictiveLaw()
    _observed(law, [(0, 1000)], gains)
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s, law.yaw.accel_cdeg_s2) == (1000, 0, 0)
    _observed(law, [(FRAME_US, 5226)], gains)
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s, law.yaw.accel_cdeg_s2) == (
        4803, 12000, 28396)
    _observed(law, [(2 * FRAME_US, 9452)], gains)
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s, law.yaw.accel_cdeg_s2) == (
        9304, 22200, 38334)


def test_a_frame_without_a_fix_holds_the_region_law_at_once():
    gains, law = _gains(), PredictiveLaw()
    _observed(law, [(0, 1000), (FRAME_US, 5226)], gains)
    t = FRAME_US + FRAME_US // 2 + FRAME_US
    law.observe(TargetFix(0, 0, 0, 0, 0), _frame(t), gains)
    assert (law.yaw.rate_cdeg_s, law.yaw.accel_cdeg_s2) == (0, 0)
    assert _yaw_at(law, t + 500_000, gains) == law.yaw.bearing_cdeg


def test_the_region_law_does_not_wind_up_past_a_stop():
    gains, law = _gains(yaw_limit_cdeg=2000), PredictiveLaw()
    _observed(law, [(k * FRAME_US, yaw) for k, yaw in enumerate((1000, 1800, 2600, 3400))],
              gains)
    # The target is 14 deg out; the bearing waits at the 20 deg stop with nothing outward.
    assert (law.yaw.bearing_cdeg, law.yaw.rate_cdeg_s, law.yaw.accel_cdeg_s2) == (2000, 0, 0)
    assert _yaw_at(law, 4 * FRAME_US, gains) == 2000
    # Back inside: followed from the stop, not from where the target went.
    _observed(law, [(4 * FRAME_US, 1500)], gains)
    assert law.yaw.bearing_cdeg < 2000 and law.yaw.rate_cdeg_s < 0


def test_the_flow_laws_bearing_is_bounded_by_the_stop_too():
    gains, law = _gains(yaw_limit_cdeg=2000), PredictiveLaw()
    for k in range(6):
        law.measure(_frame(105_650 + k * FRAME_US, yaw=1000 + 800 * k), gains)
    assert law.yaw.bearing_cdeg == 2000 and law.yaw.rate_cdeg_s <= 0
