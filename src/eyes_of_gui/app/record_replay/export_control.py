"""File > Export…: a recording to CSV tables or an NPZ file, on a worker thread (GUI thread).

``recording.export_csv``/``export_npz`` run on ``eyes-of-export`` behind a progress dialog whose
Cancel leaves the folder as it was. An existing output is replaced only when it is an earlier
export of ours and the user agrees; the summary is shown when it is done.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, QSettings, Qt, Signal
from PySide6.QtWidgets import QFileDialog, QInputDialog, QMessageBox, QProgressDialog

from eyes_of_gui.app.record_replay.recording_control import FILE_FILTER, remembered_folder
from eyes_of_gui.app.record_replay.recording_job import RecordingJob
from eyes_of_gui.app.status_sink import StatusSink
from eyes_of_gui.recording.export_csv import CSV_EXPORT, export_csv
from eyes_of_gui.recording.export_npz import NPZ_EXPORT, export_npz
from eyes_of_gui.recording.exporting import (
    ExportError,
    ExportSummary,
    OutputKind,
    check_out,
    default_out,
)

THREAD_NAME = "eyes-of-export"
FORMATS = {
    "csv": "CSV: a folder with one table per file (frames, flow, attitude, status, commands…)",
    "npz": "NPZ: one NumPy file, frames as (N, 18, 18) arrays",
}
KINDS: dict[str, OutputKind] = {"csv": CSV_EXPORT, "npz": NPZ_EXPORT}


class ExportControl(QObject):
    """Runs one export at a time and shows its progress and summary."""

    finished = Signal(object)
    """The ``ExportSummary``."""
    failed = Signal(str)

    def __init__(self, settings: QSettings, status: StatusSink,
                 open_recording: Callable[[], Path | None],
                 parent: QObject | None = None) -> None:
        """``open_recording`` says which recording is open in the window (None: none)."""
        super().__init__(parent)
        self.settings = settings
        self.status = status
        self._open_recording = open_recording
        self.progress_dialog: QProgressDialog | None = None
        self.message_box: QMessageBox | None = None
        self.summary: ExportSummary | None = None
        self._job: RecordingJob | None = None

    @property
    def running(self) -> bool:
        return self._job is not None

    def ask_export(self) -> None:
        """File > Export…: which recording (the open one, else ask), which format, where."""
        parent = self.status.parent
        recording = self._open_recording()
        if recording is None:
            chosen, _ = QFileDialog.getOpenFileName(
                parent, "Export which recording?", str(remembered_folder(self.settings)),
                FILE_FILTER)
            if not chosen:
                return
            recording = Path(chosen)
        labels = list(FORMATS.values())
        label, ok = QInputDialog.getItem(parent, "Export", f"Export {recording.name} as", labels, 0,
                                         False)
        if not ok:
            return
        fmt = list(FORMATS)[labels.index(label)]
        default = default_out(recording, "_csv" if fmt == "csv" else ".npz")
        out, _ = QFileDialog.getSaveFileName(
            parent, "Export to", str(default),
            "CSV folder (*)" if fmt == "csv" else "NumPy archives (*.npz)",
            options=QFileDialog.Option.DontConfirmOverwrite,  # export_to asks, and only for ours
        )
        if out:
            self.export_to(recording, fmt, Path(out))

    def export_to(self, recording: Path, fmt: str, out: Path) -> bool:
        """Start exporting to ``out`` once that loses nothing; False when refused or declined.

        An existing ``out`` is replaced only if it is an earlier export of ours and the user
        says yes; anything else is refused with its one-line reason.
        """
        try:
            check_out(out, recording, KINDS[fmt], overwrite=True)
        except ExportError as exc:
            self._show(f"Not exported: {exc}", error=True)
            return False
        replacing = os.path.lexists(out)
        if replacing and not self._agrees_to_replace(out):
            return False
        return self.start_export(recording, fmt, out, overwrite=replacing)

    def _agrees_to_replace(self, out: Path) -> bool:
        answer = QMessageBox.question(
            self.status.parent, "Export", f"{out.name} is an earlier export. Replace it?",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.No,
        )
        return answer == QMessageBox.StandardButton.Yes

    def start_export(
        self, recording: Path, fmt: str, out: Path | None = None, *, overwrite: bool = False
    ) -> bool:
        """Export ``recording`` as ``fmt`` ("csv" or "npz") on the worker; False if one runs."""
        if self._job is not None:
            self.status.show("An export is already running", 5000)
            return False
        if fmt not in FORMATS:
            raise ValueError(f"format must be one of {tuple(FORMATS)}, got {fmt!r}")
        job = RecordingJob(
            THREAD_NAME,
            lambda progress: _run_export(fmt, recording, out, overwrite, progress),
            self,
        )
        dialog = QProgressDialog(f"Exporting {recording.name} to {fmt.upper()}…", "Cancel", 0,
                                 1000, self.status.parent)
        dialog.setObjectName("exportProgress")
        dialog.setWindowTitle("Export")
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(0)
        dialog.setAutoClose(False)
        dialog.setAutoReset(False)
        dialog.canceled.connect(lambda j=job: j is self._job and j.cancel())
        job.progressed.connect(
            lambda f, j=job: j is self._job and dialog.setValue(round(f * 1000)))
        job.succeeded.connect(lambda summary, j=job: self._on_succeeded(j, summary))
        job.failed.connect(lambda message, j=job: self._on_ended(
            j, f"Export of {recording.name} failed: {message}", error=True))
        job.cancelled.connect(lambda j=job: self._on_ended(
            j, f"Export of {recording.name} cancelled: nothing was written"))
        self._job = job
        self.progress_dialog = dialog
        self.summary = None
        dialog.show()
        job.start()
        return True

    def shutdown(self) -> None:
        job = self._job
        if job is not None:
            job.shutdown()
            self._on_ended(job, "Export cancelled: the window closed", show=False)

    def _on_succeeded(self, job: RecordingJob, summary: ExportSummary) -> None:
        if job is not self._job:
            return
        self.summary = summary
        self._on_ended(job, summary.describe())
        self.finished.emit(summary)

    def _on_ended(self, job: RecordingJob, text: str, *, error: bool = False,
                  show: bool = True) -> None:
        if job is not self._job:
            return
        self._job = None
        job.deleteLater()
        dialog, self.progress_dialog = self.progress_dialog, None
        if dialog is not None:
            dialog.close()
            dialog.deleteLater()
        if show:
            self._show(text, error=error)
        else:
            self.status.show(text, 10000)

    def _show(self, text: str, *, error: bool) -> None:
        """``text`` in the status bar and in a message box; an error is signalled too."""
        self.message_box = self.status.tell("Export", text, name="exportMessage", error=error,
                                            timeout_ms=10000)
        if error:
            self.failed.emit(text)


def _run_export(
    fmt: str,
    recording: Path,
    out: Path | None,
    overwrite: bool,
    progress: Callable[[float], None],
) -> ExportSummary:
    """The job's body (``eyes-of-export`` thread): a write error names the output, not a temp."""
    export = export_csv if fmt == "csv" else export_npz
    try:
        return export(recording, out, overwrite=overwrite, progress=progress)
    except OSError as exc:
        target = out or default_out(recording, "_csv" if fmt == "csv" else ".npz")
        raise ExportError(f"cannot write {target}: {exc.strerror or exc}") from exc
