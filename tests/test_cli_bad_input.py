"""``eyes-of-gui`` on bad input: refused before anything is touched, in one line, with exit 2.

The files a mistyped ``--settings`` or ``--screenshot`` names are left as they were; a run
with no display says so instead of running unseen; Ctrl-C ends the app quietly (130).
"""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys
import time

import pytest
from PySide6.QtCore import QSettings

from eyes_of_gui.app.cli import parse_args
from eyes_of_gui.app.record_replay.recording_control import FOLDER_KEY
from eyes_of_gui.app.settings_file import APP_GROUPS, MARKER_KEY, settings_file_problem
from eyes_of_gui.app.window import settings as window_settings

WAIT_S = 30.0


def _usage_error(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exit_info:
        parse_args(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: eyes-of-gui")
    return err.splitlines()[-1]


@pytest.mark.parametrize(("argv", "message"), [
    (["--scene", "moon"], "invalid choice: 'moon'"),
    (["--timing", "warp"], "invalid choice: 'warp'"),
    (["--size", "100000x100000"], "window too large"),
    (["--size", "8193x600"], "window too large"),
])
def test_options_the_app_cannot_honour_are_usage_errors(argv, message, capsys):
    assert message in _usage_error(argv, capsys)


def test_the_largest_window_is_accepted():
    assert parse_args(["--size", "8192x8192"]).size == (8192, 8192)


@pytest.mark.parametrize("content", [
    b"EOFREC\x00\x01" + bytes(range(256)) * 8,        # a binary file (a recording)
    b"#!/bin/sh\necho hello\n",                       # text, but no INI
    b"[Paths]\nPrefix=/opt/qt\n",                     # someone else's INI file
    b"[view]\ntheme=dark\n[mine]\nkeep=me\n",         # ours, with a group we never write
])
def test_a_file_that_is_not_our_settings_is_refused_and_left_alone(tmp_path, content, capsys):
    path = tmp_path / "file"
    path.write_bytes(content)
    line = _usage_error(["--settings", str(path)], capsys)
    assert "not a settings file of this app" in line and str(path) in line
    assert path.read_bytes() == content


def test_a_folder_is_refused_as_settings(tmp_path, capsys):
    assert "is a folder" in _usage_error(["--settings", str(tmp_path)], capsys)


def test_settings_the_app_wrote_are_accepted(tmp_path, qapp):
    written = tmp_path / "written.ini"
    settings = QSettings(str(written), QSettings.Format.IniFormat)
    settings.setValue(MARKER_KEY, 1)
    settings.setValue("view/theme", "dark")
    settings.setValue("mine/anything", "kept by a later version")
    settings.sync()
    older = tmp_path / "older.ini"
    older.write_text("[connection]\nurl=/dev/ttyACM0\n\n[view]\ntheme=dark\n")
    empty = tmp_path / "empty.ini"
    empty.touch()
    for path in (written, older, empty, tmp_path / "new.ini"):
        assert settings_file_problem(path) is None, path
        assert parse_args(["--settings", str(path)]).settings == path


def test_a_settings_file_in_a_missing_folder_is_refused(tmp_path, capsys):
    line = _usage_error(["--settings", str(tmp_path / "no" / "s.ini")], capsys)
    assert "does not exist" in line


def test_a_screenshot_never_replaces_anything_but_a_png(tmp_path, capsys):
    recording = tmp_path / "session.eofrec"
    recording.write_bytes(b"EOFREC recorded data")
    line = _usage_error(["--screenshot", str(recording)], capsys)
    assert "not a PNG image" in line
    assert recording.read_bytes() == b"EOFREC recorded data"
    assert "is a folder" in _usage_error(["--screenshot", str(tmp_path)], capsys)
    earlier = tmp_path / "earlier.png"
    earlier.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(16))
    assert parse_args(["--screenshot", str(earlier)]).screenshot == earlier


@pytest.mark.skipif(sys.platform == "win32" or os.geteuid() == 0,
                    reason="needs a folder this user cannot write (root writes anywhere)")
def test_an_unwritable_screenshot_folder_is_found_before_the_run(tmp_path, capsys):
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        line = _usage_error(["--screenshot", str(folder / "shot.png")], capsys)
    finally:
        folder.chmod(0o700)
    assert "permission denied" in line


def _headless_env() -> dict[str, str]:
    env = dict(os.environ)
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        env.pop(name, None)
    return env


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="X11/Wayland variables")
def test_no_display_is_said_instead_of_running_unseen(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "eyes_of_gui", "--settings", str(tmp_path / "s.ini"),
         "--emulator"],
        env=_headless_env(), capture_output=True, text=True, timeout=WAIT_S, check=False,
    )
    assert result.returncode == 1
    assert "no display found" in result.stderr
    assert "--quit-after" in result.stderr and "xvfb-run" in result.stderr
    assert "Traceback" not in result.stderr


def _run_on_a_terminal(argv: list[str], env: dict[str, str], press_when: bytes
                       ) -> tuple[int, bytes]:
    """Run ``argv`` on a pseudo-terminal, press Ctrl-C as soon as ``press_when`` has been
    printed, and return the exit status and everything printed."""
    pid, fd = pty.fork()
    if pid == 0:  # pragma: no cover - the child process
        os.execvpe(argv[0], argv, env)
    shown = b""
    pressed = False
    deadline = time.monotonic() + WAIT_S
    try:
        while time.monotonic() < deadline:
            if not pressed and press_when in shown:
                os.write(fd, b"\x03")
                pressed = True
            ready, _, _ = select.select([fd], [], [], 0.1)
            if ready:
                try:
                    data = os.read(fd, 4096)
                except OSError:
                    break
                if not data:
                    break
                shown += data
        else:
            os.kill(pid, 9)
    finally:
        _, status = os.waitpid(pid, 0)
        os.close(fd)
    return os.waitstatus_to_exitcode(status), shown


@pytest.mark.skipif(sys.platform == "win32", reason="needs a pseudo-terminal")
@pytest.mark.parametrize("press_when", [b"PySide6.QtWidgets", b"no platform found"],
                         ids=["while-qt-is-imported", "window-up"])
def test_ctrl_c_ends_the_app_quietly(tmp_path, press_when):
    """``-X importtime`` prints each import as it ends: Ctrl-C lands while Qt is imported, or
    once the window is up and the emulator chosen."""
    env = {**_headless_env(), "QT_QPA_PLATFORM": "offscreen"}
    code, shown = _run_on_a_terminal(
        [sys.executable, "-X", "importtime", "-m", "eyes_of_gui", "--settings",
         str(tmp_path / "s.ini"), "--log-level", "info"], env, press_when)
    assert code == 130, shown
    assert b"Traceback" not in shown and b"KeyboardInterrupt" not in shown
    assert b"eyes-of-gui: interrupted" in shown


def test_every_group_the_app_writes_is_recognised_as_ours():
    """``settings_file`` lists the groups on its own (it runs before Qt); it must know every
    group a key of the app is saved under, or a file the app wrote would be refused."""
    keys = [s.key for s in window_settings.SETTINGS]
    keys += [window_settings.GEOMETRY_KEY, window_settings.STATE_KEY, FOLDER_KEY, MARKER_KEY]
    assert {key.split("/", 1)[0] for key in keys} <= APP_GROUPS
