"""Offline analysis: the flow recomputed on the PC from the recorded frames, against the device's.

For every FLOW report whose frames were recorded too, the left and right flow are recomputed
with ``eyes_of_gui.flow`` from the pair of STEREO_FRAMEs the device used (``reference="fixed"``,
the firmware's rule: the frame just before the first report of each unbroken run of reports;
or ``"previous"``: the frame before each report's), fused like the device (``fuse_stereo``)
and compared with what it reported: one row per report, and statistics per component. Method
"paper" or "refined" in float, or "fixed": the device's integer arithmetic, its values rounded
like the wire's (1/256 px, half away from zero), which reproduces a device running FLOW_METHOD 0
to the bit. A report without its frames gets NaN and status "no frames". docs/recording.md,
"Offline analysis", says why.

Streaming over the recording, memory bounded by the number of reports; runs on the calling
thread (the CLI, or a GUI worker thread).
"""

from __future__ import annotations

import collections
import csv
import dataclasses
import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from eyes_of_gui.flow import METHODS, estimate_flow_batch, estimate_flow_fixed, fuse_stereo
from eyes_of_gui.flow.fusion import FlowVector
from eyes_of_gui.protocol.messages import FLOW_SCALE, FlowReport, FlowValid, StereoFrame
from eyes_of_gui.recording.container import RecordingReader
from eyes_of_gui.recording.decode import MessageStream, Progress
from eyes_of_gui.recording.exporting import OutputKind

REFERENCES: tuple[str, ...] = ("fixed", "previous")
ANALYSIS_METHODS: tuple[str, ...] = (*METHODS, "fixed")
COMPONENTS = ("left_dx", "left_dy", "right_dx", "right_dy", "fused_dx", "fused_dy", "rotation")
"""The compared values, all in px (``rotation`` = left dy - right dy)."""
DEFAULT_TOLERANCE_PX = 2.0 / 256
"""Agreement threshold: the device rounds to 1/256 px, so two steps of it."""
FRAMES_KEPT = 64
"""Recent frames kept to pair with reports that arrive after them."""
BATCH_PAIRS = 2048


@dataclasses.dataclass(frozen=True)
class ComponentStats:
    """Differences PC - device of one component, over the rows where both are valid (px)."""

    name: str
    count: int
    mean_px: float
    mean_abs_px: float
    rms_px: float
    max_abs_px: float
    within_tolerance: float


