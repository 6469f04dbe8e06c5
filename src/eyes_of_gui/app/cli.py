"""Command line of ``eyes-of-gui`` / ``python -m eyes_of_gui``: parse, set up Qt, run the window.

Main thread, which becomes the GUI thread. Bad arguments end in argparse's usage error (exit 2)
before Qt starts; ``--screenshot FILE --quit-after S`` saves a PNG of the window after ``S``
seconds and quits through the event loop, offscreen when there is no display.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

import pyqtgraph as pg
from PySide6.QtCore import QSettings, Qt, QTimer, QtMsgType, qInstallMessageHandler
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QApplication

# The app opens the emulator through its URL like any port; importing the sim package registers
# the emulator:// scheme with pyserial.
import eyes_of_gui.sim  # noqa: F401
from eyes_of_gui import __version__
from eyes_of_gui.app.settings_file import settings_file_problem
from eyes_of_gui.app.startup import DEMO_SCENE, choose_start_target
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.app.window.settings import URL_KEY
from eyes_of_gui.protocol.ports import list_ports
from eyes_of_gui.sim.config import DEFAULT_TIMING, SCENES, TIMINGS

logger = logging.getLogger(__name__)

DEFAULT_SCREENSHOT_AFTER_S = 4.0
MAX_WINDOW_SIDE = 8192
"""Larger than any screen; a window (and its screenshot) past it would not fit in memory."""
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
EXIT_NO_DISPLAY = 1
EXIT_INTERRUPTED = 130
"""Ctrl-C (the shell's code for SIGINT): the window closes as by its close button first."""


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be more than 0, got {text}")
    return value


def _baudrate(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 50 <= value <= 20_000_000:
        raise argparse.ArgumentTypeError(f"baud rate out of range (50..20000000): {text}")
    return value


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT such as 1280x800: {text!r}"
        ) from None
    if width < 320 or height < 240:
        raise argparse.ArgumentTypeError(f"window too small: {text} (at least 320x240)")
    if width > MAX_WINDOW_SIDE or height > MAX_WINDOW_SIDE:
        raise argparse.ArgumentTypeError(
            f"window too large: {text} (at most {MAX_WINDOW_SIDE}x{MAX_WINDOW_SIDE})"
        )
    return width, height


def _log_level(text: str) -> str:
    level = text.upper()
    if level not in LOG_LEVELS:
        raise argparse.ArgumentTypeError(f"choose from {', '.join(LOG_LEVELS)} (not {text!r})")
    return level


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="eyes-of-gui",
        description="Monitor and drive the Eyes OF optical-flow gimbal platform. Without "
        "--port, a plugged-in platform (ST-Link, VID 0483) is opened, otherwise the built-in "
        "emulator.",
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--emulator", action="store_true",
        help="use the built-in emulator (the default when no platform is plugged in)",
    )
    source.add_argument(
        "--port", metavar="URL",
        help="device path or URL: /dev/ttyACM0, COM3, socket://host:port, emulator://?scene=walker",
    )
    source.add_argument(
        "--replay", type=Path, metavar="FILE",
        help="play a recording (File > Open recording) instead of connecting",
    )
    parser.add_argument(
        "--record", type=Path, metavar="FILE",
        help="record the session into FILE (a new .eofrec file) from its first byte",
    )
    parser.add_argument("--baud", type=_baudrate, metavar="N", help="baud rate (default 921600)")
    parser.add_argument("--scene", choices=SCENES, metavar="NAME",
                        help=f"emulator scene: {', '.join(SCENES)} (default {DEMO_SCENE})")
    parser.add_argument("--timing", choices=TIMINGS, metavar="NAME",
                        help=f"emulator timing profile: {', '.join(TIMINGS)} "
                             f"(default {DEFAULT_TIMING})")
    parser.add_argument(
        "--no-demo", action="store_true",
        help="with the emulator, don't start streaming, flow and tracking by themselves",
    )
    parser.add_argument(
        "--no-auto-reconnect", action="store_true", help="don't reconnect after an unplug"
    )
    parser.add_argument("--theme", choices=("system", "light", "dark"), help="colour theme")
    parser.add_argument("--size", type=_size, metavar="WxH", help="window size, e.g. 1280x800")
    parser.add_argument(
        "--settings", type=Path, metavar="FILE",
        help="keep settings in this INI file instead of the user's settings",
    )
    parser.add_argument(
        "--reset-settings", action="store_true", help="forget the saved layout and connection"
    )
    parser.add_argument(
        "--log-level", type=_log_level, default="WARNING", metavar="LEVEL",
        help=f"one of {', '.join(LOG_LEVELS)} (default WARNING)",
    )
    parser.add_argument(
        "--screenshot", type=Path, metavar="FILE",
        help="save a PNG of the window after --quit-after seconds, then exit",
    )
    parser.add_argument(
        "--quit-after", type=_positive_float, metavar="SECONDS",
        help=f"quit after this many seconds (default with --screenshot: "
        f"{DEFAULT_SCREENSHOT_AFTER_S:g})",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return parser


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.settings is not None:
        args.settings = args.settings.expanduser()
        problem = settings_file_problem(args.settings)
        if problem:
            parser.error(f"--settings: {problem}")
    if args.screenshot is not None:
        args.screenshot = args.screenshot.expanduser()
        problem = screenshot_problem(args.screenshot)
        if problem:
            parser.error(f"--screenshot: {problem}")
        if args.quit_after is None:
            args.quit_after = DEFAULT_SCREENSHOT_AFTER_S
    if args.record is not None:
        if args.replay is not None:
            parser.error("--record and --replay: a replay cannot be recorded again")
        record = args.record.expanduser()
        if record.exists():
            parser.error(f"--record: {record} already exists (choose another name, or delete it)")
        if not record.resolve().parent.is_dir():
            parser.error(f"--record: the folder {record.resolve().parent} does not exist")
        args.record = record
    if args.replay is not None:
        replay = args.replay.expanduser()
        if not replay.is_file():
            parser.error(f"--replay: no such file: {replay}")
        args.replay = replay
    return args


def screenshot_problem(path: Path) -> str | None:
    """Why a PNG can't be saved at ``path`` at the end of the run, or None when it can.

    Only a new file or an earlier PNG is replaced, so a mistyped name can't overwrite a
    recording or a document.
    """
    folder = path.resolve().parent
    if not folder.is_dir():
        return f"the folder {folder} does not exist"
    if path.is_dir():
        return f"{path} is a folder"
    if path.exists():
        try:
            with path.open("rb") as file:
                is_png = file.read(len(PNG_SIGNATURE)) == PNG_SIGNATURE
        except OSError as exc:
            return f"cannot read {path}: {exc.strerror or exc}"
        if not is_png:
            return f"{path} exists and is not a PNG image; it was left as it is"
        if not os.access(path, os.W_OK):
            return f"cannot write {path}: permission denied"
    elif not os.access(folder, os.W_OK | os.X_OK):
        return f"cannot write in {folder}: permission denied"
    return None


def configure_logging(level: str) -> None:
    logging.basicConfig(
        level=getattr(logging, level),
        format="eyes-of-gui: %(levelname)s: %(name)s: %(message)s",
        stream=sys.stderr,
    )


NO_DISPLAY = (
    "eyes-of-gui: no display found (DISPLAY and WAYLAND_DISPLAY are not set), so there is no "
    "window to show.\n"
    "  Run it on a desktop or under a virtual display (xvfb-run -a ...), or headless for a "
    "while: --quit-after SECONDS, with --screenshot FILE.png or --record FILE.eofrec."
)


def ensure_display(headless_run: bool) -> bool:
    """Use Qt's offscreen platform when nothing can show a window (CI, ssh, containers).

    Offscreen is only useful for a run that ends by itself (``headless_run``); otherwise the
    app would run unseen until killed, so this says why and returns False.
    """
    if os.environ.get("QT_QPA_PLATFORM"):
        return True
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        if not headless_run:
            sys.stderr.write(NO_DISPLAY + "\n")
            return False
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
        logger.info("no display found: running offscreen")
    return True


def _install_qt_message_handler() -> None:
    qt_logger = logging.getLogger("qt")
    levels = {
        QtMsgType.QtDebugMsg: logging.DEBUG,
        QtMsgType.QtInfoMsg: logging.INFO,
        QtMsgType.QtWarningMsg: logging.WARNING,
        QtMsgType.QtCriticalMsg: logging.ERROR,
        QtMsgType.QtFatalMsg: logging.CRITICAL,
    }
    # The offscreen platform warns about window features it doesn't have; that is not news.
    harmless = ("propagateSizeHints", "This plugin does not support")

    def handler(kind: QtMsgType, _context: object, message: str) -> None:
        level = levels.get(kind, logging.WARNING)
        if level == logging.WARNING and message.startswith(harmless):
            level = logging.DEBUG
        qt_logger.log(level, "%s", message)

    qInstallMessageHandler(handler)


def _quit_on_ctrl_c(interrupted: threading.Event) -> None:
    """From now on Ctrl-C sets ``interrupted`` and quits the event loop if it runs.

    Python raises no KeyboardInterrupt then: one raised inside a Qt callback while the window
    is being built would be lost, and the app would go on as if nothing was pressed.
    """

    def on_sigint(*_: object) -> None:
        interrupted.set()
        app = QApplication.instance()
        if app is not None:
            app.quit()

    signal.signal(signal.SIGINT, on_sigint)


def main(argv: Sequence[str] | None = None, interrupted: threading.Event | None = None) -> int:
    """Run the app; ``interrupted`` is set by a Ctrl-C caught before this was called."""
    interrupted = interrupted or threading.Event()
    _quit_on_ctrl_c(interrupted)
    args = parse_args(argv)
    configure_logging(args.log_level)
    if not ensure_display(headless_run=args.quit_after is not None):
        return EXIT_NO_DISPLAY
    if interrupted.is_set():
        return EXIT_INTERRUPTED

    QGuiApplication.setHighDpiScaleFactorRoundingPolicy(
        # Fractional scaling (125 %, 150 %) is drawn as such instead of rounded to 1x or 2x.
        Qt.HighDpiScaleFactorRoundingPolicy.PassThrough
    )
    _install_qt_message_handler()
    app = QApplication.instance() or QApplication([sys.argv[0] if sys.argv else "eyes-of-gui"])
    assert isinstance(app, QApplication)
    app.setOrganizationName("EyesOF")
    app.setApplicationName("eyes-of-gui")
    app.setApplicationVersion(__version__)

    pg.setConfigOptions(imageAxisOrder="row-major")

    if args.settings is not None:
        settings = QSettings(str(args.settings), QSettings.Format.IniFormat)
    else:
        settings = QSettings()
    if args.reset_settings:
        settings.clear()
    remembered = settings.value(URL_KEY)
    try:
        ports = list_ports()
    except OSError as exc:
        logger.warning("cannot list serial ports: %s", exc)
        ports = []
    target = choose_start_target(
        port=args.port, emulator=args.emulator, scene=args.scene, timing=args.timing,
        remembered_url=remembered if isinstance(remembered, str) else None, ports=ports,
    )
    logger.info("%s", target.reason)
    window = MainWindow(
        WindowOptions(
            start=target,
            baudrate=args.baud,
            demo=not args.no_demo,
            auto_reconnect=False if args.no_auto_reconnect else None,
            theme=args.theme,
            record=args.record,
            replay=args.replay,
        ),
        settings=settings,
    )
    if args.size is not None:  # that size, not the first launch's maximised window
        window.setWindowState(window.windowState() & ~Qt.WindowState.WindowMaximized)
        window.resize(*args.size)
    window.show()

    outcome = {"code": 0}
    if args.quit_after is not None:
        def finish() -> None:
            if args.screenshot is not None and not window.save_screenshot(args.screenshot):
                logger.error("could not write the screenshot %s", args.screenshot)
                outcome["code"] = 1
            app.quit()

        QTimer.singleShot(round(args.quit_after * 1000), finish)
    if interrupted.is_set():
        QTimer.singleShot(0, app.quit)
    code = app.exec()
    window.close()
    if interrupted.is_set():
        return EXIT_INTERRUPTED
    return code or outcome["code"]
