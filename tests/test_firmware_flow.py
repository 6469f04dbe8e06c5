"""The C core's flow, bit for bit against eyes_of_gui.flow: estimate_flow_fixed and StreamingFlow
on thousands of random and degenerate frames pushed pixel by pixel, the shifted integer method,
the refined method against refine_pair, the stereo fusion, and the attitude quaternion's
binary32 values."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyes_of_gui.flow import StreamingFlow, degeneracy, estimate_flow_fixed
from eyes_of_gui.flow.fixed import estimate_flow_fixed_shifted, round_half_away
from eyes_of_gui.flow.refined import refine_pair
from eyes_of_gui.flow.synthetic import make_pairs
from eyes_of_gui.sim.device import pure
from eyes_of_gui.sim.imu import euler_to_quaternion

pytestmark = pytest.mark.usefixtures("c_core")


def _code(reason: str | None) -> int:
    return degeneracy.REASONS.index(reason)


def _degenerate(rng: np.random.Generator, h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """A pair of one of the kinds the solve must refuse or survive."""
    kind = int(rng.integers(0, 8))
    ramp_x = np.tile(np.arange(w) % 64, (h, 1))
    ramp_y = np.tile((np.arange(h) * 3 % 64)[:, None], (1, w))
    if kind == 0:  # both uniform
        ref = np.full((h, w), int(rng.integers(0, 64)))
        cur = ref.copy()
    elif kind == 1:  # flat reference, textured current
        ref = np.full((h, w), 20)
        cur = rng.integers(0, 64, (h, w))
    elif kind == 2:  # textured reference, flat current
        ref = rng.integers(0, 64, (h, w))
        cur = np.full((h, w), 31)
    elif kind == 3:  # one-dimensional: vertical stripes, moved
        ref = ramp_x
        cur = np.roll(ramp_x, 1, axis=1)
    elif kind == 4:  # one-dimensional: horizontal
        ref = ramp_y
        cur = np.roll(ramp_y, 1, axis=0)
    elif kind == 5:  # saturated 63s with a little texture
        ref = np.where(rng.random((h, w)) < 0.9, 63, rng.integers(0, 64, (h, w)))
        cur = np.where(rng.random((h, w)) < 0.9, 63, rng.integers(0, 64, (h, w)))
    elif kind == 6:  # zeros and a checkerboard (invisible at dref 1)
        ref = (np.indices((h, w)).sum(axis=0) % 2) * 63
        cur = np.zeros((h, w))
    else:  # the extremes 0 / 63 at random
        ref = rng.integers(0, 2, (h, w)) * 63
        cur = rng.integers(0, 2, (h, w)) * 63
    return ref.astype(np.uint8), cur.astype(np.uint8)


def _pairs(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for index in range(n):
        h, w = (int(v) for v in rng.integers(3, 65, 2))
        dref = int(rng.integers(1, 5))
        if min(h, w) < 2 * dref + 1:
            dref = 1
        k = int(rng.choice([0, 1, 10, 10, 10, 1000]))
        if index % 3 == 0:
            ref, cur = _degenerate(rng, h, w)
        else:
            ref = rng.integers(0, 64, (h, w)).astype(np.uint8)
            shift = (int(rng.integers(-2, 3)), int(rng.integers(-2, 3)))
            noise = rng.integers(-3, 4, (h, w))
            cur = np.clip(np.roll(ref, shift, (0, 1)).astype(int) + noise, 0, 63).astype(np.uint8)
        yield ref, cur, dref, k


def test_the_pixel_pipelined_flow_is_estimate_flow_fixed_bit_for_bit():
    for ref, cur, dref, k in _pairs(3000, seed=11):
        expected = estimate_flow_fixed(ref, cur, dref, aperture_k=k)
        got = pure.flow_streaming(ref, cur, dref, k)
        assert (got.dx_q, got.dy_q, got.code) == (expected.dx_q, expected.dy_q,
                                                  _code(expected.reason)), (ref.shape, dref, k)
        whole = pure.flow_fixed(ref, cur, dref, k)
        assert (whole.a, whole.b, whole.c, whole.d, whole.e, whole.det) == (
            expected.a, expected.b, expected.c, expected.d, expected.e, expected.det)


def test_sensor_frames_of_the_platform_match_on_every_dref_and_threshold():
    pairs = make_pairs(500, seed=4)
    for i in range(len(pairs)):
        for dref in (1, 2):
            for k in (0, 10):
                ref, cur = pairs.references[i], pairs.currents[i]
                expected = estimate_flow_fixed(ref, cur, dref, aperture_k=k)
                got = pure.flow_streaming(ref, cur, dref, k)
                assert (got.dx_q, got.dy_q, got.code) == (expected.dx_q, expected.dy_q,
                                                          _code(expected.reason))


FLAT = np.full((18, 18), 40, np.uint8)
TEXTURED = np.random.default_rng(0).integers(0, 64, (18, 18)).astype(np.uint8)
STRIPES = (32 + 20 * np.sin(0.7 * np.mgrid[0:18, 0:18][1])).astype(np.uint8)


def _assert_core_is_the_integer_method(ref: np.ndarray, cur: np.ndarray, dref: int,
                                       k: int = 10) -> None:
    expected = estimate_flow_fixed(ref, cur, dref, aperture_k=k)
    got = pure.flow_streaming(ref, cur, dref, k)
    assert (got.dx_q, got.dy_q, got.code) == (expected.dx_q, expected.dy_q,
                                              _code(expected.reason)), (ref.shape, dref, k)
    whole = pure.flow_fixed(ref, cur, dref, k)
    assert (whole.dx_q, whole.dy_q, whole.a, whole.b, whole.c, whole.d, whole.e, whole.det) == (
        expected.dx_q, expected.dy_q, expected.a, expected.b, expected.c, expected.d,
        expected.e, expected.det)


@pytest.mark.parametrize(("count", "seed"), [(300, 31), (40, 41), (400, 11)])
def test_the_flow_tests_ground_truth_pairs_bit_for_bit(count, seed):
    """The pairs test_flow_fixed, test_flow_streaming and test_flow_paper check the integer
    method on: the core pushed pixel by pixel and in one call gives the same sums and flow."""
    pairs = make_pairs(count, seed=seed)
    for ref, cur in zip(pairs.references, pairs.currents, strict=True):
        for dref in (1, 2):
            _assert_core_is_the_integer_method(ref, cur, dref)


@pytest.mark.parametrize(("ref", "cur"), [
    (FLAT, FLAT), (FLAT, TEXTURED), (TEXTURED, FLAT), (STRIPES, np.roll(STRIPES, 1, 1)),
], ids=["flat", "flat-reference", "flat-current", "stripes"])
def test_the_flow_tests_degenerate_pairs_have_the_same_reason(ref, cur):
    for k in (10, 0):
        _assert_core_is_the_integer_method(ref, cur, 1, k)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), height=st.integers(3, 24), width=st.integers(3, 24),
       dref=st.integers(1, 3), top=st.sampled_from([1, 3, 63, 255]))
def test_random_frames_of_the_flow_tests_bit_for_bit(seed, height, width, dref, top):
    """test_flow_fixed's random frames, 8-bit ones included, at every dref they allow."""
    rng = np.random.default_rng(seed)
    shape = (max(height, 2 * dref + 1), max(width, 2 * dref + 1))
    ref = rng.integers(0, top + 1, shape).astype(np.uint8)
    cur = rng.integers(0, top + 1, shape).astype(np.uint8)
    _assert_core_is_the_integer_method(ref, cur, dref)


