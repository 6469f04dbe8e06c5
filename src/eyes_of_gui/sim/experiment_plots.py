"""PNG plots of the emulator's experiments, drawn with matplotlib's Agg backend (no Qt, no display).

One figure per experiment, 1200 px wide with a 480 px row per panel: the curves of its series,
the paper's reference values as dashed lines, titles and axis labels with their units. Each
plot is a ``Figure`` with an Agg canvas of its own, not pyplot, so drawing needs no GUI
backend and leaves no global state behind; any thread. The experiment command imports this
module only when it draws (importing matplotlib takes longer than starting the emulator).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.experiment_result import ExperimentResult
from eyes_of_gui.sim.experiments import PAPER_FRAME_MS, tracked_error_limit_deg

logger = logging.getLogger(__name__)

WIDTH_PX = 1200
ROW_HEIGHT_PX = 480
DPI = 100
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _panel(axes: Axes, title: str, x_label: str, y_label: str) -> Axes:
    axes.set_title(title)
    axes.set_xlabel(x_label)
    axes.set_ylabel(y_label)
    axes.grid(True, alpha=0.3)
    return axes


def _step(figure: Figure, result: ExperimentResult) -> None:
    cols = result.series["response"].columns
    plot = _panel(figure.subplots(), "Unit step response (IMU attitude, 10 ms samples)",
                  "time after the step (s)", "response / step")
    for index, axis in enumerate(("pitch", "roll", "yaw")):
        tau = result.figure(f"{axis} time constant").value
        plot.plot(cols["t_s"], cols[f"{axis}_response"], color=COLOURS[index], linewidth=2,
                  label=f"{axis} (tau {tau:.0f} ms)")
        plot.plot(cols["t_s"], cols[f"{axis}_fit"], color=COLOURS[index], linewidth=1,
                  linestyle="--")
    plot.legend(loc="lower right")  # the responses settle near the top


def _rhombus(figure: Figure, result: ExperimentResult) -> None:
    cols = result.series["trace"].columns
    path_axes, trace_axes = figure.subplots(2, 1)
    path = _panel(path_axes, "Flow against the first frame (fused dx, dy)", "dx (px)", "dy (px)")
    path.plot(cols["dx_px"], cols["dy_px"], color=COLOURS[0], linewidth=1, marker="o",
              markersize=3, label="measured")
    path.plot(cols["dx_lowpass_px"], cols["dy_lowpass_px"], color=COLOURS[1], linewidth=2,
              label="low-pass")
    path.plot(cols["expected_dx_px"], cols["expected_dy_px"], color=COLOURS[2], linewidth=2,
              linestyle="--", label="platform path / (FOV / width)")
    path.set_aspect("equal", adjustable="datalim")
    path.legend(loc="upper right")
    trace = _panel(trace_axes, "The same against time", "time (s)", "flow (px)")
    for index, axis in enumerate(("dx", "dy")):
        colour = COLOURS[index]
        trace.plot(cols["t_s"], cols[f"{axis}_px"], color=colour, linewidth=1, label=axis)
        trace.plot(cols["t_s"], cols[f"{axis}_lowpass_px"], color=colour, linewidth=2.5)
        trace.plot(cols["t_s"], cols[f"expected_{axis}_px"], color=colour, linewidth=1,
                   linestyle="--")
    trace.legend(loc="upper right")


def _timing(figure: Figure, result: ExperimentResult) -> None:
    frames = result.series["frames"].columns
    if "latency" not in result.series:  # the board twin: the frame timing only
        acq_axes, latency_axes = figure.subplots(1, 1), None
    else:
        acq_axes, latency_axes = figure.subplots(2, 1)
    acq = _panel(acq_axes, "Frame acquisition time (STEREO_FRAME end - start; paper "
                 f"{PAPER_FRAME_MS:g} ms)", "frame", "time (ms)")
    acquisition_ms = np.round((frames["t_end_s"] - frames["t_start_s"]) * 1e6) / 1e3
    acq.plot(frames["frame_id"], acquisition_ms, linestyle="none", marker="o", markersize=4,
             color=COLOURS[0])
    acq.axhline(PAPER_FRAME_MS, color=COLOURS[1], linestyle="--")
    acq.set_ylim(200.0, 220.0)
    if latency_axes is None:
        return
    lat = result.series["latency"].columns
    plot = _panel(latency_axes, "Tracked step of a light source, paper profile (paper latency "
                  "450 ms; vertical: the mean latency over event phases)",
                  "time after the event (s)", "angle (deg)")
    plot.plot(lat["t_from_event_s"], lat["target_deg"], color=COLOURS[1], linewidth=2,
              linestyle="--", label="target")
    plot.plot(lat["t_from_event_s"], lat["yaw_deg"], color=COLOURS[0], linewidth=2,
              label="yaw (IMU)")
    latency_s = result.figure("end-to-end latency (paper, light source)").value / 1000
    plot.axvline(latency_s, color=COLOURS[2], linewidth=1)
    plot.legend(loc="lower right")


def _track(figure: Figure, result: ExperimentResult) -> None:
    walk_axes, scenes_axes, sweep_axes = figure.subplots(3, 1)
    walk = _panel(walk_axes, "A person crossing at 1.4 m/s, 1.5 m away, plain wall",
                  "time after the person starts (s)", "angle (deg)")
    first = True
    for index, key in enumerate(k for k in result.series if k.startswith("error_")):
        cols = result.series[key].columns
        if first:
            walk.plot(cols["t_s"], cols["target_deg"], color=COLOURS[1], linewidth=2,
                      linestyle="--", label="person")
            first = False
        law, method = key.removeprefix("error_").split("_")
        walk.plot(cols["t_s"], cols["yaw_deg"], color=COLOURS[(index * 2) % 6], linewidth=2,
                  label=f"heading, {law} law, {method}")
        walk.plot(cols["t_s"], cols["error_deg"], color=COLOURS[(index * 2) % 6], linewidth=1,
                  linestyle=":", label=f"error, {law} law, {method}")
    walk.set_ylim(-90, 90)
    walk.legend(loc="upper left", fontsize=8)
    runs = result.runs.columns if result.runs is not None else {}
    scenes = _panel(scenes_axes, "Each walk: RMS (bar) and largest (dot) error, start to finish",
                    "scene, law and flow", "error (deg)")
    walks = [i for i, name in enumerate(runs.get("scene", [])) if name != "constant"]
    labels = [f"{runs['scene'][i]}, {runs['control'][i]}/{runs['method'][i]}" for i in walks]
    positions = np.arange(len(walks))
    scenes.bar(positions, [runs["rms_error_deg"][i] for i in walks], color=COLOURS[0])
    scenes.plot(positions, [runs["max_error_deg"][i] for i in walks], linestyle="none",
                marker="o", color=COLOURS[1])
    scenes.set_xticks(positions, labels, fontsize=6, rotation=90)
    limit_deg = tracked_error_limit_deg(EmulatorConfig.from_query(result.config))
    scenes.axhline(limit_deg / 2, color=COLOURS[2], linewidth=1, linestyle="--")
    scenes.set_yscale("log")
    sweep = result.series["sweep"].columns
    worst = _panel(sweep_axes, "Largest error after the first second, against the target's "
                   "constant speed (dashed: 2 px)", "angular speed (deg/s)",
                   "largest error (deg)")
    for index, key in enumerate(k for k in sweep if k != "speed_dps"):
        worst.plot(sweep["speed_dps"], sweep[key], color=COLOURS[index], linewidth=2,
                   marker="o", markersize=4, label=key.split("(")[-1].rstrip(")"))
    worst.axhline(limit_deg, color=COLOURS[4], linewidth=1, linestyle="--")
    worst.set_yscale("log")
    worst.legend(loc="upper left", fontsize=8)


DRAWERS: dict[str, Callable[[Figure, ExperimentResult], None]] = {
    "step": _step, "rhombus": _rhombus, "timing": _timing, "track": _track,
}


def save_png(result: ExperimentResult, path: Path) -> Path:
    """Draw ``result`` and write it as a PNG at ``path``; returns the path."""
    rows = {"step": 1, "track": 4}.get(result.name, 2)
    figure = Figure(figsize=(WIDTH_PX / DPI, rows * ROW_HEIGHT_PX / DPI), dpi=DPI,
                    layout="constrained")
    FigureCanvasAgg(figure)
    DRAWERS[result.name](figure, result)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, format="png")
    logger.info("plot written to %s", path)
    return path
