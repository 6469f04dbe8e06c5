"""The window screenshots of docs/app.md: 1024x600 and 1280x800, console and parameters open.

    QT_QPA_PLATFORM=offscreen .venv/bin/python assets/screenshots.py
    xvfb-run -a env QT_QPA_PLATFORM=xcb .venv/bin/python assets/screenshots.py

The real window against the built-in emulator (the walker, the paper's timing, the demo:
streaming, flow and tracking), a settings file of its own (the default layout), the Device
parameters panel in front of the bottom tabs and the message console beside it (attitude, 100
lines a second, filtered out); after a few seconds each size is saved as
``window-<W>x<H>-<platform>.png`` here.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from PySide6.QtCore import QEventLoop, QSettings, Qt, QTimer
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QApplication

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.message_text import type_names
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.sim.config import emulator_url

SIZES = ((1024, 600), (1280, 800))
RUN_S = 7.0


def _run_for(seconds: float) -> None:
    loop = QEventLoop()
    QTimer.singleShot(round(seconds * 1000), loop.quit)
    loop.exec()


def shoot(size: tuple[int, int], out: Path, settings_dir: str) -> Path:
    width, height = size
    settings = QSettings(str(Path(settings_dir) / f"{width}x{height}.ini"),
                         QSettings.Format.IniFormat)
    url = emulator_url("walker", "paper")
    window = MainWindow(WindowOptions(StartTarget(url, "screenshot", True)), settings=settings)
    window.setWindowState(Qt.WindowState.WindowNoState)  # this size, not the first launch's
    window.resize(width, height)
    window.show()
    _run_for(0.5)
    # The device's parameters in front of the bottom tabs, the console beside them.
    # (a dock split off a tabbed one joins its tabs: out of the tabs, then beside them)
    window.removeDockWidget(window.console_dock)
    window.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, window.console_dock,
                         Qt.Orientation.Horizontal)
    window.console_dock.show()
    window.params_dock.raise_()
    window.console.set_shown_types(set(type_names()) - {"ATTITUDE"})  # 100 lines a second
    _run_for(0.5)
    bottom = window.params_dock.width() + window.console_dock.width()
    window.resizeDocks([window.params_dock, window.console_dock],
                       [bottom * 9 // 20, bottom * 11 // 20], Qt.Orientation.Horizontal)
    _run_for(RUN_S)
    platform = QGuiApplication.platformName()
    path = out / f"window-{width}x{height}-{platform}.png"
    if not window.grab().save(str(path), "PNG"):
        raise SystemExit(f"screenshots: could not write {path}")
    window.close()
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = parser.parse_args(argv)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    assert app is not None
    with tempfile.TemporaryDirectory() as settings_dir:
        for size in SIZES:
            print(shoot(size, args.out, settings_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