@dataclasses.dataclass(frozen=True)
class FlowComparison:
    """Per-report rows (``columns``, arrays of equal length) and a summary per component.

    Columns: ``frame_id``, ``reference_frame_id`` (int64, -1 when unknown), ``t_rx_s``
    (float64), ``status`` (str: "ok", "no frames"), then for each of ``COMPONENTS``:
    ``device_<c>``, ``pc_<c>``, ``diff_<c>`` (float64 px, NaN where invalid or unknown), and
    ``device_<sensor>_valid``/``pc_<sensor>_valid`` (bool) for left, right and fused.
    """

    method: str
    dref: int
    reference: str
    tolerance_px: float
    columns: dict[str, np.ndarray]
    stats: tuple[ComponentStats, ...]
    validity_disagreements: int

    def __len__(self) -> int:
        return int(self.columns["frame_id"].shape[0])

    def summary_text(self) -> str:
        """The summary as an aligned text table (px)."""
        lines = [
            f"flow recomputed with method={self.method} dref={self.dref} "
            f"reference={self.reference}: {len(self)} reports, "
            f"{int(np.sum(self.columns['status'] == 'ok'))} with frames, "
            f"{self.validity_disagreements} validity disagreements",
            f"{'component':<10} {'n':>6} {'mean':>10} {'mean|d|':>10} {'rms':>10} "
            f"{'max|d|':>10} {'<=tol':>7}",
        ]
        for s in self.stats:
            lines.append(
                f"{s.name:<10} {s.count:>6} {s.mean_px:>10.5f} {s.mean_abs_px:>10.5f} "
                f"{s.rms_px:>10.5f} {s.max_abs_px:>10.5f} {s.within_tolerance:>7.1%}"
            )
        lines.append(f"(differences PC - device in px; tolerance {self.tolerance_px:g} px)")
        return "\n".join(lines)

    def table_text(self, max_rows: int | None = 20) -> str:
        """Per-report rows (fused components) as aligned text; the first ``max_rows``."""
        c = self.columns
        header = (f"{'frame':>7} {'t_rx_s':>9} {'dev fx':>9} {'pc fx':>9} {'d fx':>9} "
                  f"{'dev fy':>9} {'pc fy':>9} {'d fy':>9}  status")
        lines = [header]
        count = len(self) if max_rows is None else min(max_rows, len(self))
        for i in range(count):
            lines.append(
                f"{c['frame_id'][i]:>7} {c['t_rx_s'][i]:>9.3f} "
                f"{c['device_fused_dx'][i]:>9.4f} {c['pc_fused_dx'][i]:>9.4f} "
                f"{c['diff_fused_dx'][i]:>9.4f} {c['device_fused_dy'][i]:>9.4f} "
                f"{c['pc_fused_dy'][i]:>9.4f} {c['diff_fused_dy'][i]:>9.4f}  {c['status'][i]}"
            )
        if count < len(self):
            lines.append(f"... {len(self) - count} more rows (--rows 0 for all, or --out CSV)")
        return "\n".join(lines)

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """All columns, one row per report, header with units (``_px`` columns are px).

        Writes ``path`` directly: ``eyes-of-export --analyse --out`` goes through
        ``exporting.write_output(..., ANALYSIS_CSV, result.write_csv)`` instead.
        """
        names = list(self.columns)
        header = [_csv_name(n) for n in names]
        with Path(path).open("w", newline="", encoding="utf-8") as file:
            writer = csv.writer(file)
            writer.writerow(header)
            arrays = [self.columns[n].tolist() for n in names]
            writer.writerows(zip(*arrays, strict=True))


def _column_names() -> list[str]:
    """Every column of a ``FlowComparison``, in order."""
    names = ["frame_id", "reference_frame_id", "t_rx_s", "status"]
    for name in COMPONENTS:
        names += [f"device_{name}", f"pc_{name}", f"diff_{name}"]
    for side in ("left", "right", "fused"):
        names += [f"device_{side}_valid", f"pc_{side}_valid"]
    return names


def _csv_name(column: str) -> str:
    """A column's name in the CSV: with ``_px`` when its values are px."""
    if column.startswith(("device_", "pc_", "diff_")) and not column.endswith("_valid"):
        return column + "_px"
    return column


CSV_HEADER = ",".join(_csv_name(n) for n in _column_names())
"""The first line of every comparison CSV: how ``--force`` recognises one."""


def analysis_csv_not_ours(path: Path) -> str | None:
    """Why ``path`` is not a comparison CSV written by us; None when it is one."""
    if path.is_symlink() or not path.is_file():
        return "it is not a file"
    try:
        with path.open(newline="", encoding="utf-8") as file:
            first_line = file.readline(len(CSV_HEADER) + 2)
    except (OSError, ValueError):
        return "it is not a text file"
    if first_line.rstrip("\r\n") != CSV_HEADER:
        return "its first line is not the comparison's header"
    return None


ANALYSIS_CSV = OutputKind("analysis", "comparison CSV", analysis_csv_not_ours)


@dataclasses.dataclass
class _Pair:
    report: FlowReport
    t_rx_ns: int
    current: StereoFrame | None
    reference: StereoFrame | None


