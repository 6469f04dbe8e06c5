"""dev.py, the README's entry point: a missing Qt system library is named with the fix, and
the tests run on Xvfb too when there is one."""

from __future__ import annotations

import importlib.util
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dev():
    spec = importlib.util.spec_from_file_location("dev_entry_point", ROOT / "dev.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def no_plugin_gaps(dev, monkeypatch):
    """Qt's platform plugins lack no library (whatever this machine has), so the check goes on
    to the probe."""
    monkeypatch.setattr(dev, "missing_libraries", lambda plugin: [])


def _fake_python(tmp_path: Path, stderr: str, code: int) -> Path:
    script = tmp_path / "python"
    script.write_text(f"#!/bin/sh\necho '{stderr}' >&2\nexit {code}\n")
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    return script


@pytest.mark.skipif(sys.platform == "win32", reason="the fake interpreter is a shell script")
def test_missing_qt_library_is_named_with_the_packages_to_install(dev, tmp_path,
                                                                   no_plugin_gaps):
    python = _fake_python(
        tmp_path,
        "ImportError: libEGL.so.1: cannot open shared object file: No such file or directory",
        1,
    )
    with pytest.raises(SystemExit) as stop:
        dev.check_qt(python)
    message = str(stop.value.code)
    assert "the system library libEGL.so.1 is missing" in message
    assert f"sudo apt-get install {dev.QT_SYSTEM_PACKAGES}" in message
    assert "cannot open shared object file" in message


@pytest.mark.skipif(sys.platform == "win32", reason="the fake interpreter is a shell script")
def test_a_display_qt_cannot_open_names_the_x11_packages(dev, tmp_path, monkeypatch,
                                                          no_plugin_gaps):
    monkeypatch.setenv("DISPLAY", ":99")
    python = _fake_python(
        tmp_path, "qt.qpa.plugin: From 6.5.0, xcb-cursor0 or libxcb-cursor0 is needed to load "
        "the Qt xcb platform plugin.", 134)
    with pytest.raises(SystemExit) as stop:
        dev.check_qt(python, "xcb")
    message = str(stop.value.code)
    assert "cannot open a window on the display :99" in message
    assert f"sudo apt-get install {dev.QT_DISPLAY_PACKAGES}" in message
    assert "QT_QPA_PLATFORM=offscreen" in message


def test_the_app_is_checked_on_the_platform_it_will_use(dev, monkeypatch):
    monkeypatch.delenv("QT_QPA_PLATFORM", raising=False)
    monkeypatch.setenv("DISPLAY", ":0")
    assert dev.window_platform() == ("xcb" if sys.platform.startswith("linux") else "offscreen")
    monkeypatch.delenv("DISPLAY")
    assert dev.window_platform() == "offscreen"
    monkeypatch.setenv("QT_QPA_PLATFORM", "wayland")
    assert dev.window_platform() == "wayland"


@pytest.mark.skipif(sys.platform == "win32", reason="the fake interpreter is a shell script")
def test_working_qt_passes_the_check(dev, tmp_path, no_plugin_gaps):
    dev.check_qt(_fake_python(tmp_path, "", 0))


def test_unknown_benchmark_lists_the_available_ones(dev):
    with pytest.raises(SystemExit) as stop:
        dev.main(["bench", "no_such_benchmark"])
    assert "no benchmark no_such_benchmark.py; available:" in str(stop.value.code)
    assert "bench_flow" in str(stop.value.code)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_goes_to_the_child_and_gives_its_status_without_a_traceback(dev):
    """A terminal's Ctrl-C reaches the whole process group: here the child sends SIGINT to
    dev.py and then to itself. dev.py keeps waiting, and reports the child's end as 130."""
    child = ("import os, signal; os.kill(os.getppid(), signal.SIGINT); "
             "signal.signal(signal.SIGINT, signal.SIG_DFL); os.kill(os.getpid(), signal.SIGINT)")
    assert dev.run_child([sys.executable, "-c", child]) == 130
    assert dev.run_child([sys.executable, "-c", "raise SystemExit(3)"]) == 3


def test_a_venv_folder_that_is_not_a_venv_keeps_its_files(dev, tmp_path, monkeypatch):
    """EYES_OF_VENV naming a folder of the user's: the venv is made beside its files, not
    over them (only a broken venv of ours, with its pyvenv.cfg, is cleared first)."""
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    made: list[bool] = []

    class Builder:
        def __init__(self, *, with_pip: bool, clear: bool) -> None:
            made.append(clear)

        def create(self, path: Path) -> None:
            assert path == folder

    monkeypatch.setattr(dev, "VENV_DIR", folder)
    monkeypatch.setattr(dev.venv, "EnvBuilder", Builder)
    monkeypatch.setattr(dev, "_stamp", lambda extras: (folder / ".stamp", "x"))
    (folder / ".stamp").write_text("x")
    dev.ensure_venv(())
    assert made == [False]
    assert (folder / "notes.txt").read_text() == "keep me"
    (folder / "pyvenv.cfg").write_text("home = /nowhere\n")
    dev.ensure_venv(())
    assert made == [False, True]


@pytest.mark.skipif(sys.platform == "win32", reason="the fake interpreter is a shell script")
def test_a_display_no_server_answers_on_is_not_blamed_on_libraries(dev, tmp_path, monkeypatch,
                                                                   no_plugin_gaps):
    monkeypatch.setenv("DISPLAY", ":97")
    python = _fake_python(tmp_path, 'qt.qpa.xcb: could not connect to display :97', 134)
    with pytest.raises(SystemExit) as stop:
        dev.check_qt(python, "xcb")
    message = str(stop.value.code)
    assert message.startswith("dev.py: no X server answers on the display :97")
    assert "apt-get" not in message


@pytest.mark.skipif(sys.platform == "win32", reason="the fake interpreter is a shell script")
def test_the_x11_plugins_missing_libraries_are_named_with_their_packages(dev, tmp_path,
                                                                        monkeypatch):
    """On Debian 12 with a display, Qt aborted until libxcb-icccm4 and libxcb-keysyms1 were
    installed, naming neither: dev.py names them, from ``ldd`` on the plugin it will use."""
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("DISPLAY", ":99")
    plugin = tmp_path / "libqxcb.so"
    plugin.touch()
    monkeypatch.setattr(dev, "platform_plugin", lambda platform: plugin)
    ldd = tmp_path / "bin" / "ldd"
    ldd.parent.mkdir()
    ldd.write_text("#!/bin/sh\n"
                   "echo '\tlibxcb-icccm.so.4 => not found'\n"
                   "echo '\tlibxcb-keysyms.so.1 => not found'\n"
                   "echo '\tlibxcb.so.1 => /lib/x86_64-linux-gnu/libxcb.so.1 (0x0)'\n"
                   "echo '\tlibnew-in-qt-7.so.1 => not found'\n")
    ldd.chmod(0o755)
    monkeypatch.setenv("PATH", f"{ldd.parent}:/usr/bin:/bin")
    assert dev.missing_libraries(plugin) == [
        "libnew-in-qt-7.so.1", "libxcb-icccm.so.4", "libxcb-keysyms.so.1"]
    with pytest.raises(SystemExit) as stop:
        dev.check_qt(_fake_python(tmp_path, "", 0), "xcb")
    message = str(stop.value.code)
    assert "cannot open a window on the display :99" in message
    assert "libxcb-icccm.so.4, libxcb-keysyms.so.1" in message
    assert ("sudo apt-get install libxcb-icccm4 libxcb-keysyms1; and the packages that provide "
            "libnew-in-qt-7.so.1") in message
    assert "QT_QPA_PLATFORM=offscreen" in message


@pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("ldd") is None,
                    reason="ldd on Linux")
