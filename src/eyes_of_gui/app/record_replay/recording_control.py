"""File > Record / Stop recording and the status-bar indicator (GUI thread).

The bridge's ``Recorder`` writes the bytes from the link's threads; this starts and stops it,
and the display timer's tick refreshes the indicator (the window places it). A recording that
stops by itself (disk full) is said plainly and ``failed``. ``record_at_connect`` is ``--record
FILE``: the file starts with the connection, so the handshake is in it.
"""

from __future__ import annotations

import datetime
import logging
from pathlib import Path

from PySide6.QtCore import QObject, QSettings, QStandardPaths, Signal
from PySide6.QtWidgets import QFileDialog, QLabel, QMessageBox

from eyes_of_gui.app.session.bridge import LinkBridge, LinkState
from eyes_of_gui.app.status_sink import StatusSink
from eyes_of_gui.app.theme import state_style
from eyes_of_gui.recording import RecordingSummary

logger = logging.getLogger(__name__)

RECORDING_SUFFIX = ".eofrec"
FOLDER_KEY = "recording/folder"
FILE_FILTER = f"Eyes OF recordings (*{RECORDING_SUFFIX});;All files (*)"


def default_file_name(now: datetime.datetime | None = None) -> str:
    """``eyes-of-YYYYmmdd-HHMMSS.eofrec`` at ``now`` (local time)."""
    now = now or datetime.datetime.now()
    return f"eyes-of-{now:%Y%m%d-%H%M%S}{RECORDING_SUFFIX}"


def remembered_folder(settings: QSettings) -> Path:
    """The folder of the last recording, else the user's documents folder."""
    value = settings.value(FOLDER_KEY)
    if isinstance(value, str) and Path(value).is_dir():
        return Path(value)
    documents = QStandardPaths.writableLocation(
        QStandardPaths.StandardLocation.DocumentsLocation
    )
    return Path(documents) if documents and Path(documents).is_dir() else Path.home()


def format_size(size_bytes: int) -> str:
    if size_bytes < 1_000_000:
        return f"{size_bytes / 1000:.0f} kB"
    return f"{size_bytes / 1e6:.1f} MB"


def format_elapsed(elapsed_s: float) -> str:
    total = int(elapsed_s)
    hours, rest = divmod(total, 3600)
    minutes, seconds = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes:02d}:{seconds:02d}"


def describe_summary(summary: RecordingSummary) -> str:
    return (f"Recorded {format_elapsed(summary.duration_s)}, {format_size(summary.size_bytes)} "
            f"({summary.records} records) to {summary.path}")


