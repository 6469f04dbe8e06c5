"""What the main window remembers between runs, in QSettings (GUI thread).

``SETTINGS`` is the one table of keys: each with its type, its default, how the window shows a
saved value and how it reads the value to save (None: saved elsewhere, the connection when it
succeeds). Values are read with ``QSettings.value(key, default, type=...)``; one that is
unusable (a file edited by hand or written by another version) falls back to the default, so
it can't break the start. Window geometry and the dock layout are kept beside the table, as Qt
state blobs. A new remembered setting is one row here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from PySide6.QtCore import QByteArray, QSettings, QSize, Qt
from PySide6.QtGui import QAction, QGuiApplication, QScreen

from eyes_of_gui.app.plots.live_plots import DEFAULT_WINDOW_S, LivePlots
from eyes_of_gui.app.settings_file import MARKER_KEY
from eyes_of_gui.app.startup import DEMO_SCENE
from eyes_of_gui.app.theme import THEMES, ThemeManager
from eyes_of_gui.app.views.connection_panel import ConnectionPanel
from eyes_of_gui.app.views.frame_view import DEFAULT_ARROW_GAIN, FrameView
from eyes_of_gui.protocol.transports import DEFAULT_BAUDRATE
from eyes_of_gui.sim.config import DEFAULT_TIMING

SETTINGS_VERSION = 1
DEFAULT_SIZE = (1280, 800)
FRAME_ALLOWANCE = (16, 48)
"""What a window manager's frame and title bar may add to a window (px), before it shows."""
GEOMETRY_KEY = "window/geometry"
STATE_KEY = "window/state"
URL_KEY = "connection/url"
BAUDRATE_KEY = "connection/baudrate"
RECENT_KEY = "connection/recent"
RECENT_PORTS = 8
THEME_KEY = "view/theme"
AUTO_RECONNECT_KEY = "connection/auto_reconnect"


class Remembered(Protocol):
    """What of the main window is remembered: its geometry and layout (Qt's), the menu entries,
    panels and view settings the table shows saved values in and reads them from."""

    menu_actions: dict[str, QAction]
    connection: ConnectionPanel
    plots: LivePlots
    left_view: FrameView
    theme: ThemeManager

    def set_arrow_gain(self, gain: float) -> None: ...

    def set_theme(self, name: str) -> None: ...

    def saveGeometry(self) -> QByteArray: ...  # noqa: N802 (Qt's names)

    def restoreGeometry(self, geometry: QByteArray) -> bool: ...  # noqa: N802

    def saveState(self, version: int = 0) -> QByteArray: ...  # noqa: N802

    def restoreState(self, state: QByteArray, version: int = 0) -> bool: ...  # noqa: N802

    def resize(self, width: int, height: int) -> None: ...

    def move(self, x: int, y: int) -> None: ...

    def screen(self) -> QScreen: ...

    def minimumSizeHint(self) -> QSize: ...  # noqa: N802

    def windowState(self) -> Qt.WindowState: ...  # noqa: N802

    def setWindowState(self, state: Qt.WindowState) -> None: ...  # noqa: N802


@dataclass(frozen=True)
class Setting:
    """One remembered value (see the module docstring)."""

    key: str
    type: type
    default: Any
    show: Callable[[Remembered, Any], object]
    read: Callable[[Remembered], Any] | None
    valid: Callable[[Any], bool] = bool


def _checked(key: str, action: str, default: bool) -> Setting:
    """A checkable menu entry's state (``show`` checks it, which runs its slot)."""
    return Setting(key, bool, default,
                   lambda w, on: w.menu_actions[action].setChecked(on),
                   lambda w: w.menu_actions[action].isChecked(), valid=lambda _on: True)


SETTINGS: tuple[Setting, ...] = (
    *(_checked(f"view/overlay_{key}", f"{key}OverlayAction", True)
      for key in ("flow", "correction", "scale")),
    _checked("view/false_colour", "falseColourAction", False),
    Setting("view/arrow_gain", float, DEFAULT_ARROW_GAIN, lambda w, g: w.set_arrow_gain(g),
            lambda w: w.left_view.arrow_gain, valid=lambda g: g > 0),
    Setting("plots/window_s", float, DEFAULT_WINDOW_S, lambda w, s: w.plots.window_spin.setValue(s),
            lambda w: w.plots.window_s, valid=lambda s: s > 0),
    Setting(THEME_KEY, str, "system", lambda w, name: w.set_theme(name),
            lambda w: w.theme.name, valid=lambda name: name in THEMES),
    Setting(URL_KEY, str, "", lambda w, url: url and w.connection.set_target(url), None),
    Setting("connection/scene", str, DEMO_SCENE, lambda w, s: w.connection.set_scene(s),
            lambda w: w.connection.scene_combo.currentText()),
    Setting("connection/timing", str, DEFAULT_TIMING, lambda w, t: w.connection.set_timing(t),
            lambda w: w.connection.timing_combo.currentText()),
    Setting(BAUDRATE_KEY, int, DEFAULT_BAUDRATE, lambda w, b: w.connection.set_baudrate(b),
            None, valid=lambda b: b > 0),
    Setting(AUTO_RECONNECT_KEY, bool, True,
            lambda w, on: w.connection.auto_reconnect_check.setChecked(on),
            lambda w: w.connection.auto_reconnect_check.isChecked(), valid=lambda _on: True),
)


