"""The paper's flow accumulated pixel by pixel while the sensor is read out (paper Fig. 6).

As each pixel of the new frame arrives (row-major), every window pixel whose neighbourhood is
now complete gets its partial sum added to A..E: centre ``(r, c)`` when pixel ``(r + dref, c)``
arrives, the first one after ``pixels_before_first_sum = 2 * dref * W + dref`` pixels (37 for
18x18). The schedule is the firmware's, so the emulator reproduces its timing; the final sums
are those of ``estimate_flow`` and ``estimate_flow_fixed``, so integer frames give identical
results (float frames agree to rounding). docs/flow.md, "Readout pipeline", has the details.

The firmware core's accumulator (``firmware/core/src/flow.c``) is held to it bit for bit.
Not thread-safe: one instance belongs to the thread that pushes the pixels.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from eyes_of_gui.flow import degeneracy
from eyes_of_gui.flow._validate import check_dref, check_frame, window_shape
from eyes_of_gui.flow.estimate import flow_from_coefficients
from eyes_of_gui.flow.fixed import FixedFlow, check_fixed_range, fixed_from_coefficients
from eyes_of_gui.flow.result import FlowEstimate

__all__ = ["StreamingFlow"]


class StreamingFlow:
    """Accumulates A..E for one ``(H, W)`` reference while the current frame is pushed in.

    ``push`` one pixel value at a time in readout order; once ``complete``, ``result()`` gives
    the float ``FlowEstimate`` and ``fixed_result()`` the integer ``FixedFlow`` (integer pixels
    only). ``reset()`` starts the next frame, optionally against a new reference.
    """

    def __init__(self, reference: np.ndarray, dref: int = 1) -> None:
        self._dref = check_dref(dref)
        self._set_reference(reference)
        self.reset()

    def _set_reference(self, reference: np.ndarray) -> None:
        ref = check_frame(reference, "reference", self._dref)
        step = self._dref
        height, width = ref.shape
        h, w = window_shape(ref.shape, step)
        self._shape = (height, width)
        self._n_window = h * w
        self._integer_reference = ref.dtype.kind in "ui"
        if self._integer_reference:
            values = ref.astype(np.int64)
            self._ref_min, self._ref_max = int(values.min()), int(values.max())
        else:
            values = ref.astype(np.float64)
            self._ref_min = self._ref_max = 0
        self._floor = degeneracy.uniform_floor(ref, self._n_window)
        gx = np.zeros((height, width), values.dtype)
        gy = np.zeros((height, width), values.dtype)
        rows = slice(step, step + h)
        cols = slice(step, step + w)
        gx[rows, cols] = values[rows, :w] - values[rows, 2 * step :]
        gy[rows, cols] = values[:h, cols] - values[2 * step :, cols]
        self._gx_array = gx.ravel()
        self._gy_array = gy.ravel()
        self._f0_array = values.ravel()
        self._gx = self._gx_array.tolist()
        self._gy = self._gy_array.tolist()
        self._f0 = self._f0_array.tolist()
        # For each readout index, the flat index of the centre whose neighbourhood it completes.
        completes = np.full(height * width, -1, np.int64)
        centres = (np.arange(h)[:, None] + step) * width + (np.arange(w)[None, :] + step)
        completes[centres.ravel() + step * width] = centres.ravel()
        self._completes_array = completes
        self._completes = completes.tolist()
        self._window = np.zeros((height, width), bool)
        self._window[step : step + h, step : step + w] = True
        self._in_window_array = self._window.ravel()
        self._in_window = self._in_window_array.tolist()

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` of the frames."""
        return self._shape

    @property
    def dref(self) -> int:
        return self._dref

    @property
    def pixels_before_first_sum(self) -> int:
        """Pixels read before the one completing the first neighbourhood (37 for 18x18)."""
        return 2 * self._dref * self._shape[1] + self._dref

    @property
    def partial_sums_total(self) -> int:
        """Partial sums in a complete frame: the window's pixel count (256 for 18x18)."""
        return self._n_window

    @property
    def pixels_read(self) -> int:
        return self._pixels_read

    @property
    def partial_sums_done(self) -> int:
        return self._sums_done

    @property
    def sums(self) -> tuple:
        """A, B, C, D, E accumulated so far (ints for integer frames)."""
        return (self._a, self._b, self._c, self._d, self._e)

    @property
    def complete(self) -> bool:
        return self._pixels_read == len(self._completes)

    def reset(self, reference: np.ndarray | None = None) -> None:
        """Start a new current frame, against ``reference`` if given (same dref)."""
        if reference is not None:
            self._set_reference(reference)
        self._current: list = [0] * len(self._completes)
        self._current_array = np.zeros(len(self._completes), np.float64)
        self._pixels_read = 0
        self._sums_done = 0
        self._a = self._b = self._c = self._d = self._e = 0
        self._cur_min = math.inf
        self._cur_max = -math.inf
        self._integer_current = True

    def push(self, value: int | float) -> None:
        """The next pixel of the current frame, in readout order."""
        index = self._pixels_read
        if index == len(self._completes):
            raise RuntimeError("the frame is complete: call reset() before pushing another pixel")
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"pixel values must be real numbers, got {value!r}")
        if isinstance(value, numbers.Integral):
            value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"pixel {index} of the current frame is not finite: {value}")
            self._integer_current = False
        self._current[index] = value
        self._current_array[index] = value
        if self._in_window[index]:
            self._cur_min = min(self._cur_min, value)
            self._cur_max = max(self._cur_max, value)
        self._pixels_read = index + 1
        centre = self._completes[index]
        if centre >= 0:
            gx = self._gx[centre]
            gy = self._gy[centre]
            dt = self._current[centre] - self._f0[centre]
            self._a += gx * gx
            self._b += gx * gy
            self._c += dt * gx
            self._d += gy * gy
            self._e += dt * gy
            self._sums_done += 1

    def push_many(self, values) -> None:
        """Several pixels at once, same semantics as calling ``push`` for each.

        Vectorised over the chunk (the emulator feeds whole readout bursts): for integer
        pixels the sums are bit-identical to pixel-by-pixel pushes; for float pixels they agree
        to rounding (the summation order differs).
        """
        chunk = np.asarray(values).ravel()
        start = self._pixels_read
        end = start + chunk.size
        total = len(self._completes)
        if end > total:
            raise RuntimeError(
                f"{chunk.size} pixels pushed but only {total - start} remain in the frame: "
                "call reset() first"
            )
        if chunk.size == 0:
            return
        kind = chunk.dtype.kind
        if kind in "ui":
            exact = chunk.astype(np.int64)
            as_float = exact.astype(np.float64)
        elif kind == "f":
            as_float = chunk.astype(np.float64)
            if not np.isfinite(as_float).all():
                bad = start + int(np.flatnonzero(~np.isfinite(as_float))[0])
                raise ValueError(
                    f"pixel {bad} of the current frame is not finite: {as_float[bad - start]}"
                )
            exact = None
            self._integer_current = False
        else:
            raise TypeError(f"pixel values must be real numbers, got an array of {chunk.dtype}")
        self._current[start:end] = (exact if exact is not None else as_float).tolist()
        self._current_array[start:end] = as_float
        windowed = as_float[self._in_window_array[start:end]]
        if windowed.size:
            self._cur_min = min(self._cur_min, windowed.min().item())
            self._cur_max = max(self._cur_max, windowed.max().item())
        self._pixels_read = end
        completes = self._completes_array[start:end]
        centres = completes[completes >= 0]
        if centres.size == 0:
            return
        gx = self._gx_array[centres]
        gy = self._gy_array[centres]
        if self._integer_reference and self._integer_current:
            dt = self._current_array[centres].astype(np.int64) - self._f0_array[centres]
            as_sum = int
        else:
            dt = self._current_array[centres] - self._f0_array[centres]
            as_sum = float
        self._a += as_sum(gx @ gx)
        self._b += as_sum(gx @ gy)
        self._c += as_sum(dt @ gx)
        self._d += as_sum(gy @ gy)
        self._e += as_sum(dt @ gy)
        self._sums_done += centres.size

    def _require_complete(self) -> None:
        if not self.complete:
            raise RuntimeError(
                f"the current frame is incomplete: {self._pixels_read} of "
                f"{len(self._completes)} pixels read"
            )

    def result(self) -> FlowEstimate:
        """The flow of the complete frame, equal to ``estimate_flow(reference, current, dref)``."""
        self._require_complete()
        return flow_from_coefficients(
            float(self._a),
            float(self._b),
            float(self._c),
            float(self._d),
            float(self._e),
            dref=self._dref,
            floor=self._floor,
            current_flat=self._cur_min == self._cur_max,
        )

    def fixed_result(self, aperture_k: int = degeneracy.APERTURE_RATIO_DENOMINATOR) -> FixedFlow:
        """The same in integer arithmetic, equal to ``estimate_flow_fixed``; needs integer
        pixels in both frames."""
        self._require_complete()
        if not (self._integer_reference and self._integer_current):
            raise ValueError("the fixed-point model needs integer pixels in both frames")
        span = max(self._ref_max, int(self._cur_max)) - min(self._ref_min, int(self._cur_min))
        check_fixed_range(span, self._n_window, self._dref)
        return fixed_from_coefficients(
            self._a,
            self._b,
            self._c,
            self._d,
            self._e,
            dref=self._dref,
            current_flat=self._cur_min == self._cur_max,
            aperture_k=aperture_k,
        )
