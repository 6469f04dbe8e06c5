"""What the main window remembers between runs, in QSettings (GUI thread).

Window geometry and dock layout, overlays, false colour, arrow length, theme, plot window, and
the last connection (URL, baud rate, emulator scene and timing, auto-reconnect). Values read
back are checked, so a settings file edited by hand or written by another version can't break
the start: anything unusable falls back to the default.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import QByteArray, QSettings

from eyes_of_gui.app.settings_file import MARKER_KEY
from eyes_of_gui.app.theme import THEMES
from eyes_of_gui.app.views.frame_view import DEFAULT_ARROW_GAIN

if TYPE_CHECKING:
    from eyes_of_gui.app.window.main_window import MainWindow

SETTINGS_VERSION = 1
DEFAULT_SIZE = (1280, 800)


def as_bool(value: object, default: bool = False) -> bool:
    if value is None:
        return default
    if isinstance(value, str):
        return value.lower() in ("1", "true", "yes", "on")
    return bool(value)


def as_float(value: object, default: float) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return default


def _text(settings: QSettings, key: str) -> str | None:
    value = settings.value(key)
    return value if isinstance(value, str) and value else None


def restore(window: MainWindow, settings: QSettings, theme: str | None,
            auto_reconnect: bool | None) -> bool:
    """Apply saved settings; returns whether a saved dock layout was restored."""
    geometry = settings.value("window/geometry")
    if isinstance(geometry, QByteArray | bytes):
        window.restoreGeometry(QByteArray(geometry))
    else:
        window.resize(*DEFAULT_SIZE)
    state = settings.value("window/state")
    restored = isinstance(state, QByteArray | bytes) and window.restoreState(
        QByteArray(state), SETTINGS_VERSION
    )
    actions = window.actions_
    for key, action in actions.overlays.items():
        action.setChecked(as_bool(settings.value(f"view/overlay_{key}"), True))
    actions.false_colour.setChecked(as_bool(settings.value("view/false_colour"), False))
    window.set_economy_redraw(as_bool(settings.value("view/economy_redraw"), False))
    window.set_arrow_gain(as_float(settings.value("view/arrow_gain"), DEFAULT_ARROW_GAIN))
    spin = window.plots.window_spin
    spin.setValue(as_float(settings.value("plots/window_s"), spin.value()))
    name = theme or _text(settings, "view/theme") or "system"
    window.set_theme(name if name in THEMES else "system")
    connection = window.connection
    url = _text(settings, "connection/url")
    if url:
        connection.set_target(url)
    scene = _text(settings, "connection/scene")
    if scene:
        connection.set_scene(scene)
    timing = _text(settings, "connection/timing")
    if timing:
        connection.set_timing(timing)
    baud = settings.value("connection/baudrate")
    if baud is not None:
        connection.set_baudrate(int(as_float(baud, connection.baudrate())))
    if auto_reconnect is None:
        auto_reconnect = as_bool(settings.value("connection/auto_reconnect"), True)
    connection.auto_reconnect_check.setChecked(auto_reconnect)
    window.bridge.set_auto_reconnect(auto_reconnect)
    return bool(restored)


def store(window: MainWindow, settings: QSettings) -> None:
    """Save what ``restore`` reads (the connection itself is saved when it succeeds)."""
    settings.setValue(MARKER_KEY, SETTINGS_VERSION)
    settings.setValue("window/geometry", window.saveGeometry())
    settings.setValue("window/state", window.saveState(SETTINGS_VERSION))
    actions = window.actions_
    for key, action in actions.overlays.items():
        settings.setValue(f"view/overlay_{key}", action.isChecked())
    settings.setValue("view/false_colour", actions.false_colour.isChecked())
    settings.setValue("view/economy_redraw", actions.economy.isChecked())
    settings.setValue("view/arrow_gain", window.left_view.arrow_gain)
    settings.setValue("view/theme", window.theme.name)
    settings.setValue("plots/window_s", window.plots.window_s)
    connection = window.connection
    settings.setValue("connection/auto_reconnect", connection.auto_reconnect_check.isChecked())
    settings.setValue("connection/scene", connection.scene_combo.currentText())
    settings.setValue("connection/timing", connection.timing_combo.currentText())
    settings.sync()


def remember_connection(settings: QSettings, url: str, baudrate: int) -> None:
    settings.setValue("connection/url", url)
    settings.setValue("connection/baudrate", baudrate)
