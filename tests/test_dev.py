"""dev.py, the README's entry point: a missing Qt system library is named with the fix."""

from __future__ import annotations

import importlib.util
import stat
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


def _fake_python(tmp_path: Path, stderr: str, code: int) -> Path:
    script = tmp_path / "python"
    script.write_text(f"#!/bin/sh\necho '{stderr}' >&2\nexit {code}\n")
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    return script


@pytest.mark.skipif(sys.platform == "win32", reason="the fake interpreter is a shell script")
def test_missing_qt_library_is_named_with_the_packages_to_install(dev, tmp_path):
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
def test_a_display_qt_cannot_open_names_the_x11_packages(dev, tmp_path, monkeypatch):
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
def test_working_qt_passes_the_check(dev, tmp_path):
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
