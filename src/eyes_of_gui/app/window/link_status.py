"""How the link is doing, in words: the connection panel's line, the status bar, the indicator
at the bottom right and the window title (GUI thread).

``LinkStatus`` follows the bridge's signals; the window tells it what it opens (``opening``,
``replaying``), since the title names it. Four times a second ``stallTimer`` flags a link that
is open but silent (the window checks there, too, whether a device came back).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, QTimer
from PySide6.QtWidgets import QLabel

from eyes_of_gui.app.session.bridge import ConnectionInfo, LinkBridge, LinkState
from eyes_of_gui.app.status_sink import StatusSink
from eyes_of_gui.app.theme import state_style
from eyes_of_gui.app.views.connection_panel import ConnectionPanel, describe_device
from eyes_of_gui.app.window.about import APP_TITLE

STALL_WARNING_S = 1.0
"""No byte for this long on an open link is shown as a warning (the device may be stopped)."""
STALL_CHECK_MS = 250
REPLAY_TARGET = "replay: "
STALLED = "connected, no data"
NO_DEVICE = "no device answers"
"""The port is open but nothing answered the handshake: the device controls are off."""


class LinkStatus(QObject):
    """Shows the bridge's state; owns ``indicator``, which the window puts in its status bar."""

    def __init__(self, bridge: LinkBridge, panel: ConnectionPanel, status: StatusSink,
                 set_title: Callable[[str], None], *, parent: QObject | None = None,
                 clock_s: Callable[[], float] = time.monotonic) -> None:
        super().__init__(parent)
        self.bridge, self.panel, self.status = bridge, panel, status
        self._set_title = set_title
        self._clock_s = clock_s
        self._target = ""
        self._firmware: str | None = None
        self.stall_timer = QTimer(self, objectName="stallTimer", interval=STALL_CHECK_MS)
        self.stall_timer.timeout.connect(self.check_stall)
        self.indicator = QLabel("● disconnected", objectName="connectionIndicator",
                                toolTip="State of the link to the device")
        bridge.connected.connect(self._on_connected)
        bridge.connect_failed.connect(self._on_connect_failed)
        bridge.lost.connect(self._on_lost)
        bridge.reconnect_failed.connect(self._on_reconnect_failed)
        bridge.disconnected.connect(self.disconnected)

    def _show(self, line: str, level: str, indicator: str, indicator_level: str = "", *,
              connected: bool | None = None, message: str = "", timeout_ms: int = 15000) -> None:
        """One state everywhere: the panel's line, the indicator, the status bar, the title."""
        self.panel.set_state(line, level, connected=connected)
        self.show_indicator(indicator, indicator_level or level)
        if message:
            self.status.show(message, timeout_ms)
        self.update_title()

    def show_indicator(self, text: str, level: str) -> None:
        self.indicator.setText(f"● {text}")
        self.indicator.setStyleSheet(state_style(level))

    def update_title(self) -> None:
        state = self.bridge.state
        suffix = ""
        replay = self._target.startswith(REPLAY_TARGET)  # a recording is no link to lose
        if state is LinkState.LOST and not replay:
            suffix = " — connection lost"
        elif state is LinkState.DISCONNECTED and self._target and not replay:
            suffix = " — disconnected"
        target = f" — {self._target}" if self._target else ""
        self._set_title(f"{APP_TITLE}{target}{suffix}")

    # ------------------------------------------------------------------ what the window opens

    def firmware_text(self) -> str:
        """The firmware of the device last connected, for Help > About, or why there is none."""
        if self._firmware and self.bridge.is_connected:
            return self._firmware
        return "not reported" if self.bridge.is_connected else "not connected"

    def protocol_text(self) -> str | None:
        """The protocol version the connected device speaks, for Help > About (None: none
        connected, or it did not answer the handshake)."""
        device = self.bridge.device_info if self.bridge.is_connected else None
        return None if device is None else f"{device.protocol_major}.{device.protocol_minor}"

    def opening(self, url: str, *, fallback: bool = False) -> None:
        """The window is connecting to ``url`` (the emulator because no hardware was found:
        ``fallback``)."""
        if url.startswith("emulator://"):
            self._target = "emulator (no hardware found)" if fallback else "emulator"
        else:
            self._target = url
        self._show(f"connecting to {url} …", "info", "connecting", "pending")
        self.panel.set_busy(True)
        self.panel.device_label.setText("")

    def replaying(self, path: Path) -> None:
        self._target = f"{REPLAY_TARGET}{path.name}"
        self._show(f"replay: {path.name}", "info", "replay", "replay", connected=True)
        self.panel.set_replay(path.name, str(path))
        self.panel.device_label.setText("")

    def replay_left(self) -> None:
        self._target = ""
        self.panel.set_replay(None)
        self.panel.device_label.setText("")
        self.update_title()

    # ------------------------------------------------------------------ what the link does

    def _on_connected(self, info: ConnectionInfo) -> None:
        device = info.device_info
        self._firmware = device.firmware_version if device is not None else None
        self.panel.show_device(device)
        if info.different_device is not None:
            # Another device answered where the lost one was: said once, nothing is resumed.
            line = f"reconnected to a different device: {info.different_device}"
            self._show(line, "warn", "reconnected to a different device", connected=True,
                       message=f"{line}; its previous state was not restored")
            return
        if device is None:
            self._show(f"{NO_DEVICE} on {info.url}", "warn", NO_DEVICE, connected=True,
                       message=f"{info.url} is open, but no device answered the handshake: "
                               "check that the board is powered and that this is its port; "
                               "the device controls stay off")
            return
        again = info.reconnected
        self._show(f"{'reconnected to' if again else 'connected to'} {info.url}", "ok",
                   "reconnected" if again else "connected", connected=True,
                   message=f"{'Reconnected' if again else 'Connected'} to {info.url}: "
                           f"{describe_device(info.device_info)}", timeout_ms=8000)

    def _on_connect_failed(self, message: str) -> None:
        self._show(message, "error", "not connected", connected=False, message=message)

    def _on_lost(self, reason: str) -> None:
        again = " — reconnecting…" if self.bridge.auto_reconnect else ""
        self._show(f"LOST: {reason}{again}", "error", "connection lost",
                   message=f"Connection lost: {reason}{again}")

    def _on_reconnect_failed(self, attempt: int, message: str) -> None:
        self.panel.set_state(f"LOST — reconnecting (attempt {attempt}): {message}", "error")
        self.show_indicator(f"reconnecting ({attempt})", "error")

    @property
    def device_answers(self) -> bool:
        """Whether the device connected to answered the handshake."""
        return self.bridge.is_connected and self.bridge.device_info is not None

    def disconnected(self) -> None:
        self._show("disconnected", "info", "disconnected", "off", connected=False)
        self.panel.device_label.setText("")

    def check_stall(self) -> None:
        """A link that is open but silent is flagged, a stream that resumes is cleared."""
        stats = self.bridge.stats() if self.bridge.state is LinkState.CONNECTED else None
        if stats is None or stats.last_rx_monotonic_s is None:
            return
        if self.bridge.device_info is None:
            if stats.decoder.frames and self.indicator.text() == f"● {NO_DEVICE}":
                # Something streams there, but without a handshake it is no device to drive.
                self.show_indicator("streams, no handshake", "warn")
                self.panel.set_state(f"a device streams on {self.bridge.url} but did not "
                                     "answer the handshake: shown, not driven", "warn")
            return
        silent_s = self._clock_s() - stats.last_rx_monotonic_s
        if silent_s > STALL_WARNING_S:
            self.show_indicator(f"{STALLED} for {silent_s:.0f} s", "warn")
        elif self.indicator.text().startswith(f"● {STALLED}"):
            self.show_indicator("connected", "ok")
