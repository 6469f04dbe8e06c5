"""The main window as the GUI tests open it: shown, empty of any device, and connected by hand."""

from __future__ import annotations

from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions

CONNECT_WAIT_MS = 10_000


def open_window(qtbot, settings) -> MainWindow:
    """A shown, exposed main window with no demo connection, closed with the test."""
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    return window


def connect_to(qtbot, window: MainWindow, url: str) -> None:
    """Type ``url`` into the port box and click Connect; returns once it is connected."""
    window.connection.port_combo.setEditText(url)
    with qtbot.waitSignal(window.bridge.connected, timeout=CONNECT_WAIT_MS):
        window.connection.connect_button.click()