def test_the_flow_around_a_whole_pixel_shift_is_the_integer_methods():
    """The predictive law's shifted reference (estimate_flow_fixed_shifted), bit for bit."""
    rng = np.random.default_rng(10)
    pairs = make_pairs(300, seed=12, max_shift_px=3.0)
    for i in range(len(pairs)):
        ref, cur = pairs.references[i], pairs.currents[i]
        for shift in ((0, 0), (int(rng.integers(-3, 4)), int(rng.integers(-3, 4)))):
            dref, k = int(rng.integers(1, 3)), int(rng.choice([0, 10]))
            expected = estimate_flow_fixed_shifted(ref, cur, dref, shift, k)
            dx_q, dy_q, code = pure.flow_shifted(ref, cur, dref, shift, k)
            assert (dx_q, dy_q, code == 0) == (expected.dx_q, expected.dy_q, expected.valid)
    for ref, cur, dref, k in _pairs(500, seed=13):
        shift = (int(rng.integers(-3, 4)), int(rng.integers(-3, 4)))
        expected = estimate_flow_fixed_shifted(ref, cur, dref, shift, k)
        dx_q, dy_q, code = pure.flow_shifted(ref, cur, dref, shift, k)
        assert (dx_q, dy_q, code == 0) == (expected.dx_q, expected.dy_q, expected.valid)


