"""The numbers behind the live plots: sample rows, min/max decimation and axis ranges that
keep still (numpy, no Qt; GUI thread)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from eyes_of_gui.protocol.messages import Attitude, FlowReport, FlowValid

# Flow buffer columns: time, then (dx, dy) for left, right, fused. Invalid values are NaN so the
# curve shows a gap instead of a fake zero.
T, LDX, LDY, RDX, RDY, FDX, FDY = range(7)
PITCH, ROLL, YAW = 1, 2, 3

EDGE_MARGIN = 0.05
"""Data closer than this fraction of the range to an edge refits the range (the trajectory's
current point must not sit on the border)."""
HEADROOM = 0.75
"""A refitted range is this many times the data's span on each side of its centre: the data
fills two thirds of it, so a value that drifts (the yaw while tracking) seldom refits the axes,
and each refit redraws them."""

MAX_POINTS = 800
"""Points per curve handed to pyqtgraph: about two per horizontal screen pixel of a plot."""


def decimate(t: np.ndarray, values: np.ndarray, max_points: int = MAX_POINTS):
    """Min/max ("peak") decimation of a time series, so every spike stays visible.

    ``t`` is (n,), ``values`` (n, k). With more than ``max_points`` rows, rows are grouped in
    equal bins (the oldest partial bin dropped) and each bin becomes two points, its minimum
    and its maximum (NaN ignored, all-NaN bins stay NaN: gaps survive). Returns ``(t, values)``
    with at most ``max_points`` rows.
    """
    n = t.shape[0]
    if n <= max_points:
        return t, values
    size = -(-n // (max_points // 2))
    bins = n // size
    start = n - bins * size
    tb = t[start:].reshape(bins, size)
    vb = values[start:].reshape(bins, size, values.shape[1])
    t_out = np.repeat(tb[:, [0, -1]].mean(axis=1), 2)
    lo = np.fmin.reduce(vb, axis=1)
    hi = np.fmax.reduce(vb, axis=1)
    v_out = np.empty((2 * bins, values.shape[1]))
    v_out[0::2] = lo
    v_out[1::2] = hi
    return t_out, v_out


class RangeKeeper:
    """An axis range with hysteresis, so most redraws leave the axes alone.

    pyqtgraph's own autorange rescans every curve and re-lays the axes on each ``setData``,
    which costs as much as drawing the curves. This range grows at once when data comes within
    ``EDGE_MARGIN`` of an edge and shrinks only when the data fills less than a third of it.
    """

    def __init__(self, min_span: float) -> None:
        self.min_span = min_span
        self.range: tuple[float, float] | None = None

    def fit(self, values: np.ndarray) -> tuple[float, float] | None:
        """The new range for ``values`` (NaN ignored), or None when the current one is fine."""
        finite = values[np.isfinite(values)]
        if finite.size == 0:
            return None
        lo, hi = float(finite.min()), float(finite.max())
        span = max(hi - lo, self.min_span)
        if self.range is not None:
            r_lo, r_hi = self.range
            margin = EDGE_MARGIN * (r_hi - r_lo)
            if r_lo + margin <= lo and hi <= r_hi - margin and span * 3.0 >= r_hi - r_lo:
                return None
        centre, half = (lo + hi) / 2.0, span * HEADROOM
        self.range = (centre - half, centre + half)
        return self.range

    def reset(self) -> None:
        self.range = None


def flow_rows(reports: Iterable[FlowReport]) -> np.ndarray:
    """(n, 7) array: device time (s) and left, right, fused dx, dy (px, NaN when invalid)."""
    rows = []
    for r in reports:
        v = r.valid_flags
        nan = float("nan")
        lv = bool(v & FlowValid.LEFT_VALID)
        rv = bool(v & FlowValid.RIGHT_VALID)
        fv = bool(v & FlowValid.FUSED_VALID)
        rows.append(
            (
                r.t_us * 1e-6,
                r.left_dx if lv else nan, r.left_dy if lv else nan,
                r.right_dx if rv else nan, r.right_dy if rv else nan,
                r.fused_dx if fv else nan, r.fused_dy if fv else nan,
            )
        )
    return np.array(rows, dtype=np.float64).reshape(-1, 7)


def attitude_rows(attitudes: Iterable[Attitude]) -> np.ndarray:
    """(n, 4) array: device time (s), pitch, roll, yaw (deg)."""
    rows = [(a.t_us * 1e-6, a.pitch_deg, a.roll_deg, a.yaw_deg) for a in attitudes]
    return np.array(rows, dtype=np.float64).reshape(-1, 4)
