#!/usr/bin/env python3
"""One entry point for developers: set up the virtual environment, then run the app, test or bench.

Runs with nothing but a Python 3.10+ interpreter: it creates ``.venv`` beside this file, installs
the project with the extras a command needs (again only when ``pyproject.toml`` changed), checks
that Qt's system libraries are present, and runs the command inside that environment.

    python3 dev.py run [app args...]       the desktop app (emulator when no platform is plugged in)
    python3 dev.py test [pytest args...]   whole suite, headless (offscreen Qt)
    python3 dev.py bench NAME [args...]    a script from benchmarks/ (installs the bench extra)
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import signal
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV_DIR = Path(os.environ.get("EYES_OF_VENV", ROOT / ".venv"))

# Debian/Ubuntu packages that provide the shared libraries PySide6's wheels link against.
QT_SYSTEM_PACKAGES = (
    "libegl1 libgl1 libxkbcommon0 libfontconfig1 libfreetype6 libdbus-1-3 libglib2.0-0"
)
QT_DISPLAY_PACKAGES = "libxcb-cursor0 libxkbcommon-x11-0 libxcb-icccm4 libxcb-keysyms1"
EXIT_INTERRUPTED = 130
"""Ctrl-C while this script itself works (setting up the venv): the shell's code for SIGINT."""


def venv_python() -> Path:
    scripts = "Scripts" if os.name == "nt" else "bin"
    return VENV_DIR / scripts / ("python.exe" if os.name == "nt" else "python")


def _stamp(extras: tuple[str, ...]) -> tuple[Path, str]:
    fingerprint = hashlib.sha256(
        (ROOT / "pyproject.toml").read_bytes() + ",".join(extras).encode()
    ).hexdigest()
    return VENV_DIR / f".installed-{'-'.join(extras) or 'base'}", fingerprint


def is_installed(extras: tuple[str, ...]) -> bool:
    """Whether the venv holds the current project with ``extras`` (no install needed)."""
    stamp, fingerprint = _stamp(extras)
    return venv_python().exists() and stamp.exists() and stamp.read_text() == fingerprint


def ensure_venv(extras: tuple[str, ...]) -> Path:
    """Create the venv if needed and install the project with ``extras`` when anything changed."""
    python = venv_python()
    if not python.exists():
        print(f"dev.py: creating virtual environment in {VENV_DIR}", flush=True)
        # Only a broken venv of ours (it has its pyvenv.cfg) is wiped first; a folder named by
        # EYES_OF_VENV that holds anything else keeps it.
        ours = (VENV_DIR / "pyvenv.cfg").is_file()
        venv.EnvBuilder(with_pip=True, clear=ours).create(VENV_DIR)
    stamp, fingerprint = _stamp(extras)
    if not stamp.exists() or stamp.read_text() != fingerprint:
        spec = f"{ROOT}[{','.join(extras)}]" if extras else str(ROOT)
        print(f"dev.py: installing {spec} (editable)", flush=True)
        pip = [str(python), "-m", "pip", "install", "--disable-pip-version-check", "-q"]
        subprocess.run([*pip, "--upgrade", "pip"], check=True)
        subprocess.run([*pip, "-e", spec], check=True)
        stamp.write_text(fingerprint)
    return python


def window_platform() -> str:
    """The Qt platform the app will use: X11 where a display is set on Linux, else offscreen
    (or whatever ``QT_QPA_PLATFORM`` asks for)."""
    chosen = os.environ.get("QT_QPA_PLATFORM")
    if chosen:
        return chosen
    on_x11 = sys.platform.startswith("linux") and os.environ.get("DISPLAY")
    return "xcb" if on_x11 else "offscreen"