def _pairs(stream: MessageStream, reference: str) -> Iterator[_Pair]:
    """Each FLOW report with the frames it was computed from (None when not recorded)."""
    frames: collections.OrderedDict[int, StereoFrame] = collections.OrderedDict()
    waiting: collections.OrderedDict[int, tuple[FlowReport, int]] = collections.OrderedDict()
    fixed: StereoFrame | None = None
    last_report_id: int | None = None

    def pair(report: FlowReport, t_rx_ns: int) -> _Pair:
        nonlocal fixed, last_report_id
        current = frames.get(report.frame_id)
        if reference == "previous":
            ref = frames.get(report.frame_id - 1)
        else:
            if last_report_id != report.frame_id - 1:
                # A new run of reports: the frame before its first one is the reference (the
                # device reports no flow for the reference frame itself).
                fixed = frames.get(report.frame_id - 1)
            ref = fixed
        last_report_id = report.frame_id
        return _Pair(report, t_rx_ns, current, ref)

    for item in stream:
        message = item.message
        kind = type(message)
        if kind is StereoFrame:
            frames[message.frame_id] = message
            if len(frames) > FRAMES_KEPT:
                frames.popitem(last=False)
            early = waiting.pop(message.frame_id, None)
            if early is not None:
                yield pair(*early)
        elif kind is FlowReport:
            if message.frame_id in frames or message.frame_id < max(frames, default=-1):
                yield pair(message, item.t_ns)
            else:
                waiting[message.frame_id] = (message, item.t_ns)
                while len(waiting) > FRAMES_KEPT:
                    yield pair(*waiting.popitem(last=False)[1])
    for report, t_rx_ns in waiting.values():
        yield pair(report, t_rx_ns)


def _device_values(report: FlowReport) -> tuple[list[float], tuple[bool, bool, bool]]:
    flags = report.valid_flags
    left = bool(flags & FlowValid.LEFT_VALID)
    right = bool(flags & FlowValid.RIGHT_VALID)
    fused = bool(flags & FlowValid.FUSED_VALID)
    nan = math.nan
    values = [
        report.left_dx if left else nan, report.left_dy if left else nan,
        report.right_dx if right else nan, report.right_dy if right else nan,
        report.fused_dx if fused else nan, report.fused_dy if fused else nan,
        report.rotation if left and right else nan,
    ]
    return values, (left, right, fused)


def analyse(
    recording: str | os.PathLike[str] | RecordingReader,
    *,
    method: str = "paper",
    dref: int = 1,
    reference: str = "fixed",
    tolerance_px: float = DEFAULT_TOLERANCE_PX,
    progress: Progress | None = None,
) -> FlowComparison:
    """Recompute and compare the flow of every recorded FLOW report (see the module docstring).

    ``ValueError`` for an unknown method or reference, or a ``dref`` too large for the frames.
    ``progress`` is called with the fraction of the file read and may raise to cancel.
    """
    if method not in ANALYSIS_METHODS:
        raise ValueError(f"method must be one of {ANALYSIS_METHODS}, got {method!r}")
    if reference not in REFERENCES:
        raise ValueError(f"reference must be one of {REFERENCES}, got {reference!r}")
    reader = recording if isinstance(recording, RecordingReader) else RecordingReader(recording)
    stream = MessageStream(reader, progress=progress)
    rows: dict[str, list] = collections.defaultdict(list)
    batch: list[_Pair] = []
    for item in _pairs(stream, reference):
        if item.current is None or item.reference is None or (
            item.current.shape != item.reference.shape
        ):
            _append(rows, item, None)
            continue
        batch.append(item)
        if len(batch) >= BATCH_PAIRS:
            _flush(rows, batch, method, dref)
    _flush(rows, batch, method, dref)
    return _finish(rows, method, dref, reference, tolerance_px)


def _flush(rows: dict[str, list], batch: list[_Pair], method: str, dref: int) -> None:
    if not batch:
        return
    if method == "fixed":
        for item in batch:
            assert item.reference is not None and item.current is not None
            _append(rows, item, (
                estimate_flow_fixed(item.reference.left.pixels, item.current.left.pixels, dref),
                estimate_flow_fixed(item.reference.right.pixels, item.current.right.pixels,
                                    dref),
            ), quantise=True)
        batch.clear()
        return
    results = []
    for side in ("left", "right"):
        refs = np.stack([getattr(p.reference, side).pixels for p in batch])
        curs = np.stack([getattr(p.current, side).pixels for p in batch])
        results.append(estimate_flow_batch(refs, curs, dref, method=method))
    left, right = results
    for i, item in enumerate(batch):
        _append(rows, item, (left[i], right[i]))
    batch.clear()