class RecordingControl(QObject):
    """Starts and stops recording the bridge's live link; owns the indicator label."""

    started = Signal(object)
    """The recording's ``Path``."""
    stopped = Signal(object)
    """The ``RecordingSummary`` of a recording stopped (File > Stop recording, a new port)."""
    failed = Signal(str)
    """The recording stopped by itself: why (the file so far is kept)."""

    def __init__(self, bridge: LinkBridge, settings: QSettings, status: StatusSink,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.recorder = bridge.recorder
        self.settings = settings
        self.status = status
        self._pending: Path | None = None
        self._needs_handshake = False
        self._shown_text = ""
        self.message_box: QMessageBox | None = None
        self.indicator = QLabel("", objectName="recordingIndicator", visible=False,
                                toolTip="Recording: elapsed time and file size")
        bridge.connected.connect(self._on_connected)

    # ------------------------------------------------------------------ state

    @property
    def is_recording(self) -> bool:
        return self.recorder.is_recording

    @property
    def path(self) -> Path | None:
        return self.recorder.path

    # ------------------------------------------------------------------ start / stop

    def ask_start(self) -> None:
        """File > Record…: choose a file (default name in the remembered folder), start."""
        if self.bridge.is_replaying or self.bridge.state is LinkState.DISCONNECTED:
            self._say("Connect to the platform or the emulator first: a recording keeps what "
                      "a live link receives.")
            return
        default = remembered_folder(self.settings) / default_file_name()
        path, _ = QFileDialog.getSaveFileName(self.status.parent, "Record to", str(default),
                                              FILE_FILTER)
        if path:
            chosen = Path(path)
            if not chosen.suffix:
                chosen = chosen.with_suffix(RECORDING_SUFFIX)
            self.start(chosen, overwrite=True)

    def start(self, path: Path, *, overwrite: bool = False, port: str | None = None) -> bool:
        """Record the current link into ``path`` from now on; False (and said why) if not.

        ``port`` is given for a connection about to start (its handshake is still to come).
        """
        link_up = port is None and self.bridge.is_connected
        try:
            started = self.recorder.start(
                path, port=port if port is not None else self.bridge.url or "",
                baudrate=self.bridge.baudrate,
                port_info=self.bridge.port_info if link_up else None,
                handshake=self.bridge.device_info if link_up else None,
                host_name=self.bridge.host_name, overwrite=overwrite,
            )
        except FileExistsError:
            self._say(f"{path} already exists: choose another name.", error=True)
            return False
        except (OSError, RuntimeError) as exc:
            self._say(f"Cannot record to {path}: {exc}", error=True)
            return False
        self._needs_handshake = not link_up or self.bridge.device_info is None
        self.settings.setValue(FOLDER_KEY, str(started.parent))
        self.status.show(f"Recording to {started}", 6000)
        self.tick()
        self.started.emit(started)
        return True

    def stop(self, why: str = "") -> RecordingSummary | None:
        """File > Stop recording; the summary goes to the status bar."""
        summary = self.recorder.stop()
        self._needs_handshake = False
        self.tick()
        if summary is not None:
            self.status.show(describe_summary(summary) + (f" ({why})" if why else ""), 10000)
            self.stopped.emit(summary)
        return summary

    def record_at_connect(self, path: Path | None) -> None:
        """``--record FILE``: start recording when the next connection starts."""
        self._pending = path

    def before_connect(self, url: str) -> None:
        """The window is about to open ``url`` (called before the bridge creates the link).

        A recording belongs to one connection: connecting elsewhere ends it. A pending
        ``--record`` file starts now, so the tap records from the first byte.
        """
        if self.is_recording:
            self.stop("connecting to another port")
        pending, self._pending = self._pending, None
        if pending is not None and self.start(pending, port=url):
            logger.info("recording %s from its first byte to %s", url, pending)

    def _on_connected(self, info: object) -> None:
        device = getattr(info, "device_info", None)
        if self._needs_handshake and device is not None and self.is_recording:
            self.recorder.note_handshake(device)
            self._needs_handshake = False

    # ------------------------------------------------------------------ indicator

    def tick(self) -> None:
        """Refresh the indicator (the display timer's slot); notices a recording that failed."""
        if self.recorder.is_recording:
            text = (f"● REC {format_elapsed(self.recorder.elapsed_s)} "
                    f"{format_size(self.recorder.size_bytes)}")
            style = state_style("error", " font-weight: bold;")
        elif self.recorder.error:
            text = f"● {self.recorder.error}"
            style = state_style("error")
        else:
            text, style = "", ""
        if text == self._shown_text:
            return
        failed = self._shown_text.startswith("● REC") and self.recorder.error is not None
        self._shown_text = text
        self.indicator.setText(text)
        self.indicator.setStyleSheet(style)
        self.indicator.setVisible(bool(text))
        if self.recorder.path is not None:
            self.indicator.setToolTip(f"Recording to {self.recorder.path}")
        if failed:
            self._say(f"The {self.recorder.error}. Everything written before that is kept and "
                      "readable.", error=True)
            self.failed.emit(self.recorder.error or "")

    def _say(self, text: str, *, error: bool = False) -> None:
        self.message_box = self.status.tell("Recording", text, name="recordingMessage",
                                            error=error)
