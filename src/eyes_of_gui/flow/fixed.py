"""The paper's flow in the microcontroller's integer arithmetic: no floating point anywhere.

What a Cortex-M4 does with 6-bit pixels (and, within the bounds, 8-bit ones; docs/flow.md,
"Fixed point"): differences, products and the sums A..E in **int32**, which needs
``n * span**2 < 2**31`` (``span`` = largest minus smallest pixel value); ``det`` and the
numerators ``C*D - B*E``, ``A*E - B*C`` in **int64**, which needs
``4 * dref * FIXED_SCALE * (n * span**2)**2 < 2**63``; one division per axis rounded half away
from zero, giving **1/256 px** (``FIXED_SHIFT = 8``); the tests of ``degeneracy`` in integers
(``121 * det < 10 * (A + D)**2`` stays below 2**60). Inputs outside the bounds raise
``ValueError`` instead of overflowing: Python's integers model the registers, and the bounds
keep them within int32/int64. Runs on the caller's thread; pure functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eyes_of_gui.flow import degeneracy
from eyes_of_gui.flow._validate import check_pair, window_shape

__all__ = [
    "FIXED_SCALE",
    "FIXED_SHIFT",
    "FixedFlow",
    "check_fixed_range",
    "estimate_flow_fixed",
    "estimate_flow_fixed_shifted",
    "fixed_from_coefficients",
    "round_divide",
    "round_half_away",
]

FIXED_SHIFT = 8
FIXED_SCALE = 1 << FIXED_SHIFT
"""Fixed-point flow is in 1/FIXED_SCALE pixel: 1/256 px."""

_INT32_MAX = 2**31 - 1
_INT64_MAX = 2**63 - 1
_K = degeneracy.APERTURE_RATIO_DENOMINATOR


@dataclass(frozen=True)
class FixedFlow:
    """Integer flow: ``dx_q``, ``dy_q`` in 1/``scale`` px (same sign convention as
    ``FlowEstimate``; 0 when invalid), ``a`` .. ``e`` the int32 sums, ``det`` the int64
    determinant."""

    dx_q: int
    dy_q: int
    valid: bool
    reason: str | None
    a: int
    b: int
    c: int
    d: int
    e: int
    det: int
    scale: int = FIXED_SCALE

    @property
    def dx(self) -> float:
        """``dx_q`` in pixels."""
        return self.dx_q / self.scale

    @property
    def dy(self) -> float:
        """``dy_q`` in pixels."""
        return self.dy_q / self.scale


def round_divide(numerator: int, denominator: int) -> int:
    """``numerator / denominator`` rounded half away from zero, with one integer division.

    ``denominator`` must be positive (a determinant of a valid system is)."""
    half = denominator // 2
    if numerator >= 0:
        return (numerator + half) // denominator
    return -((half - numerator) // denominator)


def round_half_away(value: float) -> int:
    """``value`` rounded to the nearest integer, halves away from zero (C's ``lround``)."""
    return math.floor(abs(value) + 0.5) * (1 if value >= 0 else -1)


def check_fixed_range(span: int, n_window: int, dref: int) -> None:
    """Raise ``ValueError`` when pixel values spanning ``span`` could overflow the registers."""
    term = n_window * span * span
    if term > _INT32_MAX:
        raise ValueError(
            f"pixel values spanning {span} over {n_window} window pixels could overflow the "
            "int32 accumulators of the fixed-point model (n * span**2 must stay below 2**31)"
        )
    if 4 * dref * FIXED_SCALE * term * term > _INT64_MAX:
        raise ValueError(
            f"pixel values spanning {span} over {n_window} window pixels with dref={dref} could "
            "overflow the int64 division of the fixed-point model"
        )


def fixed_from_coefficients(
    a: int, b: int, c: int, d: int, e: int, *, dref: int, current_flat: bool = False,
    aperture_k: int = degeneracy.APERTURE_RATIO_DENOMINATOR,
) -> FixedFlow:
    """Solve eqs. 8-9 in integers for given int32 sums (``aperture_k``: ``degeneracy``)."""
    det = a * d - b * b
    code = degeneracy.classify(a, d, det, floor=0, current_flat=current_flat,
                               aperture_k=aperture_k)
    if code != degeneracy.CODE_VALID:
        return FixedFlow(0, 0, False, degeneracy.REASONS[code], a, b, c, d, e, det)
    gain = 2 * dref * FIXED_SCALE
    dx_q = round_divide(gain * (c * d - b * e), det)
    dy_q = round_divide(gain * (a * e - b * c), det)
    return FixedFlow(dx_q, dy_q, True, None, a, b, c, d, e, det)


def estimate_flow_fixed(reference: np.ndarray, current: np.ndarray, dref: int = 1, *,
                        aperture_k: int = degeneracy.APERTURE_RATIO_DENOMINATOR) -> FixedFlow:
    """The paper method on integer ``(H, W)`` frames in integer arithmetic (see module docstring).

    Agrees with ``estimate_flow(...).dx * FIXED_SCALE`` to within one unit. Raises ``ValueError``
    for non-integer frames, values that could overflow the model's registers, and every input
    error ``estimate_flow`` reports.
    """
    ref, cur, step = check_pair(reference, current, dref)
    if ref.dtype.kind not in "ui" or cur.dtype.kind not in "ui":
        raise ValueError(
            "the fixed-point model needs integer frames (e.g. uint8 sensor data), "
            f"got dtypes {ref.dtype} and {cur.dtype}"
        )
    h, w = window_shape(ref.shape, step)
    r = ref.astype(np.int64)
    cur_window = cur[step : step + h, step : step + w].astype(np.int64)
    span = max(int(r.max()), int(cur_window.max())) - min(int(r.min()), int(cur_window.min()))
    check_fixed_range(span, h * w, step)
    gx = r[step : step + h, :w] - r[step : step + h, 2 * step :]
    gy = r[:h, step : step + w] - r[2 * step :, step : step + w]
    dt = cur_window - r[step : step + h, step : step + w]
    return fixed_from_coefficients(
        int(np.sum(gx * gx)),
        int(np.sum(gx * gy)),
        int(np.sum(dt * gx)),
        int(np.sum(gy * gy)),
        int(np.sum(dt * gy)),
        dref=step,
        current_flat=bool(cur_window.min() == cur_window.max()),
        aperture_k=aperture_k,
    )


def estimate_flow_fixed_shifted(reference: np.ndarray, current: np.ndarray, dref: int,
                                shift: tuple[int, int], aperture_k: int) -> FixedFlow:
    """The paper's method in integers with the reference read ``shift = (kx, ky)`` whole pixels
    displaced (what the predictive tracking law measures around); the result (1/256 px) is the
    shift plus the remainder it measures.

    For each window centre ``(r, c)`` of the current frame the reference pixel is ``(r - ky,
    c - kx)``: ``A..E`` are the sums of eqs. 10-14 with ``f0`` that displaced reference, over
    the centres whose displaced reference neighbourhood and current pixel lie in the frames
    (the 16x16 window, less ``|kx|`` columns and ``|ky|`` rows). ``(0, 0)`` gives exactly
    ``estimate_flow_fixed``. Integers only (int64 sums), as a C port does it with index offsets.
    """
    kx, ky = shift
    height, width = reference.shape
    ref = reference.astype(np.int64)
    cur = current.astype(np.int64)
    rows = range(max(dref + ky, 0), min(height - dref + ky, height))
    cols = range(max(dref + kx, 0), min(width - dref + kx, width))
    if len(rows) < 1 or len(cols) < 1:
        return FixedFlow(0, 0, False, "shift leaves no window", 0, 0, 0, 0, 0, 0)
    r0, r1, c0, c1 = rows.start, rows.stop, cols.start, cols.stop
    centre = ref[r0 - ky:r1 - ky, c0 - kx:c1 - kx]
    gx = ref[r0 - ky:r1 - ky, c0 - kx - dref:c1 - kx - dref] - ref[
        r0 - ky:r1 - ky, c0 - kx + dref:c1 - kx + dref]
    gy = ref[r0 - ky - dref:r1 - ky - dref, c0 - kx:c1 - kx] - ref[
        r0 - ky + dref:r1 - ky + dref, c0 - kx:c1 - kx]
    window = cur[r0:r1, c0:c1]
    dt = window - centre
    span = max(int(ref.max()), int(window.max())) - min(int(ref.min()), int(window.min()))
    check_fixed_range(span, window.size, dref)
    solved = fixed_from_coefficients(
        int(np.sum(gx * gx)), int(np.sum(gx * gy)), int(np.sum(dt * gx)),
        int(np.sum(gy * gy)), int(np.sum(dt * gy)), dref=dref,
        current_flat=bool(window.min() == window.max()), aperture_k=aperture_k)
    if not solved.valid:
        return solved
    return FixedFlow(solved.dx_q + kx * FIXED_SCALE, solved.dy_q + ky * FIXED_SCALE, True, None,
                     solved.a, solved.b, solved.c, solved.d, solved.e, solved.det)
