"""Replay mode of the main window: File > Open recording…, ``--replay FILE`` (GUI thread).

Opening a recording closes the live connection and feeds the same bridge, store, display
timer, views, plots and readouts from a ``Link`` over the recording's ``replay://`` port
(``ReplaySource``, no handshake), so what is shown went through the same decoder as live data.
The replay bar drives the player; the display timer's tick writes its position back (no
signal per message). A seek first tells the telemetry store to drop everything until the frame
sought to, so a frame read before the seek never flashes up ahead of it. Every device command
is disabled: the buttons, the PID panel, and the port itself, which refuses writes. The title
and the connection panel say ``replay: <file>``; File > Close recording, the panel's "Close
recording" button, or connecting again leaves replay mode.

The message index that seek and step need is built once on a worker thread
(``eyes-of-replay-index``); until it is ready the bar plays and pauses only. A file that is not
a recording, or of a newer format, is refused with its reason; a cut-off or damaged one plays
what can be read and says so.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QDockWidget, QFileDialog, QMessageBox

from eyes_of_gui.app.plots.analysis_panel import AnalysisPanel
from eyes_of_gui.app.recording.recording_control import FILE_FILTER, remembered_folder
from eyes_of_gui.app.recording.recording_job import RecordingJob
from eyes_of_gui.app.recording.replay_bar import ReplayBar
from eyes_of_gui.recording import RecordingFormatError, RecordingReader, ReplaySource
from eyes_of_gui.recording.container import ReadReport
from eyes_of_gui.recording.index import ReplayIndex
from eyes_of_gui.recording.urlhandler.protocol_replay import Serial as ReplayPort

if TYPE_CHECKING:
    from eyes_of_gui.app.window.main_window import MainWindow

logger = logging.getLogger(__name__)

INDEX_THREAD_NAME = "eyes-of-replay-index"
READ_TIMEOUT_S = 0.05


def damage_note(report: ReadReport, end_s: float) -> str:
    """What to tell the user about a cut-off or damaged recording ("" when it is whole)."""
    notes = []
    if report.truncated:
        notes.append(f"this recording was cut off at {end_s:.1f} s: everything before the cut "
                     "plays")
    if report.corrupt_records:
        notes.append(f"{report.corrupt_records} damaged region(s) skipped "
                     f"({report.corrupt_bytes} bytes)")
    return "; ".join(notes)


class ReplayControl(QObject):
    """Enters and leaves replay mode and connects the replay bar to the player."""

    entered = Signal(object)
    """The recording's ``Path`` (the window now shows it)."""
    left = Signal()
    index_ready = Signal()

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.window = window
        self.bar = ReplayBar(window)
        window.addToolBar(Qt.ToolBarArea.TopToolBarArea, self.bar)
        self.bar.setVisible(False)
        self.analysis = AnalysisPanel()
        self.analysis_dock = QDockWidget("Analysis", window)
        self.analysis_dock.setObjectName("analysisDock")
        self.analysis_dock.setWidget(self.analysis)
        window.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.analysis_dock)
        window.tabifyDockWidget(window.plots_dock, self.analysis_dock)
        self.analysis_dock.setVisible(False)
        window.plots_dock.raise_()
        self.source: ReplaySource | None = None
        self.path: Path | None = None
        self.note = ""
        self.message_box: QMessageBox | None = None
        self._index: ReplayIndex | None = None
        self._frame_times_s = np.zeros(0)
        self._job: RecordingJob | None = None
        self._open_action: QAction | None = None
        self._close_action: QAction | None = None
        self.bar.play_toggled.connect(self._on_play_toggled)
        self.bar.speed_chosen.connect(self._on_speed_chosen)
        self.bar.seek_requested.connect(self.seek)
        self.bar.step_requested.connect(self.step)
        window.bridge.disconnected.connect(self._on_link_ended)
        window.bridge.connect_failed.connect(self._on_link_ended)

    @property
    def active(self) -> bool:
        return self.source is not None

    @property
    def index(self) -> ReplayIndex | None:
        return self._index

    def set_actions(self, open_action: QAction, close_action: QAction) -> None:
        self._open_action, self._close_action = open_action, close_action
        self._update_actions()

    def _update_actions(self) -> None:
        if self._close_action is not None:
            self._close_action.setEnabled(self.active)
        self.window.recording.update_actions()

    # ------------------------------------------------------------------ open / close

    def ask_open(self) -> None:
        """File > Open recording…"""
        start = self.path.parent if self.path is not None else remembered_folder(
            self.window.settings)
        path, _ = QFileDialog.getOpenFileName(self.window, "Open recording", str(start),
                                              FILE_FILTER)
        if path:
            self.open(Path(path))

    def open(self, path: Path) -> bool:
        """Play ``path`` in the window; False (and a message saying why) when it can't be read."""
        try:
            reader = RecordingReader(path)
            source = ReplaySource(reader, speed=self.bar.speed, paused=False)
        except (RecordingFormatError, OSError) as exc:
            self._say(f"Cannot play {path}: {exc}")
            return False
        self.leave()
        w = self.window
        if w.recording.is_recording:
            w.recording.stop("a replay replaces the live connection")
        w.queue.clear()
        self.source, self.path = source, Path(path)
        self._index = None
        self._frame_times_s = np.zeros(0)
        self.note = ""
        w.display.reset()
        for view in (w.left_view, w.right_view):
            view.clear()
            bits = (source.header.handshake or {}).get("sensor_bits")
            if isinstance(bits, int):
                view.set_sensor_range(bits)
        w.readout.clear()
        w.plots.clear()
        w.controls.set_connected(False)
        w.pid.set_connected(False)
        name = self.path.name
        w.connection.set_state(f"replay: {name}", "info", connected=True)
        w.connection.set_replay(name, str(self.path))
        w.connection.device_label.setText(_describe_header(source))
        w.connection_indicator.setText("● replay")
        w.connection_indicator.setStyleSheet("color: #3a7bd5;")
        w.set_target_label(f"replay: {name}")
        self.bar.set_duration(source.duration_s)
        self.bar.set_timeline_ready(False)
        self.bar.set_playing(True)
        self.bar.set_note("indexing…")
        self.bar.setVisible(True)
        self.analysis.set_recording(self.path)
        self.analysis_dock.setVisible(True)
        port = ReplayPort(source=source, timeout=READ_TIMEOUT_S)
        w.bridge.store.clear()
        w.bridge.play(port, f"replay: {name}")
        job = RecordingJob(INDEX_THREAD_NAME, lambda _progress: source.index(), self)
        job.succeeded.connect(lambda index, j=job: self._on_indexed(j, index))
        job.failed.connect(lambda message, j=job: self._on_index_failed(j, message))
        self._job = job
        job.start()
        w.statusBar().showMessage(f"Replaying {path} (commands are disabled)", 8000)
        self._update_actions()
        self.entered.emit(self.path)
        return True

    def close_recording(self) -> None:
        """File > Close recording: back to live mode, disconnected."""
        if self.active:
            self.window.disconnect_link()

    def leave(self) -> None:
        """Stop playing (the window then connects, or stays disconnected)."""
        if not self.active:
            return
        self._teardown()
        if self.window.bridge.is_replaying:
            self.window.bridge.disconnect_link()
        self._update_actions()

    def shutdown(self) -> None:
        self.analysis.shutdown()
        self._teardown()

    def _teardown(self) -> None:
        source, self.source = self.source, None
        job, self._job = self._job, None
        if job is not None:
            job.shutdown()
            job.deleteLater()
        if source is not None:
            source.close()
        self.window.bridge.store.clear()
        self.window.connection.set_replay(None)
        self.bar.setVisible(False)
        self.analysis.set_recording(None)
        self.analysis_dock.setVisible(False)
        self.window.set_target_label("")
        self._update_actions()
        self.left.emit()

    def _on_link_ended(self, *_: object) -> None:
        if self.active and not self.window.bridge.is_replaying:
            self._teardown()

    # ------------------------------------------------------------------ index

    def _on_indexed(self, job: RecordingJob, index: ReplayIndex) -> None:
        source = self.source
        if source is None or job is not self._job:
            return
        self._index = index
        self._frame_times_s = index.frame_times_s()
        self.note = damage_note(index.report, source.end_s - source.start_s)
        self.bar.set_timeline_ready(True)
        self.bar.set_note(self.note)
        if self.note:
            self.window.statusBar().showMessage(f"{self.path}: {self.note}", 15000)
        self.index_ready.emit()

    def _on_index_failed(self, job: RecordingJob, message: str) -> None:
        if job is not self._job:
            return
        self.note = f"cannot index the recording ({message}): seek and step are off"
        self.bar.set_note(self.note)

    # ------------------------------------------------------------------ player

    def _on_play_toggled(self, playing: bool) -> None:
        source = self.source
        if source is None:
            return
        if playing:
            if source.finished and self._index is not None:
                self.seek(0.0)
            source.resume()
        else:
            source.pause()

    def _on_speed_chosen(self, speed: float) -> None:
        if self.source is not None:
            self.source.set_speed(speed)

    def set_speed(self, speed: float) -> None:
        """As choosing it in the bar (tests, automation)."""
        self.bar.set_speed(speed)
        self._on_speed_chosen(speed)

    def play(self, playing: bool = True) -> None:
        self.bar.set_playing(playing)
        self._on_play_toggled(playing)

    def seek(self, t_s: float) -> None:
        """Go to ``t_s`` from the start of the timeline (the frame at or before it is shown).

        The store drops what was read before the seek until the frame sought to arrives, so
        the first frame shown after a seek is that one.
        """
        source, index = self.source, self._index
        if source is None or index is None:
            return
        self.window.plots.clear()
        self.window.bridge.store.clear(until_frame_id=_frame_id_at(index, source.start_s + t_s))
        source.seek(source.start_s + t_s)

    def step(self, direction: int) -> None:
        """One frame forward (+1) or back (-1); pauses."""
        source = self.source
        if source is None or self._index is None:
            return
        self.bar.set_playing(False)
        if direction > 0:
            source.step()
        else:
            # As for a seek: what the reader still delivers from before the step is dropped
            # until the frame stepped back to arrives, so no later frame flashes up first.
            self.window.plots.clear()
            self.window.bridge.store.clear(until_frame_id=self._frame_id_before_current())
            source.step_back()

    def _frame_id_before_current(self) -> int | None:
        """The id of the frame ``ReplaySource.step_back`` delivers (the first frame at the
        start)."""
        index = self._index
        if index is None:
            return None
        ids = index.frame_ids()
        if not ids.shape[0]:
            return None
        return int(ids[max(self.frame_number - 2, 0)])

    @property
    def frame_number(self) -> int:
        """How many frames of the recording have been delivered (1 = the first)."""
        source = self.source
        if source is None or self._index is None:
            return 0
        return source.frames_delivered or 0

    def tick(self) -> None:
        """Write the player's position into the bar (the display timer's slot)."""
        source = self.source
        if source is None:
            return
        frames = self._frame_times_s.shape[0] if self._index is not None else None
        self.bar.show_position(source.position_s - source.start_s, self.frame_number, frames)
        playing = not source.is_paused and not source.finished
        if self.bar.play_button.isChecked() != playing:
            self.bar.set_playing(playing)

    def _say(self, text: str) -> None:
        logger.error("%s", text)
        self.window.statusBar().showMessage(text, 15000)
        box = QMessageBox(QMessageBox.Icon.Warning, "Replay", text, QMessageBox.StandardButton.Ok,
                          self.window)
        box.setObjectName("replayMessage")
        self.message_box = box
        box.open()


def _frame_id_at(index: ReplayIndex, t_s: float) -> int | None:
    """The id of the frame ``ReplaySource.seek(t_s)`` delivers (None without frames)."""
    rows = index.frame_rows
    if not rows.shape[0]:
        return None
    row = index.last_row_at_or_before(round(t_s * 1e9), rows)
    return int(index.frame_id[rows[0] if row is None else row])


def _describe_header(source: ReplaySource) -> str:
    header = source.header
    handshake = header.handshake or {}
    parts = [f"recorded {header.start_time or 'at an unknown time'}"]
    if header.port:
        parts.append(f"from {header.port}")
    if handshake.get("device_name"):
        parts.append(f"{handshake['device_name']} firmware {handshake.get('firmware_version')}")
    parts.append(f"{source.duration_s:.1f} s")
    return " · ".join(parts)
