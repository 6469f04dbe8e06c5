"""Settings for the graphics views that redraw live data (GUI thread)."""

from __future__ import annotations

from typing import TypeVar

from PySide6.QtWidgets import QGraphicsScene, QGraphicsView

View = TypeVar("View", bound=QGraphicsView)


def for_live_data(view: View) -> View:
    """Drop the scene's BSP index: Qt's advice for a scene of a few items that change on every
    refresh, where keeping the index costs more than it saves. Returns ``view``."""
    view.scene().setItemIndexMethod(QGraphicsScene.ItemIndexMethod.NoIndex)
    return view