def test_the_partial_sums_follow_the_readout_schedule_of_fig_6():
    rng = np.random.default_rng(5)
    ref = rng.integers(0, 64, (18, 18)).astype(np.uint8)
    cur = rng.integers(0, 64, (18, 18)).astype(np.uint8)
    for dref in (1, 2, 3):
        got = pure.flow_streaming(ref, cur, dref)
        model = StreamingFlow(ref, dref)
        assert got.first_sum_at == model.pixels_before_first_sum == 2 * dref * 18 + dref
        assert got.partial_sums == model.partial_sums_total == (18 - 2 * dref) ** 2
    assert pure.flow_streaming(ref, cur, 1).first_sum_at == 37


def test_the_refined_method_gives_refine_pairs_doubles():
    """Same operations in the same order (numpy's pairwise sums included): equal, not close."""
    pairs = make_pairs(600, seed=8)
    for i in range(len(pairs)):
        ref, cur = pairs.references[i], pairs.currents[i]
        for k in (10, 0):
            expected = refine_pair(ref, cur, 1, k)
            got = pure.flow_refined(ref, cur, 1, k)
            assert (got.dx, got.dy, got.code == 0, got.iterations) == (
                expected.dx, expected.dy, expected.valid, expected.iterations)
            if not expected.valid:
                assert got.code == _code(expected.reason)
    for ref, cur, dref, k in _pairs(600, seed=9):
        expected = refine_pair(ref, cur, dref, k)
        got = pure.flow_refined(ref, cur, dref, k)
        assert (got.dx, got.dy, got.code) == (expected.dx, expected.dy, _code(expected.reason))


def test_stereo_fusion_halves_away_from_zero():
    rng = np.random.default_rng(6)
    for _ in range(2000):
        left = (int(rng.integers(-2000, 2000)), int(rng.integers(-2000, 2000)), rng.random() < 0.7)
        right = (int(rng.integers(-2000, 2000)), int(rng.integers(-2000, 2000)), rng.random() < 0.7)
        dx, dy, rotation, valid, both = pure.fuse(left, right)
        if left[2] and right[2]:
            assert (dx, dy) == (round_half_away((left[0] + right[0]) / 2),
                                round_half_away((left[1] + right[1]) / 2))
            assert rotation == left[1] - right[1] and valid and both
        elif left[2] or right[2]:
            side = left if left[2] else right
            assert (dx, dy, rotation, valid, both) == (side[0], side[1], 0, 1, 0)
        else:
            assert (dx, dy, rotation, valid, both) == (0, 0, 0, 0, 0)


def _f32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", value))[0]


def test_the_attitude_quaternion_is_euler_to_quaternions_binary32():
    rng = np.random.default_rng(7)
    angles = rng.uniform(-200, 200, (100_000, 3))
    angles[:1000] = np.round(angles[:1000])  # whole degrees, and exactly 0, 90, 180
    angles[1000:1010] = [[0, 0, 0], [90, 90, 90], [-90, -90, -90], [180, 0, 0], [-180, 45, -45],
                         [360, -360, 0], [1e-9, -1e-12, 0], [179.99, 89.99, 44.99],
                         [0.5, 0.25, 0.125], [45, 45, 45]]
    mismatches = 0
    for yaw, pitch, roll in angles:
        expected = tuple(_f32(v) for v in euler_to_quaternion(
            math.radians(yaw), math.radians(pitch), math.radians(roll)))
        mismatches += pure.quaternion(yaw, pitch, roll) != expected
    assert mismatches == 0


def test_sine_and_cosine_are_within_one_ulp_of_libm():
    xs = np.concatenate([np.linspace(-4, 4, 20001), [0.0, 1e-30, -1e-9, math.pi / 2, math.pi]])
    for x in xs:
        for mine, reference in ((pure.sin(x), math.sin(x)), (pure.cos(x), math.cos(x))):
            assert abs(mine - reference) <= math.ulp(reference)


def test_rounding_halves_away_from_zero_like_lround():
    for value in (0.5, -0.5, 1.5, -1.5, 2.4999999, -2.5000001, 0.0, -0.0, 123456.5, 1e12 + 0.5):
        assert pure.round_half_away(value) == round_half_away(value)