def test_every_x11_library_of_the_xcb_plugin_has_its_package(dev):
    """What PySide6's libqxcb.so links against from the system (``ldd``), X11 part: each has a
    package to name when it is missing."""
    import subprocess

    plugin = dev.platform_plugin("xcb")
    if plugin is None:
        pytest.skip("no xcb plugin in this venv")
    listing = subprocess.run(["ldd", str(plugin)], capture_output=True, text=True,
                             check=True).stdout
    names = {line.split()[0] for line in listing.splitlines() if "=>" in line}
    x11 = {n for n in names if n.startswith(("libxcb", "libX11", "libxkbcommon"))}
    assert x11, listing
    assert x11 <= set(dev.LIBRARY_PACKAGES), x11 - set(dev.LIBRARY_PACKAGES)
    packages = set(dev.QT_DISPLAY_PACKAGES.split()) | set(dev.QT_SYSTEM_PACKAGES.split())
    assert {dev.LIBRARY_PACKAGES[n] for n in x11} <= packages


def test_without_xvfb_the_gui_tests_say_so_in_one_line(dev, monkeypatch, capsys):
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setattr(dev.shutil, "which", lambda name: None)
    assert dev.run_on_xvfb(Path(sys.executable), []) == 0
    out = capsys.readouterr().out
    assert out == ("dev.py: GUI tests ran offscreen only: Xvfb is not installed "
                   "(sudo apt-get install xvfb)\n")


