"""Suite-wide settings: Qt runs offscreen, no test leaves a thread running, and a window's
settings go to a file of the test's own."""

from __future__ import annotations

import gc
import os
import threading

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


@pytest.fixture(autouse=True)
def _collect_garbage_on_the_main_thread():
    """Collect each test's garbage here, on the GUI thread, at teardown.

    Windows left in reference cycles would otherwise be freed by whichever thread next triggers
    the collector, e.g. a link's connect worker: Shiboken then deletes QObjects off the GUI
    thread, which can deadlock between the GIL and a Qt mutex held by the GUI thread.
    """
    yield
    gc.collect()


@pytest.fixture(autouse=True)
def _no_leaked_threads():
    """Fail a test that leaves one of our threads alive (they must be stopped and joined)."""
    before = set(threading.enumerate())
    yield
    leaked = [
        t for t in threading.enumerate()
        if t not in before and t.is_alive() and t.name.startswith("eyes-of")
    ]
    for thread in leaked:
        thread.join(timeout=2.0)
    still = [t.name for t in leaked if t.is_alive()]
    assert not still, f"threads left running: {still}"


@pytest.fixture
def settings(tmp_path):
    """A settings file of the test's own, so no test reads or writes the user's settings."""
    from PySide6.QtCore import QSettings

    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


@pytest.fixture(scope="module")
def c_core():
    """The C firmware core's host library, which the install compiled (the firmware tests mark
    themselves with it); without it they fail with the reason, never skip."""
    from eyes_of_gui.sim.device import library

    try:
        library.load()
    except library.FirmwareUnavailableError as exc:
        pytest.fail(str(exc))
