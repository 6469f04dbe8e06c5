"""One long pass over a recording (export, analysis, the replay index) on a named worker thread.

Created and started on the GUI thread; the work runs on a plain Python thread that emits only
queued signals: ``progressed``, then one of ``succeeded``, ``failed`` (one line) or ``cancelled``.
``cancel`` makes the progress callback raise; ``shutdown`` cancels and joins.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Signal

from eyes_of_gui.recording import RecordingFormatError
from eyes_of_gui.recording.exporting import ExportError

logger = logging.getLogger(__name__)

Work = Callable[[Callable[[float], None]], Any]
"""The job's body: called with a progress callback taking the fraction done (0..1)."""

EXPECTED_ERRORS = (RecordingFormatError, ExportError, OSError, ValueError)
"""Failures the user can act on: shown as their message, without a traceback."""


class JobCancelledError(Exception):
    """Raised from the progress callback once the user cancelled."""


class RecordingJob(QObject):
    """Runs ``work`` once on a thread named ``thread_name`` (see the module docstring)."""

    progressed = Signal(float)
    succeeded = Signal(object)
    failed = Signal(str)
    cancelled = Signal()

    def __init__(self, thread_name: str, work: Work, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._work = work
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name=thread_name, daemon=True)
        self.succeeded.connect(self._join)
        self.failed.connect(self._join)
        self.cancelled.connect(self._join)

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def start(self) -> None:
        self._thread.start()

    def cancel(self) -> None:
        self._cancel.set()

    def shutdown(self) -> None:
        """Cancel and wait for the thread (the work stops at its next progress call)."""
        self._cancel.set()
        if self._thread.is_alive():
            self._thread.join()

    def _progress(self, fraction: float) -> None:
        if self._cancel.is_set():
            raise JobCancelledError
        self.progressed.emit(float(fraction))

    def _run(self) -> None:
        try:
            result = self._work(self._progress)
        except JobCancelledError:
            self.cancelled.emit()
        except EXPECTED_ERRORS as exc:
            if self._cancel.is_set():
                self.cancelled.emit()
            else:
                self.failed.emit(str(exc))
        except Exception as exc:
            logger.exception("%s failed", self._thread.name)
            self.failed.emit(f"{type(exc).__name__}: {exc}")
        else:
            # Done before the cancel was seen: the output exists, so say it was written.
            self.succeeded.emit(result)

    def _join(self, *_: object) -> None:
        # The last signal is emitted as the thread's final act: this join is immediate.
        self._thread.join()
