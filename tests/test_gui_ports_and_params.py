"""Ports and parameters (issue 24, items 13-14), in a shown window: recent ports, the
emulators running on a pty or TCP port in the port list, a device replugged on another path
offered instead of the old path retried forever; each parameter's description in the table,
and the device's values compared with a profile file. Run under Xvfb too (``pytest-xvfb``)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import pytest
from PySide6.QtCore import Qt

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.session.bridge import LinkState
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.theme import STATE_COLOURS
from eyes_of_gui.app.window import settings as window_settings
from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions
from eyes_of_gui.protocol.messages import ParamId
from gui_window import open_window

WAIT_MS = 10_000


def _serve(*options: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "eyes_of_gui.sim", *options,
                             "--timing", "fast", "--fps", "30"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)


def _stop(server: subprocess.Popen) -> None:
    server.terminate()
    server.wait(timeout=10)
    if server.stdout is not None and not server.stdout.closed:
        server.stdout.close()


def _items(window) -> dict[str, str]:
    combo = window.connection.port_combo
    return {str(combo.itemData(i)): combo.itemText(i) for i in range(combo.count())}


def test_running_emulators_on_a_pty_and_on_tcp_are_in_the_port_list(qtbot, settings):
    """Item 13."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    pty_server, tcp_server = _serve("--pty"), _serve("--tcp", f"127.0.0.1:{port}")
    try:
        assert pty_server.stdout is not None
        path = pty_server.stdout.readline().strip()
        window = open_window(qtbot, settings)
        qtbot.waitUntil(lambda: window.connection.refresh_ports() is not None
                        and path in _items(window)
                        and f"socket://127.0.0.1:{port}" in _items(window), timeout=WAIT_MS)
        assert _items(window)[path].startswith(f"Emulator on {path} (pid {pty_server.pid})")
        assert "Emulator on TCP" in _items(window)[f"socket://127.0.0.1:{port}"]
        window.connection.set_target(path)
        with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS) as connected:
            window.connection.connect_button.click()
        assert connected.args[0].device_info is not None
        assert window_settings.recent_ports(settings)[0] == path
        window.close()
    finally:
        _stop(pty_server)
        _stop(tcp_server)


def test_recent_ports_are_offered_in_the_list(qtbot, settings):
    """Item 13."""
    settings.setValue(window_settings.RECENT_KEY, ["socket://127.0.0.1:9", "/dev/ttyUSB7"])
    window = open_window(qtbot, settings)
    items = _items(window)
    assert items["socket://127.0.0.1:9"] == "Recent: socket://127.0.0.1:9"
    assert items["/dev/ttyUSB7"] == "Recent: /dev/ttyUSB7"
    assert window_settings.remember_connection(settings, "/dev/ttyUSB7", 921600)[:2] == [
        "/dev/ttyUSB7", "socket://127.0.0.1:9"]
    window.close()


def test_a_device_back_on_another_path_is_offered(qtbot, settings):
    """Item 13: the app retried the old path forever. The kernel gives a new terminal the
    lowest free number, so one held open while the first device starts is free for the
    second: it comes back on another path."""
    held_master, held_slave = os.openpty()
    first_server = _serve("--pty")
    second_server = None
    try:
        assert first_server.stdout is not None
        first = first_server.stdout.readline().strip()
        window = open_window(qtbot, settings)
        window.connection.set_target(first)
        with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
            window.connection.connect_button.click()
        os.close(held_slave)
        os.close(held_master)
        _stop(first_server)  # unplugged
        qtbot.waitUntil(lambda: window.bridge.state is LinkState.LOST, timeout=WAIT_MS)
        second_server = _serve("--pty")
        assert second_server.stdout is not None
        second = second_server.stdout.readline().strip()
        assert second and second != first
        panel = window.connection
        qtbot.waitUntil(lambda: panel.offered == second, timeout=WAIT_MS)
        assert panel.offer_button.isVisible()
        assert panel.offer_button.text() == f"Connect to {second}"
        with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS) as connected:
            qtbot.mouseClick(panel.offer_button, Qt.MouseButton.LeftButton)
        assert connected.args[0].url == second
        assert not panel.offer_button.isVisible()
        window.close()
    finally:
        for server in (first_server, second_server):
            if server is not None and server.poll() is None:
                _stop(server)


@pytest.fixture
def params_window(qtbot, settings, tmp_path):
    url = f"emulator://?seed=3&timing=fast&fps=60&mode=idle&flash={tmp_path / 'flash.json'}"
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        window.open_target(StartTarget(url, "test", True))
    qtbot.waitUntil(lambda: not window.params.busy and bool(window.params.rows),
                    timeout=WAIT_MS)
    window.params_dock.show()
    window.params_dock.raise_()
    yield window
    window.close()


def test_each_parameter_shows_its_name_and_description_in_the_table(qtbot, params_window):
    """Item 14: the description was in a tooltip only."""
    panel = params_window.params
    qtbot.waitUntil(panel.isVisible, timeout=WAIT_MS)
    for row in panel.rows.values():
        assert row.name_label.text() == row.entry.name
        assert row.description_label.text() == row.entry.description
        assert row.description_label.isVisibleTo(panel)


def test_the_devices_values_are_compared_with_a_profile_file(qtbot, params_window, tmp_path):
    """Item 14."""
    panel = params_window.params
    speed = panel.rows[ParamId.SPEED_LIMIT_DPS]
    path = tmp_path / "bench.eofparams.json"
    assert panel.save_profile(path)
    assert panel.compare_profile(path) == 0
    assert not speed.compare_label.styleSheet()
    speed.show_value(speed.device_value + 5, edit=True)
    qtbot.mouseClick(panel.write_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not panel.busy, timeout=WAIT_MS)
    assert panel.compare_profile(path) == 1
    assert speed.compare_label.isVisible()
    assert STATE_COLOURS["error"] in speed.compare_label.styleSheet()
    text = panel.status_label.text()
    assert text.startswith(f"1 parameter of {len(panel.rows)} differs from bench.eofparams.json:"
                           " SPEED_LIMIT_DPS"), text
    assert panel.compare_header.text() == "in bench.eofparams.json"
