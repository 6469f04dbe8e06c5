"""The recording a user starts and stops: a writer attached to a link's tap (File > Record).

``Recorder`` is what the GUI's Record action and its indicator talk to, and what
``eyes-of-gui --record FILE`` uses: ``start()`` writes the header and attaches a writer to the
``RecordingTransport`` the link reads through; ``elapsed_s``, ``size_bytes`` and ``error`` are
cheap to poll from a display timer; ``stop()`` detaches and closes, returning a summary.

Threads: ``start``/``stop``/``note_event`` belong to one controlling thread (the GUI thread);
the properties may be read from any thread. Records themselves come from the link's threads
through the tap.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import threading
from pathlib import Path
from typing import Any

from eyes_of_gui.protocol.messages import PROTOCOL_MAJOR, PROTOCOL_MINOR
from eyes_of_gui.recording.container import RecordingWriter, make_header, to_plain
from eyes_of_gui.recording.tap import RecordingTransport

logger = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class RecordingSummary:
    """What a finished recording holds (for a status-bar message)."""

    path: Path
    records: int
    size_bytes: int
    duration_s: float
    error: str | None


class Recorder:
    """Start/stop recording the traffic of one tapped link; at most one file at a time."""

    def __init__(self, tap: RecordingTransport | None = None, *, fsync: bool = False) -> None:
        self._tap = tap
        self._fsync = fsync
        self._writer: RecordingWriter | None = None
        self._error: str | None = None
        self._lock = threading.Lock()

    @property
    def tap(self) -> RecordingTransport | None:
        return self._tap

    def set_tap(self, tap: RecordingTransport | None) -> None:
        """Follow the link to a new tap (a new connection); an ongoing recording moves with it."""
        with self._lock:
            old, self._tap = self._tap, tap
            writer = self._writer
        if writer is not None:
            if old is not None:
                old.detach()
            if tap is not None:
                tap.on_error = self._on_error
                tap.attach(writer)

    @property
    def is_recording(self) -> bool:
        return self._writer is not None

    @property
    def path(self) -> Path | None:
        writer = self._writer
        return writer.path if writer is not None else None

    @property
    def elapsed_s(self) -> float:
        writer = self._writer
        return writer.elapsed_s if writer is not None else 0.0

    @property
    def size_bytes(self) -> int:
        writer = self._writer
        return writer.size_bytes if writer is not None else 0

    @property
    def error(self) -> str | None:
        """Why the last recording stopped by itself (disk full...), until the next ``start``."""
        return self._error

    def start(
        self,
        path: str | os.PathLike[str],
        *,
        port: str = "",
        baudrate: int | None = None,
        port_info: object = None,
        handshake: object = None,
        host_name: str = "",
        overwrite: bool = False,
        extra: dict[str, Any] | None = None,
    ) -> Path:
        """Create ``path`` (``FileExistsError`` unless ``overwrite``) and start recording into it.

        ``handshake`` is the link's HelloReply when known; when recording starts before the
        handshake, call ``note_handshake`` once it is done (the exchange is recorded anyway).
        """
        if self._writer is not None:
            raise RuntimeError(f"already recording to {self._writer.path}")
        header = make_header(
            port,
            baudrate=baudrate,
            port_info=port_info,
            handshake=handshake,
            protocol_version=f"{PROTOCOL_MAJOR}.{PROTOCOL_MINOR}",
            host_name=host_name,
            extra=extra,
        )
        writer = RecordingWriter(path, header, fsync=self._fsync, overwrite=overwrite)
        with self._lock:
            self._writer = writer
            self._error = None
            tap = self._tap
        if tap is not None:
            tap.on_error = self._on_error
            tap.attach(writer)
        logger.info("recording to %s", writer.path)
        return writer.path

    def note_event(self, event: str, **fields: object) -> None:
        """Add an EVENT record (link lost, reopened, a user's marker) to the ongoing recording."""
        writer = self._writer
        if writer is not None:
            try:
                writer.append_event(event, **fields)
            except OSError as exc:
                logger.error("recording to %s stopped: %s", writer.path, exc)
                self._on_error(exc)

    def note_handshake(self, hello_reply: object) -> None:
        """Record the link's HelloReply after a handshake made once recording had started."""
        self.note_event("handshake", handshake=to_plain(hello_reply))

    def stop(self) -> RecordingSummary | None:
        """Detach and close the file; None when nothing was being recorded."""
        with self._lock:
            writer, self._writer = self._writer, None
            tap = self._tap
        if writer is None:
            return None
        if tap is not None and tap.writer is writer:
            tap.detach()
        try:
            writer.close()
        except OSError as exc:
            self._error = f"recording stopped: {exc}"
        summary = RecordingSummary(
            writer.path, writer.records_written, writer.size_bytes, writer.elapsed_s, self._error
        )
        logger.info("recording %s closed: %d records, %d bytes", writer.path, summary.records,
                    summary.size_bytes)
        return summary

    def _on_error(self, exc: OSError) -> None:
        # Called on the link's reader thread: keep the reason and close; the GUI polls ``error``.
        self._error = f"recording stopped: {exc}"
        with self._lock:
            writer, self._writer = self._writer, None
        if writer is not None:
            try:
                writer.close()
            except OSError as close_exc:
                logger.debug("%s: close after the error: %s", writer.path, close_exc)