def test_with_xvfb_the_gui_tests_run_again_on_x11(dev, monkeypatch):
    runs: list[tuple[list[str], dict[str, str]]] = []
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setattr(dev.shutil, "which", lambda name: "/usr/bin/Xvfb")
    monkeypatch.setattr(dev, "missing_libraries", lambda plugin: [])
    monkeypatch.setattr(dev, "run_child", lambda command, env=None: runs.append(
        (command, env)) or dev.EXIT_NO_TESTS)
    assert dev.run_on_xvfb(Path("python"), ["-k", "keys"]) == 0  # none selected is no failure
    ((command, env),) = runs
    assert env["QT_QPA_PLATFORM"] == "xcb"
    assert command[1:5] == ["-m", "pytest", "--xvfb-backend", "xvfb"]
    assert "tests/test_gui_keys.py" in command and command[-2:] == ["-k", "keys"]
    runs.clear()
    dev.run_on_xvfb(Path("python"), ["tests/test_dev.py", "-x"])
    assert runs[0][0][5:] == ["tests/test_dev.py", "-x"]  # the tests named, not the GUI ones


def test_a_failed_or_headless_only_run_skips_xvfb(dev, monkeypatch):
    calls: list[list[str]] = []
    monkeypatch.setattr(dev, "ensure_venv", lambda extras: Path("python"))
    monkeypatch.setattr(dev, "check_qt", lambda python, platform="offscreen": None)
    monkeypatch.setattr(dev, "build_selftest", lambda: 0)
    monkeypatch.setattr(dev, "run_cross", lambda python: 0)
    monkeypatch.setattr(dev, "run_on_xvfb", lambda python, args: calls.append(["xvfb", *args]) or 0)
    monkeypatch.setattr(dev, "run_child", lambda command, env=None: calls.append(command) or 1)
    assert dev.run_tests(["-x"]) == 1
    assert calls == [["python", "-m", "pytest", "-p", "no:xvfb", "-x"]]
    calls.clear()
    monkeypatch.setattr(dev, "run_child", lambda command, env=None: calls.append(command) or 0)
    assert dev.run_tests(["--no-xvfb"]) == 0
    assert calls == [["python", "-m", "pytest", "-p", "no:xvfb"]]
    calls.clear()
    assert dev.run_tests([]) == 0
    assert calls[-1] == ["xvfb"]


