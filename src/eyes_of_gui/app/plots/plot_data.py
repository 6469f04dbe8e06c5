"""What each live plot shows, as a table: its columns and the rows in its window (numpy, no Qt).

The time plots count back from their own newest sample; a table gives the device's time too,
so what is saved from one plot lines up with another's. Also the values under the time cursor
(``values_at``): the sample nearest a device time.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eyes_of_gui.app.plots.series import FDX, FDY, LDX, LDY, PITCH, RDX, RDY, ROLL, YAW, T


@dataclass(frozen=True)
class PlotColumns:
    """A plot's table: the buffer it reads (``"flow"`` or ``"attitude"``), its columns' names
    (with units) and their columns in that buffer."""

    buffer: str
    names: tuple[str, ...]
    columns: tuple[int, ...]


PLOT_COLUMNS: dict[str, PlotColumns] = {
    "flowDxPlot": PlotColumns("flow", ("left_dx_px", "right_dx_px", "fused_dx_px"),
                              (LDX, RDX, FDX)),
    "flowDyPlot": PlotColumns("flow", ("left_dy_px", "right_dy_px", "fused_dy_px"),
                              (LDY, RDY, FDY)),
    "attitudePlot": PlotColumns("attitude", ("pitch_deg", "roll_deg", "yaw_deg"),
                                (PITCH, ROLL, YAW)),
    "trajectoryPlot": PlotColumns("flow", ("fused_dx_px", "fused_dy_px"), (FDX, FDY)),
}
"""Each live plot's table, by the plot's object name."""


def write_csv(path: str | Path, plot: PlotColumns, rows: np.ndarray) -> int:
    """Write ``rows`` of ``plot``'s buffer as CSV (device time, seconds before the newest, the
    plot's columns); returns the rows written. Raises ``OSError``."""
    newest = rows[-1, T] if rows.shape[0] else 0.0
    with Path(path).open("w", newline="", encoding="utf-8") as out:
        writer = csv.writer(out)
        writer.writerow(("device_time_s", "t_before_newest_s", *plot.names))
        for row in rows:
            writer.writerow((f"{row[T]:.6f}", f"{row[T] - newest:.6f}",
                             *(_number(row[c]) for c in plot.columns)))
    return int(rows.shape[0])


def _number(value: float) -> str:
    return "" if not np.isfinite(value) else f"{value:.6g}"


def values_at(rows: np.ndarray, plot: PlotColumns, t_device_s: float) -> tuple[float, ...] | None:
    """The plot's values of the sample nearest ``t_device_s``, or None without samples."""
    if rows.shape[0] == 0:
        return None
    at = int(np.searchsorted(rows[:, T], t_device_s))
    near = [i for i in (at - 1, at) if 0 <= i < rows.shape[0]]
    best = min(near, key=lambda i: abs(rows[i, T] - t_device_s))
    return (float(rows[best, T]), *(float(rows[best, c]) for c in plot.columns))
