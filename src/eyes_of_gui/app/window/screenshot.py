"""File > Save screenshot… and ``--screenshot FILE``: a PNG of the window (GUI thread)."""

from __future__ import annotations

import logging
from pathlib import Path

from PySide6.QtWidgets import QFileDialog, QWidget

from eyes_of_gui.app.status_sink import StatusSink

logger = logging.getLogger(__name__)


def save_screenshot(widget: QWidget, path: str | Path) -> bool:
    """Write a PNG of ``widget``; returns whether it was written."""
    pixmap = widget.grab()
    ok = bool(pixmap.save(str(path), "PNG"))
    if ok:
        logger.info("screenshot saved to %s (%dx%d)", path, pixmap.width(), pixmap.height())
    else:
        logger.error("could not write the screenshot %s", path)
    return ok


def ask_screenshot(status: StatusSink) -> None:
    """Ask where, save a PNG of the window the dialog opens over, and say how it went."""
    path, _ = QFileDialog.getSaveFileName(
        status.parent, "Save screenshot", "eyes-of-screenshot.png", "PNG images (*.png)"
    )
    if path:
        ok = save_screenshot(status.parent, path)
        status.show(f"Screenshot saved to {path}" if ok else f"Could not write {path}", 6000)
