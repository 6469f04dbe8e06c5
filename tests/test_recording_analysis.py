"""Offline analysis: the flow recomputed from recorded frames against what the device reported."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from eyes_of_gui.flow.estimate import estimate_flow
from eyes_of_gui.protocol.messages import FLOW_SCALE, FlowReport, FlowValid, StereoFrame
from eyes_of_gui.recording import synthetic
from eyes_of_gui.recording.flow_comparison import COMPONENTS, analyse

HALF_STEP_PX = 0.5 / FLOW_SCALE


def _q(value_px: float) -> int:
    return round(value_px * FLOW_SCALE)


def _device_items(reference: str, *, dref: int = 1, drop_frames: tuple[int, ...] = ()):
    """A synthetic session whose FLOW reports are what a device computing with the paper's
    method against ``reference`` frames would send (rounded to 1/256 px)."""
    frames: dict[int, StereoFrame] = {}
    fixed: StereoFrame | None = None
    out = []
    for item in synthetic.session(5.0, seed=4):
        message = item.message
        if isinstance(message, StereoFrame):
            frames[message.frame_id] = message
            if message.frame_id in drop_frames:
                continue
        elif isinstance(message, FlowReport):
            current = frames[message.frame_id]
            if reference == "previous":
                ref = frames[message.frame_id - 1]
            else:
                fixed = fixed or frames[message.frame_id - 1]
                ref = fixed
            left = estimate_flow(ref.left.pixels, current.left.pixels, dref)
            right = estimate_flow(ref.right.pixels, current.right.pixels, dref)
            flags = FlowValid.REFERENCE_SET
            flags |= FlowValid.LEFT_VALID if left.valid else 0
            flags |= FlowValid.RIGHT_VALID if right.valid else 0
            flags |= FlowValid.FUSED_VALID if left.valid or right.valid else 0
            message = FlowReport(
                message.frame_id, message.t_us, _q(left.dx), _q(left.dy), _q(right.dx),
                _q(right.dy), _q((left.dx + right.dx) / 2), _q((left.dy + right.dy) / 2),
                _q(left.dy - right.dy), int(flags), 0, 0, 0, 0,
            )
        out.append(item if message is item.message else dataclasses.replace(item, message=message))
    return out


def _write(tmp_path, name, items):
    path = tmp_path / name
    synthetic.write_session(path, items, max_chunk_bytes=400)
    return path


def test_recomputed_flow_matches_a_device_using_the_same_algorithm(tmp_path):
    path = _write(tmp_path, "previous.eofrec", _device_items("previous"))
    result = analyse(path, reference="previous")
    assert len(result) > 15
    assert set(result.columns["status"].tolist()) == {"ok"}
    for stats in result.stats:
        assert stats.count == len(result), stats.name
        assert stats.max_abs_px <= HALF_STEP_PX + 1e-12, stats.name
        assert stats.within_tolerance == 1.0
    assert result.validity_disagreements == 0
    ids = result.columns["frame_id"]
    assert np.array_equal(result.columns["reference_frame_id"], ids - 1)
    assert "fused_dx" in result.summary_text()
    assert result.table_text(3).count("\n") == 4


def test_fixed_reference_mode_matches_a_fixed_reference_device(tmp_path):
    path = _write(tmp_path, "fixed.eofrec", _device_items("fixed"))
    fixed = analyse(path)
    assert fixed.reference == "fixed"
    assert all(s.max_abs_px <= HALF_STEP_PX + 1e-12 for s in fixed.stats)
    assert len(set(fixed.columns["reference_frame_id"].tolist())) == 1
    previous = analyse(path, reference="previous")
    fused = next(s for s in previous.stats if s.name == "fused_dx")
    assert fused.max_abs_px > 0.2


def test_other_methods_and_dref_show_their_differences(tmp_path):
    path = _write(tmp_path, "dref.eofrec", _device_items("fixed"))
    refined = analyse(path, method="refined")
    paper_dref2 = analyse(path, dref=2)
    for result in (refined, paper_dref2):
        assert len(result) == len(analyse(path))
        assert any(s.max_abs_px > HALF_STEP_PX for s in result.stats)
    assert refined.method == "refined" and paper_dref2.dref == 2
    with pytest.raises(ValueError, match="method"):
        analyse(path, method="lucas-kanade")
    with pytest.raises(ValueError, match="reference"):
        analyse(path, reference="first")


def test_reports_without_their_frames_are_kept_as_no_frames(tmp_path):
    items = _device_items("previous", drop_frames=(8, 12))
    result = analyse(_write(tmp_path, "gaps.eofrec", items), reference="previous")
    status = dict(zip(result.columns["frame_id"].tolist(), result.columns["status"].tolist(),
                      strict=True))
    assert status[8] == "no frames" and status[9] == "no frames" and status[13] == "no frames"
    assert status[10] == "ok"
    row = result.columns["frame_id"].tolist().index(8)
    assert math.isnan(result.columns["pc_fused_dx"][row])
    assert math.isnan(result.columns["diff_fused_dx"][row])
    assert not math.isnan(result.columns["device_fused_dx"][row])
    ok = result.columns["status"] == "ok"
    assert all(s.count == int(ok.sum()) for s in result.stats)


def test_comparison_csv_has_every_row_and_units(tmp_path):
    path = _write(tmp_path, "csv.eofrec", _device_items("fixed"))
    result = analyse(path)
    out = tmp_path / "comparison.csv"
    result.write_csv(out)
    lines = out.read_text().splitlines()
    header = lines[0].split(",")
    assert len(lines) == len(result) + 1
    assert "diff_fused_dx_px" in header and "pc_left_valid" in header
    assert all(f"device_{c}_px" in header for c in COMPONENTS)


def test_a_reference_frame_that_was_not_recorded_leaves_the_run_unanalysed(tmp_path):
    items = _device_items("fixed")
    first = next(i.message.frame_id for i in items if isinstance(i.message, FlowReport))
    result = analyse(_write(tmp_path, "noref.eofrec", _device_items("fixed",
                                                                   drop_frames=(first - 1,))))
    assert set(result.columns["status"].tolist()) == {"no frames"}
    assert all(s.count == 0 for s in result.stats)
    assert "no frames" in result.table_text(2)


def test_fixed_point_method_rounds_like_the_wire(tmp_path):
    path = _write(tmp_path, "fx.eofrec", _device_items("fixed"))
    result = analyse(path, method="fixed")
    pc = result.columns["pc_fused_dx"]
    assert np.array_equal(pc * FLOW_SCALE, np.rint(pc * FLOW_SCALE))
    assert all(s.max_abs_px <= 3 / FLOW_SCALE for s in result.stats)
