"""Replay mode: File > Open recording…, ``--replay FILE``, and the replay bar's player (GUI thread).

A recording is opened like any port, by the bridge connecting to its ``replay://FILE``; the
bar drives the port's player, and the display timer's tick writes its position back. A seek
makes the store drop what was read before it; with the frame sought to (or stepped to) the
store gets that frame's numbers, read from the file (``replay_numbers``), and after a jump
the link's drop count starts again (the jump's sequence gap is no drop). The index that seek
and step need is built on ``eyes-of-replay-index``. The window shows the mode from
``entered`` and ``left``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, QSettings, Signal
from PySide6.QtWidgets import QFileDialog, QMessageBox

from eyes_of_gui.app.model.words import counted, duration, local_time
from eyes_of_gui.app.record_replay.recording_control import FILE_FILTER, remembered_folder
from eyes_of_gui.app.record_replay.recording_job import RecordingJob
from eyes_of_gui.app.record_replay.replay_bar import ReplayBar
from eyes_of_gui.app.record_replay.replay_numbers import FrameNumbers
from eyes_of_gui.app.session.bridge import ConnectionInfo, LinkBridge
from eyes_of_gui.app.status_sink import StatusSink
from eyes_of_gui.recording import RecordingFormatError, RecordingReader, ReplaySource
from eyes_of_gui.recording.container import ReadReport, RecordingHeader
from eyes_of_gui.recording.index import ReplayIndex
from eyes_of_gui.recording.urlhandler.protocol_replay import replay_url

INDEX_THREAD_NAME = "eyes-of-replay-index"


def damage_note(report: ReadReport, end_s: float) -> str:
    """What to tell the user about a cut-off or damaged recording ("" when it is whole)."""
    notes = []
    if report.truncated:
        notes.append(f"this recording was cut off at {end_s:.1f} s: everything before the cut "
                     "plays")
    if report.corrupt_records:
        notes.append(f"{counted(report.corrupt_records, 'damaged region')} skipped "
                     f"({report.corrupt_bytes} bytes)")
    return "; ".join(notes)


def describe_recording(source: ReplaySource) -> str:
    """When, from where and from which device it was recorded, and how long it lasts."""
    header = source.header
    handshake = header.handshake or {}
    when = local_time(header.start_time) if header.start_time else "at an unknown time"
    parts = [f"recorded {when}"]
    if header.port:
        parts.append(f"from {header.port}")
    if handshake.get("device_name"):
        parts.append(f"{handshake['device_name']} firmware {handshake.get('firmware_version')}")
    parts.append(duration(source.duration_s))
    return " · ".join(parts)


class ReplayControl(QObject):
    """Enters and leaves replay mode and connects the replay bar to the player."""

    entered = Signal(object)
    """The recording's ``Path``: the window now shows it (its ``header`` is known)."""
    left = Signal()
    rewound = Signal()
    """The player jumped back or elsewhere: samples shown so far are not before what comes."""
    retimed = Signal()
    """The replay clock started again (play, pause, speed, seek, step): the recorded device
    times no longer follow the host's clock as they did."""

    def __init__(self, bridge: LinkBridge, settings: QSettings, status: StatusSink,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.settings = settings
        self.status = status
        self.bar = ReplayBar()
        self.bar.setVisible(False)
        self.path: Path | None = None
        self.header: RecordingHeader | None = None
        self.source: ReplaySource | None = None
        """The player: the replay port's controller, once the bridge has opened it."""
        self.note = ""
        self.message_box: QMessageBox | None = None
        self._index: ReplayIndex | None = None
        self._numbers: FrameNumbers | None = None
        self._frame_times_s = np.zeros(0)
        self._job: RecordingJob | None = None
        self.bar.play_toggled.connect(self._on_play_toggled)
        self.bar.speed_chosen.connect(self._on_speed_chosen)
        self.bar.seek_requested.connect(self.seek)
        self.bar.step_requested.connect(self.step)
        bridge.replay_started.connect(self._on_started)
        bridge.disconnected.connect(self._on_link_ended)
        bridge.connect_failed.connect(self._on_link_ended)

    @property
    def active(self) -> bool:
        return self.path is not None

    @property
    def index(self) -> ReplayIndex | None:
        return self._index

    # ------------------------------------------------------------------ open / close

    def ask_open(self) -> None:
        """File > Open recording…"""
        start = self.path.parent if self.path is not None else remembered_folder(self.settings)
        path, _ = QFileDialog.getOpenFileName(self.status.parent, "Open recording", str(start),
                                              FILE_FILTER)
        if path:
            self.open(Path(path))

    def open(self, path: Path) -> bool:
        """Play ``path`` in the window; False (and a message saying why) when it can't be read."""
        try:
            header = RecordingReader(path).header
        except (RecordingFormatError, OSError) as exc:
            self.message_box = self.status.tell("Replay", f"Cannot play {path}: {exc}",
                                                name="replayMessage", error=True)
            return False
        self.leave()
        self.path, self.header = Path(path), header
        self._index = self._numbers = None
        self._frame_times_s = np.zeros(0)
        self.note = ""
        self.bar.set_timeline_ready(False)
        self.bar.set_playing(True)
        self.bar.set_note("indexing…")
        self.bar.setVisible(True)
        self.entered.emit(self.path)
        self.bridge.connect_to(replay_url(self.path, speed=self.bar.speed))
        self.status.show(f"Replaying {path} (commands are disabled)", 8000)
        return True

    def close_recording(self) -> None:
        """File > Close recording: back to live mode, disconnected."""
        if self.active:
            self.bridge.disconnect_link()

    def leave(self) -> None:
        """Stop playing (the window then connects, or stays disconnected)."""
        if not self.active:
            return
        self._teardown()
        if self.bridge.is_replaying:
            self.bridge.disconnect_link()

    def shutdown(self) -> None:
        self._teardown()

    def _teardown(self) -> None:
        job, self._job = self._job, None
        if job is not None:
            job.shutdown()
            job.deleteLater()
        was_active = self.active
        self.source, self.path, self.header = None, None, None
        self.bridge.store.clear()
        self.bar.setVisible(False)
        if was_active:
            self.left.emit()

    def _on_started(self, info: ConnectionInfo) -> None:
        source = info.player
        if source is None or not self.active:
            return
        self.source = source
        self.bar.set_duration(source.duration_s)
        job = RecordingJob(INDEX_THREAD_NAME, lambda _progress: source.index(), self)
        job.succeeded.connect(lambda index, j=job: self._on_indexed(j, index))
        job.failed.connect(lambda message, j=job: self._on_index_failed(j, message))
        self._job = job
        job.start()

    def _on_link_ended(self, *_: object) -> None:
        if self.active and not self.bridge.is_replaying:
            self._teardown()

    # ------------------------------------------------------------------ index

    def _on_indexed(self, job: RecordingJob, index: ReplayIndex) -> None:
        source = self.source
        if source is None or job is not self._job:
            return
        self._index = index
        self._numbers = FrameNumbers(source.reader, index)
        self._frame_times_s = index.frame_times_s()
        self.note = damage_note(index.report, source.end_s - source.start_s)
        self.bar.set_timeline_ready(True)
        self.bar.set_note(self.note)
        if self.note:
            self.status.show(f"{self.path}: {self.note}", 15000)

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
        self.retimed.emit()

    def _on_speed_chosen(self, speed: float) -> None:
        if self.source is not None:
            self.source.set_speed(speed)
            self.retimed.emit()

    def set_speed(self, speed: float) -> None:
        """As choosing it in the bar (tests, automation)."""
        self.bar.set_speed(speed)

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
        self.rewound.emit()
        self.retimed.emit()
        row = _frame_row_at(index, source.start_s + t_s)
        self.bridge.store.clear(until_frame_id=self._frame_id(row))
        self._numbers_with(row, jumped=True)
        source.seek(source.start_s + t_s)

    def step(self, direction: int) -> None:
        """One frame forward (+1) or back (-1); pauses."""
        source = self.source
        if source is None or self._index is None:
            return
        self.bar.set_playing(False)
        source.pause()  # nothing more is read meanwhile: the next frame stays the next
        self.retimed.emit()
        frames = self._index.frame_rows
        if direction > 0:
            at = self.frame_number
            self._numbers_with(int(frames[at]) if at < frames.shape[0] else None, jumped=False)
            source.step()
        else:
            # As for a seek: what the reader still delivers from before the step is dropped
            # until the frame stepped back to arrives, so no later frame flashes up first.
            self.rewound.emit()
            row = int(frames[max(self.frame_number - 2, 0)]) if frames.shape[0] else None
            self.bridge.store.clear(until_frame_id=self._frame_id(row))
            self._numbers_with(row, jumped=True)
            source.step_back()

    def _frame_id(self, row: int | None) -> int | None:
        """The frame id at index row ``row`` (None for None)."""
        index = self._index
        return None if row is None or index is None else int(index.frame_id[row])

    def _numbers_with(self, row: int | None, *, jumped: bool) -> None:
        """Have the frame at index row ``row`` arrive with its numbers from the file; after a
        ``jumped`` seek or step back, count drops from there on."""
        numbers = self._numbers.at(row) if self._numbers is not None and row is not None else []
        self.bridge.store.after_frame(self._frame_id(row), numbers,
                                      self.bridge.mark_drops if jumped else None)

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


def _frame_row_at(index: ReplayIndex, t_s: float) -> int | None:
    """The index row of the frame ``ReplaySource.seek(t_s)`` delivers (None without frames)."""
    rows = index.frame_rows
    if not rows.shape[0]:
        return None
    row = index.last_row_at_or_before(round(t_s * 1e9), rows)
    return int(rows[0] if row is None else row)
