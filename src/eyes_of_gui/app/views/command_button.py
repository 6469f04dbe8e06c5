"""A push button that underlines itself in the colour of its command's last outcome (GUI thread).

The underline is painted by the button itself, over what the style drew: a style sheet's
``border-bottom`` is ignored by the platform styles (Fusion draws its own bevel), so it never
showed. ``set_outcome`` sets the ``result`` property (an outcome of ``CommandResult``, "pending",
or "" for none) and repaints.
"""

from __future__ import annotations

from PySide6.QtGui import QColor, QPainter, QPaintEvent
from PySide6.QtWidgets import QPushButton

from eyes_of_gui.app.theme import OUTCOME_LEVELS, STATE_COLOURS

UNDERLINE_PX = 3


def outcome_colour(outcome: str) -> QColor | None:
    """The underline's colour for ``outcome`` (None: no underline)."""
    level = OUTCOME_LEVELS.get(outcome)
    return QColor(STATE_COLOURS[level]) if level is not None else None


class CommandButton(QPushButton):
    """A command's button: yellow underline while waiting, green ACK, red NAK, grey no answer."""

    def set_outcome(self, outcome: str) -> None:
        if self.property("result") != outcome:
            self.setProperty("result", outcome)
            self.update()

    @property
    def outcome(self) -> str:
        return str(self.property("result") or "")

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 (Qt override)
        super().paintEvent(event)
        colour = outcome_colour(self.outcome)
        if colour is None:
            return
        painter = QPainter(self)
        rect = self.rect().adjusted(2, 0, -2, -1)
        painter.fillRect(rect.left(), rect.bottom() - UNDERLINE_PX + 1, rect.width(),
                         UNDERLINE_PX, colour)
        painter.end()