def test_without_the_arm_tools_the_m4_part_is_skipped_in_one_line(dev, monkeypatch, capsys):
    monkeypatch.setattr(dev.shutil, "which", lambda name: None)
    assert dev.run_cross(Path("python")) == 0
    assert capsys.readouterr().out == (
        "dev.py: the NUCLEO image, the emulated-M4 tests and the board twin are skipped: "
        "sudo apt-get install "
        "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm\n")
    assert dev.run_firmware(["--target", "nucleo"]) == 1


def test_the_readme_lists_the_packages_dev_py_names(dev):
    readme = (ROOT / "README.md").read_text()
    blocks = [block.split("```")[0] for block in readme.split("```sh\n")[1:]]
    installs = [" ".join(block.replace("\\\n", " ").split()) for block in blocks]
    assert f"sudo apt-get install {dev.QT_SYSTEM_PACKAGES}" in installs
    assert f"sudo apt-get install {dev.QT_DISPLAY_PACKAGES}" in installs


def test_the_install_is_redone_when_the_c_core_or_the_build_backend_changes(dev, tmp_path,
                                                                             monkeypatch):
    """The install compiles the C core into the package, so a changed source of the core,
    the host port or the build backend makes dev.py install again; the Python sources don't
    (the editable install serves them as they are)."""
    for name in ("pyproject.toml", "firmware/core/src/codec.c", "firmware/core/include/eyes/x.h",
                 "firmware/port/host/host_port.c", "build_backend/eyes_of_build/core_library.py",
                 "src/eyes_of_gui/app.py"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("one")
    monkeypatch.setattr(dev, "ROOT", tmp_path)
    _, before = dev._stamp(("test",))
    (tmp_path / "src/eyes_of_gui/app.py").write_text("two")
    assert dev._stamp(("test",))[1] == before
    assert dev._stamp(())[1] != before
    for name in ("firmware/core/src/codec.c", "firmware/core/include/eyes/x.h",
                 "firmware/port/host/host_port.c", "build_backend/eyes_of_build/core_library.py"):
        (tmp_path / name).write_text("two")
        assert dev._stamp(("test",))[1] != before, name
        (tmp_path / name).write_text("one")
        assert dev._stamp(("test",))[1] == before


def test_without_gcc_or_clang_the_sanitized_self_test_is_skipped_in_one_line(dev, monkeypatch,
                                                                              capsys):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(dev.shutil, "which", lambda name: "/usr/bin/make" if name == "make"
                        else None)
    monkeypatch.setattr(dev.subprocess, "run", lambda *args, **kwargs: pytest.fail("ran make"))
    assert dev.sanitizing_compiler() is None
    assert dev.build_selftest() == 0
    assert capsys.readouterr().out == (
        "dev.py: no gcc or clang with make, so the C core's self-test under the sanitizers is "
        "skipped (sudo apt-get install gcc make)\n")
    assert dev.run_firmware([]) == 1  # asked for by name, the firmware build fails instead
    assert capsys.readouterr().err.startswith("dev.py: dev.py firmware needs make and gcc or clang")


def test_the_sanitized_self_test_is_made_with_the_compiler_found(dev, monkeypatch):
    made: list[list[str]] = []
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(dev.shutil, "which",
                        {"make": "/usr/bin/make", "clang": "/usr/bin/clang"}.get)
    monkeypatch.setattr(dev.subprocess, "run", lambda command, check: made.append(command) or
                        subprocess.CompletedProcess(command, 0))
    assert dev.build_selftest() == 0
    assert made == [["make", "-s", "-C", str(dev.FIRMWARE_DIR), "CC=/usr/bin/clang", "san"]]
    monkeypatch.setenv("CC", "gcc-12")
    assert dev.sanitizing_compiler() is None  # $CC names one that is not there: no other
    monkeypatch.setattr(dev.shutil, "which", lambda name: f"/usr/bin/{name}")
    assert dev.sanitizing_compiler() == "gcc-12"
    assert dev.run_firmware([]) == 0
    assert made[-1][-4:] == ["CC=gcc-12", "host", "check", "report"]
