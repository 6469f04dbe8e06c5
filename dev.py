#!/usr/bin/env python3
"""One entry point for developers: set up the virtual environment, then run the app, test or bench.

Runs with nothing but a Python 3.10+ interpreter: it creates ``.venv`` beside this file, installs
the project with the extras a command needs (again only when ``pyproject.toml``, the C core's
sources or the build backend changed: the install compiles the core, with the system's C
compiler or else with ziglang from PyPI), checks that Qt's system libraries are present, and
runs the command inside that environment.

    python3 dev.py run [app args...]       the desktop app (emulator when no platform is plugged in)
    python3 dev.py test [pytest args...]   whole suite, headless (offscreen Qt), then the GUI
                                           tests again on a real X server (Xvfb), if there is one;
                                           first the C core's self-test under the sanitizers (with
                                           gcc or clang and make), its NUCLEO image and its tests
                                           on an emulated Cortex-M4 (with the ARM tools)
    python3 dev.py bench NAME [args...]    a script from benchmarks/ (installs the bench extra)
    python3 dev.py firmware [targets...]   make -C firmware (default: the host library, the
                                           sanitized self-test run, the size and stack report)
    python3 dev.py firmware --target nucleo   the NUCLEO-L476RG image, firmware/build/nucleo/
    python3 dev.py firmware --test-m4      the core's tests on an emulated Cortex-M4 (qemu)
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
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
LIBRARY_PACKAGES = {
    "libEGL.so.1": "libegl1",
    "libGL.so.1": "libgl1",
    "libGLX.so.0": "libglx0",
    "libOpenGL.so.0": "libopengl0",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libfontconfig.so.1": "libfontconfig1",
    "libfreetype.so.6": "libfreetype6",
    "libdbus-1.so.3": "libdbus-1-3",
    "libglib-2.0.so.0": "libglib2.0-0",
    "libgthread-2.0.so.0": "libglib2.0-0",
    # What the X11 (xcb) platform plugin needs on top: `ldd` on PySide6's libqxcb.so.
    "libxcb-cursor.so.0": "libxcb-cursor0",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libxcb-icccm.so.4": "libxcb-icccm4",
    "libxcb-keysyms.so.1": "libxcb-keysyms1",
    "libxcb-image.so.0": "libxcb-image0",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-render-util.so.0": "libxcb-render-util0",
    "libxcb-render.so.0": "libxcb-render0",
    "libxcb-shape.so.0": "libxcb-shape0",
    "libxcb-shm.so.0": "libxcb-shm0",
    "libxcb-sync.so.1": "libxcb-sync1",
    "libxcb-util.so.1": "libxcb-util1",
    "libxcb-xfixes.so.0": "libxcb-xfixes0",
    "libxcb-xkb.so.1": "libxcb-xkb1",
    "libxcb.so.1": "libxcb1",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libX11.so.6": "libx11-6",
}
"""The Debian/Ubuntu package of each system library a Qt plugin of PySide6 may miss."""
QT_DISPLAY_PACKAGES = (
    "libxcb-cursor0 libxkbcommon-x11-0 libxcb-icccm4 libxcb-keysyms1 libxcb-image0 "
    "libxcb-randr0 libxcb-render-util0 libxcb-render0 libxcb-shape0 libxcb-shm0 libxcb-sync1 "
    "libxcb-util1 libxcb-xfixes0 libxcb-xkb1 libxcb1 libx11-xcb1 libx11-6"
)
"""Everything the X11 (xcb) platform plugin needs beyond ``QT_SYSTEM_PACKAGES``."""
GUI_TESTS = "tests/test_gui_*.py"
"""The tests run a second time on a real X server (Xvfb): focus, keys, the window manager."""
NO_XVFB = "--no-xvfb"
"""``dev.py test --no-xvfb``: the offscreen run only."""
EXIT_NO_TESTS = 5
"""pytest's exit status when its arguments select no test."""
EXIT_INTERRUPTED = 130
"""Ctrl-C while this script itself works (setting up the venv): the shell's code for SIGINT."""


def venv_python() -> Path:
    scripts = "Scripts" if os.name == "nt" else "bin"
    return VENV_DIR / scripts / ("python.exe" if os.name == "nt" else "python")


