"""The shape of the window's code (issue 24, last section): a panel is one file and one row of
the registry (``window/panels.py``), from which the window makes its dock, lists it in the View
menu, saves its place and feeds it the display's snapshot; the session's logic is Qt-free."""

from __future__ import annotations

import subprocess
import sys

from PySide6.QtWidgets import QLabel

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.snapshot import DisplaySnapshot
from eyes_of_gui.app.window import main_window, panels
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions

FLOWING = "emulator://?seed=51&timing=fast&fps=60&mode=flow&scene=walker"
WAIT_MS = 10_000


class FrameCounter(QLabel):
    """A panel as docs/app.md adds one: it counts the frames the display showed."""

    def __init__(self) -> None:
        super().__init__("no frame yet")
        self.setObjectName("frameCounter")
        self.frames = 0

    def show_snapshot(self, snapshot: DisplaySnapshot) -> None:
        if snapshot.new_frame and snapshot.frame is not None:
            self.frames += 1
            self.setText(f"{self.frames} frames, last #{snapshot.frame.frame_id}")


def _with_counter(monkeypatch) -> None:
    row = panels.Panel("counter", "Frame counter", panels.BOTTOM, lambda c: FrameCounter(),
                       reads=panels.SNAPSHOT, tab_with="plots")
    monkeypatch.setattr(main_window, "PANELS", (*panels.PANELS, row))


def test_a_panel_is_one_registry_row(qtbot, settings, monkeypatch):
    _with_counter(monkeypatch)
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    assert isinstance(window.counter, FrameCounter)
    assert window.counter_dock.objectName() == "counterDock"
    assert window.counter_dock in window.docks
    view_menu = next(a.menu() for a in window.menuBar().actions()
                     if a.text().replace("&", "") == "View")
    assert "Frame counter" in [a.text() for a in view_menu.actions()]
    window.connection.port_combo.setEditText(FLOWING)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.connection.connect_button.click()
    qtbot.waitUntil(lambda: window.counter.frames >= 3, timeout=WAIT_MS)
    assert window.counter.text().startswith(f"{window.counter.frames} frames")
    # Its place is saved with the layout and restored.
    window.counter_dock.setFloating(True)
    window.close()
    again = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(again)
    assert again.counter_dock.isFloating()
    again.close()


def test_the_registry_makes_every_dock_the_window_had():
    names = [panel.name for panel in panels.PANELS]
    assert names == ["connection", "readout", "plots", "pid", "params", "analysis", "console",
                     "histogram"]
    assert [p.name for p in panels.PANELS if p.reads == panels.SNAPSHOT] == [
        "pid", "console", "histogram"]


def test_the_apps_model_imports_no_qt():
    """The Qt-free logic loads and works without Qt (the import contract checks the code)."""
    code = ("import sys\n"
            "import eyes_of_gui.app.model.telemetry, eyes_of_gui.app.model.param_jobs\n"
            "import eyes_of_gui.app.model.command_status, eyes_of_gui.app.model.message_text\n"
            "import eyes_of_gui.app.model.snapshot, eyes_of_gui.app.model.words\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('PySide6', 'shiboken6', 'pyqtgraph')]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_what_is_stale_is_worked_out_without_qt():
    from eyes_of_gui.app.model.freshness import FLOW_STALE_S, GROUPS, Freshness
    from eyes_of_gui.app.views.readout import FIELD_GROUPS
    from eyes_of_gui.protocol.messages import Status, StatusFlags

    assert tuple(FIELD_GROUPS) == GROUPS
    fresh = Freshness(frame_s=10.0, flow_s=10.0, attitude_s=10.0)
    assert fresh.stale_groups(10.5) == set()
    assert fresh.stale_groups(10.0 + FLOW_STALE_S + 0.1) == {"frame", "flow", "attitude"}
    fresh.status = Status(1, 1, int(StatusFlags.RUNNING), 0, 5, 0, 0, 211_300)
    assert fresh.stale_groups(10.5) == {"flow"}  # running, flow off
    assert fresh.device_fps() == 1e6 / 211_300
    fresh.link_open = False
    assert fresh.stale_groups(10.5) == set(GROUPS) and fresh.device_fps() is None