def check_qt(python: Path, platform: str = "offscreen") -> None:
    """Fail with a plain instruction when a system library that Qt needs on ``platform`` is
    missing (on X11, Qt would otherwise abort the app with a message that names no package)."""
    probe = "from PySide6 import QtGui, QtWidgets; QtWidgets.QApplication([])"
    env = {**os.environ, "QT_QPA_PLATFORM": platform}
    result = subprocess.run(
        [str(python), "-c", probe], env=env, capture_output=True, text=True, check=False
    )
    if result.returncode == 0:
        return
    missing = re.findall(r"(lib[\w.+-]+\.so[\w.]*): cannot open shared object file", result.stderr)
    said = "  Qt said:\n    " + "\n    ".join(result.stderr.strip().splitlines()[-5:])
    if platform == "xcb" and not missing:
        sys.exit(
            f"dev.py: Qt cannot open a window on the display {os.environ.get('DISPLAY')}: its "
            "X11 plugin needs more system libraries.\n"
            f"  On Debian/Ubuntu: sudo apt-get install {QT_DISPLAY_PACKAGES}\n"
            "  Or run it without a window: QT_QPA_PLATFORM=offscreen python3 dev.py run "
            "--screenshot shot.png --quit-after 8\n" + said
        )
    what = f"the system library {', '.join(sorted(set(missing)))}" if missing else "Qt"
    sys.exit(
        f"dev.py: Qt cannot start: {what} is missing.\n"
        f"  On Debian/Ubuntu: sudo apt-get install {QT_SYSTEM_PACKAGES}\n"
        f"  For a real display also: sudo apt-get install {QT_DISPLAY_PACKAGES}\n" + said
    )


def run_child(command: list[str], env: dict[str, str] | None = None) -> int:
    """Run ``command`` in the project folder and return its exit status.

    Ctrl-C reaches the child from the terminal and the child decides what it means (the app
    closes its window, pytest prints its summary); this process only waits for it, so no
    KeyboardInterrupt traceback of its own is printed. A child ended by a signal gives the
    shell's 128 + signal number.
    """
    previous = signal.signal(signal.SIGINT, lambda *_: None)
    try:
        code = subprocess.run(command, cwd=ROOT, env=env, check=False).returncode
    finally:
        signal.signal(signal.SIGINT, previous)
    return 128 - code if code < 0 else code


def run_tests(pytest_args: list[str]) -> int:
    python = ensure_venv(("test",))
    check_qt(python)
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    return run_child([str(python), "-m", "pytest", *pytest_args], env)


def run_app(app_args: list[str]) -> int:
    """Launch ``python -m eyes_of_gui`` in the venv (base install: the app needs no extras).

    A venv already set up for the tests holds the base install too, so it is used as it is.
    """
    installed = next((e for e in (("test",), ("test", "bench")) if is_installed(e)), ())
    python = ensure_venv(installed)
    check_qt(python, window_platform())
    return run_child([str(python), "-m", "eyes_of_gui", *app_args])


def run_benchmark(name: str, bench_args: list[str]) -> int:
    script = ROOT / "benchmarks" / (name if name.endswith(".py") else f"{name}.py")
    if not script.exists():
        available = ", ".join(sorted(p.stem for p in (ROOT / "benchmarks").glob("bench_*.py")))
        sys.exit(f"dev.py: no benchmark {script.name}; available: {available}")
    python = ensure_venv(("test", "bench"))
    env = {**os.environ, "QT_QPA_PLATFORM": os.environ.get("QT_QPA_PLATFORM", "offscreen")}
    return run_child([str(python), str(script), *bench_args], env)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="dev.py",
        description=__doc__.splitlines()[0],
        epilog="Arguments after the command's own go to the app, pytest or the benchmark script.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("run", help="launch the desktop app (args go to it, e.g. --help)",
                        add_help=False)
    commands.add_parser("test", help="run the whole test suite headless (args go to pytest)")
    bench = commands.add_parser("bench", help="run a script from benchmarks/ (args go to it)")
    bench.add_argument("name", help="e.g. bench_flow")
    options, passthrough = parser.parse_known_args(argv)
    try:
        if options.command == "run":
            return run_app(passthrough)
        if options.command == "test":
            return run_tests(passthrough)
        return run_benchmark(options.name, passthrough)
    except KeyboardInterrupt:
        sys.stderr.write("dev.py: interrupted\n")
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
