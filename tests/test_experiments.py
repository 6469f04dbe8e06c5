"""The paper's results reproduced by the emulator, within stated tolerances; the CLI's files."""

from __future__ import annotations

import csv
import functools
import subprocess
import sys

import pytest
from PIL import Image

from eyes_of_gui.sim import experiment_plots, experiments
from eyes_of_gui.sim.__main__ import main
from eyes_of_gui.sim.experiments import ExperimentResult


@functools.cache
def _result(name: str) -> ExperimentResult:
    return experiments.run(name, seed=1, quick=True)


def test_step_time_constants_match_fig_14():
    result = _result("step")
    yaw = result.figure("yaw time constant")
    assert yaw.paper == 154.0
    assert yaw.within_tolerance
    assert yaw.value == pytest.approx(154.0, rel=0.05)
    pitch = result.figure("pitch time constant").value
    roll = result.figure("roll time constant").value
    assert pitch == pytest.approx(roll, rel=0.1)
    assert yaw.value > max(pitch, roll)
    for axis in ("pitch", "roll", "yaw"):
        assert result.figure(f"{axis} overshoot").value < 8.0
        # MOVE with the RC speed limit off: the set-point jumps on the next 20 ms RC frame.
        assert 0.0 <= result.figure(f"{axis} step applied after").value <= 20.0


def test_frame_time_rate_and_latency_match_table_one_and_two():
    result = _result("timing")
    frame = result.figure("frame acquisition time")
    rate = result.figure("frame rate")
    assert frame.value == pytest.approx(211.3, rel=0.01) and frame.within_tolerance
    assert rate.value == pytest.approx(4.732, rel=0.01) and rate.within_tolerance
    latency = result.figure("end-to-end latency (paper, light source)")
    assert latency.paper == 450.0 and latency.tolerance == 0.05
    # Four phases in the quick run; the full run's sixteen give 452 ms.
    assert latency.value == pytest.approx(450.0, rel=0.1)
    assert result.figure("flow available after the event").value < 211.3
    phases = result.series["phases"].columns
    assert len(phases["phase"]) == 4


def test_rhombus_flow_follows_the_path_and_returns_to_zero():
    result = _result("rhombus")
    assert result.figure("correlation with the rhombus").value > 0.9
    assert result.figure("flow at the end").value < 0.15
    # The equidistant lens: the flow reads the rotation at FOV/width, a few per cent short.
    assert 0.9 < result.figure("dx gain vs FOV/width").value < 1.05
    assert 0.9 < result.figure("dy gain vs FOV/width").value < 1.05
    assert 0.0 < result.figure("rms around the low-pass").value < 0.1
    trace = result.series["trace"].columns
    assert len(trace["t_s"]) >= 25


def test_the_predictive_law_tracks_faster_targets_and_the_walker_than_the_papers():
    result = _result("track")
    paper = result.figure("fastest tracked, paper law, paper flow").value
    predictive = result.figure("fastest tracked, predictive law, paper flow").value
    refined = result.figure("fastest tracked, predictive law, refined flow").value
    assert predictive > paper
    assert refined >= 60.0
    pixel_deg = 100.0 / 18
    assert result.figure("wall walk RMS error, predictive law, paper flow").value < pixel_deg
    assert result.figure("wall walk RMS error, paper law, paper flow").value > pixel_deg
    assert result.figure("tracked 4 deg step overshoot, predictive law, paper flow").value < 10.0
    assert result.figure("tracked 4 deg step settling, predictive law, paper flow").value < 1000.0
    # The default profile: the predictive law on the moving region.
    region = result.figure("fastest tracked, predictive law, moving region").value
    assert region >= 60.0
    assert result.figure("wall walk RMS error, predictive law, moving region").value < pixel_deg
    paper_best = max(paper, result.figure("fastest tracked, paper law, refined flow").value)
    assert result.summary_table().splitlines()[-1] == (
        f"fastest tracked: {paper_best:g} deg/s (paper), {max(predictive, refined, region):g} "
        "deg/s (predictive)")
    runs = result.runs.columns
    assert set(runs["control"]) == {"paper", "predictive"}
    assert set(runs["method"]) == {"paper", "refined", "region"}


def test_results_write_csv_and_summaries(tmp_path):
    result = _result("timing")
    files = result.write_csv(tmp_path / "new" / "dir")
    names = {p.name for p in files}
    assert names == {"timing_summary.csv", "timing_frames.csv", "timing_latency.csv",
                     "timing_phases.csv"}
    with (tmp_path / "new" / "dir" / "timing_summary.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {r["quantity"] for r in rows} >= {"frame acquisition time", "frame rate"}
    table = result.summary_table()
    assert "211.3" in table and "4.732" in table and "450" in table


def test_every_experiment_is_drawn_as_a_png(tmp_path):
    for name in experiments.NAMES:
        path = experiment_plots.save_png(_result(name), tmp_path / f"{name}.png")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert path.stat().st_size > 10_000
        rows = {"step": 1, "track": 4}.get(name, 2)
        with Image.open(path) as image:
            assert image.size == (1200, 480 * rows)


def test_track_writes_one_row_per_run_with_the_issues_columns(tmp_path):
    result = _result("track")
    files = {p.name for p in result.write_csv(tmp_path)}
    assert {"track_summary.csv", "track_figures.csv", "track_sweep.csv"} <= files
    with (tmp_path / "track_summary.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert set(rows[0]) >= {"scene", "control", "method", "speed_deg_s", "max_error_deg",
                            "rms_error_deg", "tracked"}
    assert {r["tracked"] for r in rows} == {"true", "false"}
    wall = [r for r in rows if r["scene"] == "wall"]
    assert len(wall) == len(experiments.PROFILES)
    assert float(wall[0]["speed_deg_s"]) == pytest.approx(53.5, abs=0.1)


def test_experiment_command_writes_files_and_prints_the_comparison(tmp_path):
    out = tmp_path / "results"
    done = subprocess.run(
        [sys.executable, "-m", "eyes_of_gui.sim", "experiment", "step", "--out", str(out),
         "--quick", "--check"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "yaw time constant" in done.stdout and "154" in done.stdout
    with Image.open(out / "step.png") as image:
        assert image.format == "PNG" and image.size == (1200, 480)
    assert (out / "step_summary.csv").exists()
    assert (out / "step_response.csv").exists()


def test_an_unwritable_output_folder_is_refused_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    assert main(["experiment", "step", "--out", str(blocker / "results")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"eyes-of-emulator: cannot write results to {blocker}")
