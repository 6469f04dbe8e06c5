"""First-order fit of a gimbal step response, as in the paper's Fig. 14 (numpy only, no Qt).

The paper characterises each motor by the time constant of a first-order model fitted to the
IMU's 10 ms attitude samples after a unit step. One fit serves both the emulator's ``step``
experiment and the app's PID-panel step test, so the two report the same number for the same
response. Pure arithmetic, run on the caller's thread.

When the level before the step is known, pass it as ``y0``: fitting it as well lets the
S-shaped start of a critically damped response pull it down, which shortens tau by about 15 %.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class StepFit:
    """y(t) = y0 + amplitude * (1 - exp(-(t - t0_s) / tau_s)) for t >= t0_s, else y0."""

    tau_s: float
    y0: float
    amplitude: float
    t0_s: float
    rms_error: float

    def evaluate(self, t_s: np.ndarray) -> np.ndarray:
        elapsed = np.clip(np.asarray(t_s, dtype=np.float64) - self.t0_s, 0.0, None)
        return self.y0 + self.amplitude * (1.0 - np.exp(-elapsed / self.tau_s))


def _solve(
    t_s: np.ndarray, y: np.ndarray, t0_s: float, tau_s: float, y0: float | None
) -> tuple[float, float, float]:
    """Best y0 (unless given) and amplitude for a given tau (linear least squares), and the
    residual SSE."""
    basis = 1.0 - np.exp(-np.clip(t_s - t0_s, 0.0, None) / tau_s)
    if y0 is not None:
        shifted = y - y0
        amplitude = float(basis @ shifted) / max(float(basis @ basis), 1e-300)
        residual = shifted - amplitude * basis
        return y0, amplitude, float(residual @ residual)
    design = np.column_stack((np.ones_like(basis), basis))
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    residual = y - design @ coef
    return float(coef[0]), float(coef[1]), float(residual @ residual)


def fit_first_order(
    t_s: np.ndarray,
    y: np.ndarray,
    t0_s: float,
    *,
    tau_min_s: float = 0.005,
    tau_max_s: float = 5.0,
    t0_search_s: tuple[float, float] | None = None,
    y0: float | None = None,
) -> StepFit | None:
    """Fit a first-order step response starting at ``t0_s``.

    ``t_s`` and ``y`` are 1-D arrays of the same length (seconds, any unit for y). With
    ``t0_search_s = (before, after)`` the start is also fitted, within ``t0_s - before`` ..
    ``t0_s + after``: the host only knows roughly when the device applied the step. ``y0`` is
    the level before the step when it is known (else fitted too). Returns None
    when there are too few samples after the step or the response does not move, since a time
    constant of a flat line would be noise.
    """
    if t0_search_s is not None:
        before, after = t0_search_s
        fits = [
            fit_first_order(t_s, y, float(t0), tau_min_s=tau_min_s, tau_max_s=tau_max_s, y0=y0)
            for t0 in np.linspace(t0_s - before, t0_s + after, 25)
        ]
        found = [f for f in fits if f is not None]
        return min(found, key=lambda f: f.rms_error) if found else None
    t_s = np.asarray(t_s, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if t_s.shape != y.shape or t_s.ndim != 1:
        raise ValueError("t_s and y must be 1-D arrays of the same length")
    if int(np.count_nonzero(t_s > t0_s)) < 4:
        return None
    if np.ptp(y) <= 1e-9:
        return None
    log_taus = np.linspace(np.log(tau_min_s), np.log(tau_max_s), 60)
    errors = [_solve(t_s, y, t0_s, float(np.exp(lt)), y0)[2] for lt in log_taus]
    best = int(np.argmin(errors))
    lo = log_taus[max(best - 1, 0)]
    hi = log_taus[min(best + 1, len(log_taus) - 1)]
    for _ in range(40):
        a = hi - _GOLDEN * (hi - lo)
        b = lo + _GOLDEN * (hi - lo)
        sse_a = _solve(t_s, y, t0_s, float(np.exp(a)), y0)[2]
        if sse_a < _solve(t_s, y, t0_s, float(np.exp(b)), y0)[2]:
            hi = b
        else:
            lo = a
    tau_s = float(np.exp((lo + hi) / 2.0))
    fitted_y0, amplitude, sse = _solve(t_s, y, t0_s, tau_s, y0)
    if abs(amplitude) <= 1e-9:
        return None
    return StepFit(
        tau_s=tau_s, y0=fitted_y0, amplitude=amplitude, t0_s=float(t0_s),
        rms_error=float(np.sqrt(sse / len(y))),
    )
