"""The window's panels, one row each: what a panel is made from, its dock, title and place,
and what it reads (GUI thread).

The window builds every dock from ``PANELS`` in order (``MainWindow._build_panels``), lists
them in the View menu, and saves and restores their layout by the dock's object name
(``<name>Dock``). A panel that reads the display's ``DisplaySnapshot`` (``reads=SNAPSHOT``)
gets it in its ``show_snapshot`` after every display tick. Adding a panel is one file (the
widget, in ``views/``) and one row here; docs/app.md shows one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtCore import QSettings, Qt
from PySide6.QtWidgets import QWidget

from eyes_of_gui.app.plots.live_plots import LivePlots
from eyes_of_gui.app.record_replay.analysis_panel import AnalysisPanel
from eyes_of_gui.app.session.bridge import LinkBridge
from eyes_of_gui.app.status_sink import StatusSink
from eyes_of_gui.app.views.connection_panel import ConnectionPanel
from eyes_of_gui.app.views.console import ConsolePanel
from eyes_of_gui.app.views.frame_view import FrameView
from eyes_of_gui.app.views.histogram import PixelHistogram, views_pixels
from eyes_of_gui.app.views.param_panel import ParamPanel
from eyes_of_gui.app.views.pid_panel import PidPanel
from eyes_of_gui.app.views.readout import ReadoutPanel

SNAPSHOT = "snapshot"
"""``Panel.reads``: the panel's ``show_snapshot(DisplaySnapshot)`` is called every tick."""
TOP = Qt.DockWidgetArea.TopDockWidgetArea
RIGHT = Qt.DockWidgetArea.RightDockWidgetArea
BOTTOM = Qt.DockWidgetArea.BottomDockWidgetArea


@dataclass
class PanelContext:
    """What a panel may be made from (never the window): the link, the settings, the status
    line, the frame views, whether the device tracks, and the panels made before it."""

    bridge: LinkBridge
    settings: QSettings
    status: StatusSink
    left_view: FrameView
    right_view: FrameView
    is_tracking: Callable[[], bool]
    made: dict[str, QWidget]


@dataclass(frozen=True)
class Panel:
    """One dock: ``name`` is the window's attribute for the widget (and ``<name>Dock`` the
    dock's object name), ``make`` builds the widget."""

    name: str
    title: str
    area: Qt.DockWidgetArea
    make: Callable[[PanelContext], QWidget]
    reads: str | None = None
    """``SNAPSHOT``: it reads the display's snapshot (``show_snapshot``); None: what it shows
    is pushed to it by the window or the display, or it shows no live data."""
    tab_with: str | None = None
    """The panel whose tabs it joins (bottom area)."""
    scrolls: bool = False
    """Put in a scroll area: it keeps its size on a short screen and the dock scrolls."""
    replay_only: bool = False
    """Shown in replay mode only, and not listed in the View menu."""


def _pid(context: PanelContext) -> PidPanel:
    panel = context.made["pid"]
    assert isinstance(panel, PidPanel)
    return panel


PANELS: tuple[Panel, ...] = (
    Panel("connection", "Connection", TOP, lambda c: ConnectionPanel()),
    Panel("readout", "Readout (8)", RIGHT, lambda c: ReadoutPanel()),
    Panel("plots", "Live plots", BOTTOM, lambda c: LivePlots()),
    Panel("pid", "PID", BOTTOM, lambda c: PidPanel(is_tracking=c.is_tracking),
          reads=SNAPSHOT, tab_with="plots", scrolls=True),
    Panel("params", "Device parameters", BOTTOM, lambda c: ParamPanel(pid_panel=_pid(c)),
          tab_with="plots"),
    Panel("analysis", "Analysis", BOTTOM, lambda c: AnalysisPanel(), tab_with="plots",
          replay_only=True),
    Panel("console", "Console", BOTTOM, lambda c: ConsolePanel(c.bridge.message_log),
          reads=SNAPSHOT, tab_with="plots"),
    Panel("histogram", "Histogram", BOTTOM,
          lambda c: PixelHistogram(views_pixels(c.left_view, c.right_view)),
          reads=SNAPSHOT, tab_with="plots"),
)