def _to_wire(value_px: float) -> float:
    """``value_px`` rounded to the wire's 1/FLOW_SCALE px, half away from zero (the firmware's)."""
    return math.copysign(math.floor(abs(value_px) * FLOW_SCALE + 0.5), value_px) / FLOW_SCALE


def _append(
    rows: dict[str, list],
    item: _Pair,
    pc: tuple[FlowVector, FlowVector] | None,
    *,
    quantise: bool = False,
) -> None:
    report = item.report
    device, (d_left, d_right, d_fused) = _device_values(report)
    nan = math.nan
    if pc is None:
        computed = [nan] * len(COMPONENTS)
        p_left = p_right = p_fused = False
        status = "no frames"
    else:
        left, right = pc
        fused = fuse_stereo(left, right)
        p_left, p_right, p_fused = left.valid, right.valid, fused.valid
        computed = [
            left.dx if p_left else nan, left.dy if p_left else nan,
            right.dx if p_right else nan, right.dy if p_right else nan,
            fused.dx if p_fused else nan, fused.dy if p_fused else nan,
            fused.rotation if fused.rotation_valid else nan,
        ]
        if quantise:
            computed = [_to_wire(v) for v in computed]
        status = "ok"
    rows["frame_id"].append(report.frame_id)
    rows["reference_frame_id"].append(
        item.reference.frame_id if item.reference is not None else -1)
    rows["t_rx_s"].append(item.t_rx_ns / 1e9)
    rows["status"].append(status)
    for name, dev, mine in zip(COMPONENTS, device, computed, strict=True):
        rows[f"device_{name}"].append(dev)
        rows[f"pc_{name}"].append(mine)
        rows[f"diff_{name}"].append(mine - dev)
    for side, dev_ok, pc_ok in (("left", d_left, p_left), ("right", d_right, p_right),
                                ("fused", d_fused, p_fused)):
        rows[f"device_{side}_valid"].append(dev_ok)
        rows[f"pc_{side}_valid"].append(pc_ok)


def _finish(rows: dict[str, list], method: str, dref: int, reference: str,
            tolerance_px: float) -> FlowComparison:
    columns: dict[str, np.ndarray] = {}
    for name in _column_names():
        values = rows.get(name, [])
        if name in ("frame_id", "reference_frame_id"):
            columns[name] = np.asarray(values, dtype=np.int64)
        elif name == "status":
            columns[name] = np.asarray(values, dtype="<U9")
        elif name.endswith("_valid"):
            columns[name] = np.asarray(values, dtype=bool)
        else:
            columns[name] = np.asarray(values, dtype=np.float64)
    stats = []
    for name in COMPONENTS:
        diff = columns[f"diff_{name}"]
        diff = diff[np.isfinite(diff)]
        if diff.size:
            stats.append(ComponentStats(
                name, int(diff.size), float(diff.mean()), float(np.abs(diff).mean()),
                float(np.sqrt(np.mean(diff * diff))), float(np.abs(diff).max()),
                float(np.mean(np.abs(diff) <= tolerance_px + 1e-12)),
            ))
        else:
            stats.append(ComponentStats(name, 0, math.nan, math.nan, math.nan, math.nan,
                                        math.nan))
    ok = columns["status"] == "ok"
    disagreements = int(sum(
        np.sum(columns[f"device_{s}_valid"][ok] != columns[f"pc_{s}_valid"][ok])
        for s in ("left", "right", "fused")
    ))
    return FlowComparison(method, dref, reference, tolerance_px, columns, tuple(stats),
                          disagreements)