def value(settings: QSettings, setting: Setting) -> Any:
    """The saved value of ``setting``, or its default when there is none or it is unusable."""
    try:
        saved = settings.value(setting.key, setting.default, type=setting.type)
    except (TypeError, ValueError):
        return setting.default
    return saved if setting.valid(saved) else setting.default


def restore(window: Remembered, settings: QSettings, overrides: Mapping[str, Any]) -> bool:
    """Show what was saved (``overrides``, by key, win: the command line's); returns whether a
    saved dock layout was restored."""
    geometry = settings.value(GEOMETRY_KEY)
    if isinstance(geometry, QByteArray | bytes):
        window.restoreGeometry(QByteArray(geometry))
    else:
        fit_first_launch(window)
    state = settings.value(STATE_KEY)
    restored = isinstance(state, QByteArray | bytes) and window.restoreState(
        QByteArray(state), SETTINGS_VERSION
    )
    window.connection.set_recent(recent_ports(settings))
    for setting in SETTINGS:
        override = overrides.get(setting.key)
        setting.show(window, value(settings, setting) if override is None else override)
    return bool(restored)


def fit_first_launch(window: Remembered) -> None:
    """The first launch's size: ``DEFAULT_SIZE`` where it fits whole, frame and title bar
    included, on the screen the window opens on (its available geometry: without panels and
    docks); otherwise maximised, so nothing (the readout, Disconnect, the status bar) is off
    the screen of a 1024x600 or 1280x800 laptop."""
    screen = window.screen() or QGuiApplication.primaryScreen()
    width, height = DEFAULT_SIZE
    if screen is None:
        window.resize(width, height)
        return
    room = screen.availableGeometry()
    least = window.minimumSizeHint()
    fits = (width + FRAME_ALLOWANCE[0] <= room.width()
            and height + FRAME_ALLOWANCE[1] <= room.height())
    if fits or least.width() > room.width() or least.height() > room.height():
        # (A screen smaller than the window's minimum can't show it whole either way.)
        window.resize(width, height)
        window.move(room.left() + max(room.width() - width - FRAME_ALLOWANCE[0], 0) // 2,
                    room.top() + max(room.height() - height - FRAME_ALLOWANCE[1], 0) // 2)
        return
    window.resize(min(width, room.width() - FRAME_ALLOWANCE[0]),
                  min(height, room.height() - FRAME_ALLOWANCE[1]))
    window.setWindowState(window.windowState() | Qt.WindowState.WindowMaximized)


def store(window: Remembered, settings: QSettings) -> None:
    """Save what ``restore`` shows (the connection itself is saved when it succeeds)."""
    settings.setValue(MARKER_KEY, SETTINGS_VERSION)
    settings.setValue(GEOMETRY_KEY, window.saveGeometry())
    settings.setValue(STATE_KEY, window.saveState(SETTINGS_VERSION))
    for setting in SETTINGS:
        if setting.read is not None:
            settings.setValue(setting.key, setting.read(window))
    settings.sync()


def remember_connection(settings: QSettings, url: str, baudrate: int) -> list[str]:
    """Keep the connection made; returns the recent ports, newest first."""
    settings.setValue(URL_KEY, url)
    settings.setValue(BAUDRATE_KEY, baudrate)
    ports = [url, *(u for u in recent_ports(settings) if u != url)][:RECENT_PORTS]
    settings.setValue(RECENT_KEY, ports)
    return ports


def recent_ports(settings: QSettings) -> list[str]:
    """The ports connected to lately, newest first (an unusable value: none)."""
    saved = settings.value(RECENT_KEY, [])
    if isinstance(saved, str):
        saved = [saved]
    return [u for u in saved if isinstance(u, str) and u][:RECENT_PORTS] if isinstance(
        saved, list) else []