INSTALL_INPUTS = ("pyproject.toml", "build_backend/**/*.py", "firmware/core/**/*.[ch]",
                  "firmware/port/host/*.[ch]")
"""What the install is made from besides the Python sources (an editable install serves those
as they are): the project's metadata, the build backend, and the C core it compiles."""


def _stamp(extras: tuple[str, ...]) -> tuple[Path, str]:
    digest = hashlib.sha256(",".join(extras).encode())
    for pattern in INSTALL_INPUTS:
        for path in sorted(ROOT.glob(pattern)):
            digest.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes())
    return VENV_DIR / f".installed-{'-'.join(extras) or 'base'}", digest.hexdigest()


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


def platform_plugin(platform: str) -> Path | None:
    """The venv's Qt platform plugin for ``platform`` (``libqxcb.so`` for "xcb"), if any."""
    pattern = f"lib/python*/site-packages/PySide6/Qt/plugins/platforms/libq{platform}.so"
    return next(iter(sorted(VENV_DIR.glob(pattern))), None)


def missing_libraries(plugin: Path) -> list[str]:
    """The shared libraries ``plugin`` needs, itself or through Qt's own libraries, that the
    system lacks (``ldd``'s "not found"); none where ``ldd`` can't tell."""
    try:
        result = subprocess.run(["ldd", str(plugin)], capture_output=True, text=True,
                                check=False, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return []
    return sorted(set(re.findall(r"^\s*(\S+) => not found", result.stdout, re.MULTILINE)))


def install_command(libraries: list[str]) -> str:
    """``sudo apt-get install ...`` for ``libraries``, and the names of any it knows no
    package for."""
    packages = sorted({LIBRARY_PACKAGES[lib] for lib in libraries if lib in LIBRARY_PACKAGES})
    unknown = [lib for lib in libraries if lib not in LIBRARY_PACKAGES]
    command = f"sudo apt-get install {' '.join(packages)}" if packages else ""
    if unknown:
        command += f"{'; and ' if command else ''}the packages that provide {', '.join(unknown)}"
    return command


def plugin_problem(platform: str) -> str | None:
    """Which system libraries the Qt platform plugin ``platform`` lacks, with the command that
    installs them (None: none is missing, or this is not Linux)."""
    if not sys.platform.startswith("linux"):
        return None
    plugin = platform_plugin(platform)
    missing = missing_libraries(plugin) if plugin is not None else []
    if not missing:
        return None
    return (f"Qt's {platform} platform plugin needs {', '.join(missing)}, which "
            f"{'is' if len(missing) == 1 else 'are'} not installed.\n"
            f"  On Debian/Ubuntu: {install_command(missing)}")


def check_qt(python: Path, platform: str = "offscreen") -> None:
    """Fail with a plain instruction when a system library that Qt needs on ``platform`` is
    missing: first those its platform plugin links against (``ldd``; on X11, Qt would abort the
    app naming one at most), then whatever else a QApplication on it fails for."""
    problem = plugin_problem(platform)
    if problem is not None:
        hint = ("\n  Or run it without a window: QT_QPA_PLATFORM=offscreen python3 dev.py run "
                "--screenshot shot.png --quit-after 8") if platform == "xcb" else ""
        what = (f"open a window on the display {os.environ.get('DISPLAY')}"
                if platform == "xcb" else f"start on the {platform} platform")
        sys.exit(f"dev.py: Qt cannot {what}: {problem}{hint}")
    probe = "from PySide6 import QtGui, QtWidgets; QtWidgets.QApplication([])"
    env = {**os.environ, "QT_QPA_PLATFORM": platform}
    result = subprocess.run(
        [str(python), "-c", probe], env=env, capture_output=True, text=True, check=False
    )
    if result.returncode == 0:
        return
    missing = re.findall(r"(lib[\w.+-]+\.so[\w.]*): cannot open shared object file", result.stderr)
    said = "  Qt said:\n    " + "\n    ".join(result.stderr.strip().splitlines()[-5:])
    if platform == "xcb" and "could not connect to display" in result.stderr:
        sys.exit(
            f"dev.py: no X server answers on the display {os.environ.get('DISPLAY')}: start it "
            "or set DISPLAY to one that runs.\n"
            "  Or run it without a window: QT_QPA_PLATFORM=offscreen python3 dev.py run "
            "--screenshot shot.png --quit-after 8\n" + said
        )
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


FIRMWARE_DIR = ROOT / "firmware"
FIRMWARE_HINT = "sudo apt-get install gcc make"


def sanitizing_compiler() -> str | None:
    """The C compiler ``make -C firmware`` builds the sanitized self-test and the size report
    with: ``$CC``, else gcc or clang on PATH (zig has no AddressSanitizer); None without one or
    without make."""
    if shutil.which("make") is None:
        return None
    chosen = os.environ.get("CC", "").strip()
    if chosen:
        return chosen if shutil.which(chosen.split()[0]) else None
    return next((found for name in ("cc", "gcc", "clang") if (found := shutil.which(name))),
                None)


def make_firmware(targets: tuple[str, ...], compiler: str) -> int:
    return subprocess.run(["make", "-s", "-C", str(FIRMWARE_DIR), f"CC={compiler}", *targets],
                          check=False).returncode


def build_selftest() -> int:
    """Before the tests: the C core's self-test under AddressSanitizer and UBSan (``make -C
    firmware san``; the fuzz test runs it); without gcc or clang and make, one line saying so
    and 0 (the emulator needs neither: the install compiled its core)."""
    compiler = sanitizing_compiler()
    if compiler is None:
        print("dev.py: no gcc or clang with make, so the C core's self-test under the "
              f"sanitizers is skipped ({FIRMWARE_HINT})", flush=True)
        return 0
    return make_firmware(("san",), compiler)


CROSS_PACKAGES = {"arm-none-eabi-gcc": "gcc-arm-none-eabi libnewlib-arm-none-eabi",
                  "qemu-system-arm": "qemu-system-arm"}
"""The Cortex-M4 tools (Debian packages), for the NUCLEO image and the tests on an emulated M4."""
M4_VECTORS = FIRMWARE_DIR / "build" / "m4" / "m4_vectors.h"


def cross_missing(*, qemu: bool) -> str | None:
    """The apt-get line for the missing Cortex-M4 tools, or None when they are all here."""
    needed = [tool for tool in CROSS_PACKAGES if qemu or tool != "qemu-system-arm"]
    missing = [CROSS_PACKAGES[tool] for tool in needed if shutil.which(tool) is None]
    return f"sudo apt-get install {' '.join(missing)}" if missing else None


def cross_make(target: str) -> int:
    return subprocess.run(["make", "-s", "-C", str(FIRMWARE_DIR), "-f", "cross.mk", target],
                          check=False).returncode


def build_nucleo() -> int:
    """The NUCLEO-L476RG image (firmware/build/nucleo/eyes-of-nucleo.elf) and its sizes."""
    hint = cross_missing(qemu=False)
    if hint:
        print(f"dev.py: no arm-none-eabi-gcc, so no NUCLEO image ({hint})", flush=True)
        return 1
    return cross_make("nucleo")


def test_m4(python: Path) -> int:
    """The core's tests built for the Cortex-M4 and run under qemu-system-arm: the vectors
    (made by the model, in python) and the sanitized self-test's fuzzing, on the M4."""
    hint = cross_missing(qemu=True)
    if hint:
        print(f"dev.py: no Cortex-M4 tools, so the emulated-M4 tests did not run ({hint})",
              flush=True)
        return 1
    M4_VECTORS.parent.mkdir(parents=True, exist_ok=True)
    made = subprocess.run([str(python), str(FIRMWARE_DIR / "tools" / "gen_m4_vectors.py"),
                           str(M4_VECTORS)], check=False).returncode
    return made or cross_make("m4-test")


def run_cross(python: Path) -> int:
    """The NUCLEO image and the emulated-M4 tests when the ARM tools are here; else one line
    (the board twin's tests, tests/test_twin.py, then skip in one line of their own)."""
    hint = cross_missing(qemu=True)
    if hint:
        print(f"dev.py: the NUCLEO image, the emulated-M4 tests and the board twin are skipped: "
              f"{hint}", flush=True)
        return 0
    return build_nucleo() or test_m4(python)


def run_firmware(targets: list[str]) -> int:
    """``dev.py firmware``: ``make -C firmware`` builds the C core's host library, runs its
    self-test under the sanitizers and its size report (or the make targets given), with gcc
    or clang; ``--target nucleo`` builds the board image, ``--test-m4`` runs the tests on an
    emulated Cortex-M4."""
    nucleo = "--target" in targets and targets[targets.index("--target") + 1:][:1] == ["nucleo"]
    m4 = "--test-m4" in targets
    if nucleo or m4:
        code = build_nucleo() if nucleo else 0
        return code or (test_m4(ensure_venv(("test",))) if m4 else 0)
    compiler = sanitizing_compiler()
    if compiler is None:
        print(f"dev.py: dev.py firmware needs make and gcc or clang ({FIRMWARE_HINT}); the "
              "emulator does not: its install compiles the core", file=sys.stderr, flush=True)
        return 1
    return make_firmware(tuple(targets) or ("host", "check", "report"), compiler)


def run_tests(pytest_args: list[str]) -> int:
    """The suite offscreen, then the GUI tests on a real X server (``run_on_xvfb``) unless the
    first run failed or ``--no-xvfb`` is among the arguments; the C core's sanitized self-test
    and the Cortex-M4 parts are built first, where their tools are."""
    python = ensure_venv(("test",))
    check_qt(python)
    if build_selftest() != 0:
        print("dev.py: building the C core's sanitized self-test failed (see above)",
              file=sys.stderr, flush=True)
        return 1
    if run_cross(python) != 0:
        print("dev.py: the Cortex-M4 build or its tests failed (see above)", file=sys.stderr,
              flush=True)
        return 1
    xvfb = NO_XVFB not in pytest_args
    pytest_args = [arg for arg in pytest_args if arg != NO_XVFB]
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    code = run_child([str(python), "-m", "pytest", "-p", "no:xvfb", *pytest_args], env)
    if code != 0 or not xvfb:
        return code
    return run_on_xvfb(python, pytest_args)


def xvfb_problem() -> str | None:
    """Why the GUI tests can't run on Xvfb here (None: they can)."""
    if not sys.platform.startswith("linux"):
        return "Xvfb is for Linux"
    if shutil.which("Xvfb") is None:
        return "Xvfb is not installed (sudo apt-get install xvfb)"
    problem = plugin_problem("xcb")
    return None if problem is None else problem.replace("\n  On Debian/Ubuntu:", " -")


def names_tests(pytest_args: list[str]) -> bool:
    """Whether the arguments name tests (a file, folder or node id) rather than only options."""
    return any(not arg.startswith("-") and Path(arg.split("::")[0]).exists()
               for arg in pytest_args)


def run_on_xvfb(python: Path, pytest_args: list[str]) -> int:
    """The GUI tests (or the tests named) again, on the xcb platform under an Xvfb server that
    pytest-xvfb starts: offscreen Qt has no real focus, keyboard or window manager. Says in
    one line when there is no Xvfb, and passes."""
    problem = xvfb_problem()
    if problem is not None:
        print(f"dev.py: GUI tests ran offscreen only: {problem}", flush=True)
        return 0
    targets = [] if names_tests(pytest_args) else sorted(
        str(path.relative_to(ROOT)) for path in ROOT.glob(GUI_TESTS))
    print("dev.py: the GUI tests again, on a real X server (Xvfb)", flush=True)
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb"}
    env.pop("WAYLAND_DISPLAY", None)
    command = [str(python), "-m", "pytest", "--xvfb-backend", "xvfb", *targets, *pytest_args]
    code = run_child(command, env)
    return 0 if code == EXIT_NO_TESTS else code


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
    commands.add_parser("test", help="run the whole test suite headless, then the GUI tests on "
                        "Xvfb (args go to pytest; --no-xvfb: headless only)")
    bench = commands.add_parser("bench", help="run a script from benchmarks/ (args go to it)")
    bench.add_argument("name", help="e.g. bench_flow")
    commands.add_parser("firmware", help="build the C firmware core, run its sanitized "
                        "self-test and size report (args: make targets); --target nucleo: the "
                        "NUCLEO-L476RG image; --test-m4: the tests on an emulated Cortex-M4")
    options, passthrough = parser.parse_known_args(argv)
    try:
        if options.command == "run":
            return run_app(passthrough)
        if options.command == "test":
            return run_tests(passthrough)
        if options.command == "firmware":
            return run_firmware(passthrough)
        return run_benchmark(options.name, passthrough)
    except KeyboardInterrupt:
        sys.stderr.write("dev.py: interrupted\n")
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
