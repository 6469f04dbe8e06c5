"""Connection panel: port list, baud rate, emulator options, connect/disconnect (GUI thread).

The port combo lists the emulator, the emulators running on a pty or TCP port, the serial
ports (likely platforms marked) and the recent ports, or takes any URL typed in; a device that
appears elsewhere while the one lost is looked for is offered (``offer``). The panel only asks
(``connect_requested``), the bridge opens. In replay mode (``set_replay``) it shows
``replay: <file>`` and its button closes the recording.
"""

from __future__ import annotations

import logging
from urllib.parse import parse_qs, urlsplit

from PySide6.QtCore import Signal
from PySide6.QtGui import QIntValidator
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSizePolicy,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.model.endpoints import running_emulators
from eyes_of_gui.app.startup import DEMO_SCENE
from eyes_of_gui.app.theme import state_style
from eyes_of_gui.app.views.elided_label import ElidedLabel
from eyes_of_gui.protocol.handshake import missing_features
from eyes_of_gui.protocol.messages import HelloReply
from eyes_of_gui.protocol.ports import PortInfo, list_ports
from eyes_of_gui.protocol.transports import DEFAULT_BAUDRATE
from eyes_of_gui.sim.config import DEFAULT_TIMING, SCENES, TIMINGS, emulator_url

logger = logging.getLogger(__name__)

EMULATOR_ITEM = "emulator"
BAUD_RATES = (115_200, 230_400, 460_800, 921_600, 1_000_000, 2_000_000)
SCENE_TIP = "What the emulated cameras look at"
TIMING_TIP = "paper: the real sensor's 4.7 frames/s; fast: as fast as possible"
BAUD_TIP = "Baud rate (the ST-Link virtual COM port and USB CDC ignore it)"

def describe_device(info: HelloReply | None) -> str:
    """Firmware and sensor geometry from the handshake, or why there is none."""
    if info is None:
        return "device did not answer the handshake (streams are still shown)"
    text = (
        f"{info.device_name} · firmware {info.firmware_version} · protocol "
        f"{info.protocol_major}.{info.protocol_minor} · {info.sensor_count}× "
        f"{info.sensor_width}×{info.sensor_height} px, {info.sensor_bits}-bit"
    )
    missing = missing_features(info)
    if not missing:
        return text
    listed = missing[0] if len(missing) == 1 else f"{', '.join(missing[:-1])} or {missing[-1]}"
    return f"{text} · this device can't {listed}"


class ConnectionPanel(QWidget):
    """One row: port, refresh, baud, scene, timing, auto-reconnect, connect, state."""

    connect_requested = Signal(str, int)
    offer_taken = Signal(str, int)
    """The offered port was chosen: connect there instead (url, baud rate)."""
    disconnect_requested = Signal()
    close_recording_requested = Signal()
    auto_reconnect_changed = Signal(bool)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("connectionPanel")
        self._connected = False
        self._replay_name: str | None = None
        self._recent: list[str] = []
        self._offered: str | None = None
        self.offer_button = QToolButton(objectName="offerPortButton", visible=False)
        self.offer_button.clicked.connect(self._take_offer)

        self.port_combo = QComboBox(
            objectName="portCombo", editable=True, insertPolicy=QComboBox.InsertPolicy.NoInsert,
            minimumContentsLength=20,
            sizeAdjustPolicy=QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon,
            toolTip="Serial port (★: likely the platform, ST-Link VID 0483), the built-in "
                    "emulator, or any URL: /dev/ttyACM0, COM3, socket://host:port, "
                    "emulator://?scene=walker")
        self.refresh_button = QPushButton("Refresh", objectName="refreshPortsButton",
                                          toolTip="List the serial ports again")
        self.baud_combo = QComboBox(
            objectName="baudCombo", editable=True, toolTip=BAUD_TIP)
        self.baud_combo.setValidator(QIntValidator(300, 20_000_000, self))
        self.baud_combo.addItems([str(rate) for rate in BAUD_RATES])
        self.baud_combo.setCurrentText(str(DEFAULT_BAUDRATE))
        self.scene_combo = QComboBox(objectName="sceneCombo", toolTip=SCENE_TIP)
        self.scene_combo.addItems(SCENES)
        self.scene_combo.setCurrentText(DEMO_SCENE)
        self.timing_combo = QComboBox(
            objectName="timingCombo", toolTip=TIMING_TIP)
        self.timing_combo.addItems(TIMINGS)
        self.timing_combo.setCurrentText(DEFAULT_TIMING)
        self.auto_reconnect_check = QCheckBox(
            "Auto-reconnect", objectName="autoReconnectCheck", checked=True,
            toolTip="After an unplug, find the same device and reconnect")
        self.connect_button = QPushButton("Connect", objectName="connectButton",
                                          toolTip="Connect to the chosen port (Ctrl+L)")
        ignored = QSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        # One line each, ending in "…" (the whole text in the tooltip) when the window is narrow.
        self.replay_label = ElidedLabel("", objectName="replayFileLabel", sizePolicy=ignored,
                                        visible=False)
        self.state_label = ElidedLabel("disconnected", objectName="connectionStateLabel",
                                       sizePolicy=ignored)
        self.device_label = ElidedLabel("", objectName="deviceInfoLabel", sizePolicy=ignored,
                                        toolTip="What the device said in the handshake")

        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 2, 4, 2)
        outer.setSpacing(2)
        row = QHBoxLayout()
        outer.addLayout(row)
        self.port_label = QLabel("Port")
        row.addWidget(self.port_label)
        row.addWidget(self.port_combo, stretch=2)
        row.addWidget(self.replay_label, stretch=2)
        row.addWidget(self.refresh_button)
        row.addWidget(QLabel("Baud"))
        row.addWidget(self.baud_combo)
        self.scene_label = QLabel("Scene")
        row.addWidget(self.scene_label)
        row.addWidget(self.scene_combo)
        self.timing_label = QLabel("Timing")
        row.addWidget(self.timing_label)
        row.addWidget(self.timing_combo)
        row.addWidget(self.auto_reconnect_check)
        row.addWidget(self.connect_button)
        info_row = QHBoxLayout()
        outer.addLayout(info_row)
        info_row.addWidget(self.state_label, stretch=1)
        info_row.addWidget(self.offer_button)
        info_row.addWidget(self.device_label, stretch=1)

        self.refresh_button.clicked.connect(self.refresh_ports)
        self.connect_button.clicked.connect(self._on_connect_clicked)
        self.port_combo.currentIndexChanged.connect(self._update_emulator_options)
        self.port_combo.editTextChanged.connect(self._update_emulator_options)
        self.auto_reconnect_check.toggled.connect(self.auto_reconnect_changed)
        self.refresh_ports()

    # -- ports ---------------------------------------------------------------------------------

    def refresh_ports(self) -> list[PortInfo]:
        """Fill the combo again, keeping the current choice when it is still there: the
        built-in emulator, the emulators running on a pty or TCP port, the serial ports, then
        the ports used recently that are none of those."""
        current = self.target()
        try:
            ports = list_ports()
        except OSError as exc:
            logger.warning("cannot list serial ports: %s", exc)
            ports = []
        self.port_combo.blockSignals(True)
        self.port_combo.clear()
        self.port_combo.addItem("Emulator (built-in)", EMULATOR_ITEM)
        for endpoint in running_emulators():
            self.port_combo.addItem(endpoint.label, endpoint.url)
        for port in ports:
            star = "★ " if port.likely_platform else ""
            self.port_combo.addItem(f"{star}{port.label()}", port.device)
        for url in self._recent:
            if self.port_combo.findData(url) < 0 and not url.startswith("emulator://"):
                self.port_combo.addItem(f"Recent: {url}", url)
        self.port_combo.blockSignals(False)
        self.set_target(current)
        return ports

    def set_recent(self, urls: list[str]) -> None:
        """The ports connected to lately, newest first (offered at the end of the list)."""
        self._recent = list(urls)
        self.refresh_ports()

    def listed(self) -> list[str]:
        """The URLs the list offers now (the built-in emulator and the recent ones aside)."""
        self.refresh_ports()
        return [str(self.port_combo.itemData(i)) for i in range(self.port_combo.count())
                if self.port_combo.itemData(i) != EMULATOR_ITEM
                and not self.port_combo.itemText(i).startswith("Recent: ")]

    def offer(self, url: str | None) -> None:
        """Offer ``url`` (a device that appeared while the one lost is being looked for) on
        a button beside the state line; None takes the offer away."""
        self._offered = url
        self.offer_button.setVisible(url is not None)
        if url is not None:
            self.offer_button.setText(f"Connect to {url}")
            self.offer_button.setToolTip(
                f"A device appeared on {url} while the one lost is looked for on its old "
                "path: connect to it instead")

    @property
    def offered(self) -> str | None:
        return self._offered

    def _take_offer(self) -> None:
        url, self._offered = self._offered, None
        self.offer_button.setVisible(False)
        if url is not None:
            self.set_target(url)
            self.offer_taken.emit(url, self.baudrate())

    def target(self) -> str:
        """The chosen item's data ("emulator" or a device path), or the URL typed in."""
        index = self.port_combo.currentIndex()
        text = self.port_combo.currentText()
        if index >= 0 and text == self.port_combo.itemText(index):
            return str(self.port_combo.itemData(index))
        return text.strip()

    def set_target(self, target: str) -> None:
        """Select ``target`` (item data or URL); unknown URLs are typed into the combo."""
        if target.startswith("emulator://"):
            self._select_emulator_url(target)
            return
        index = self.port_combo.findData(target)
        if index >= 0:
            self.port_combo.setCurrentIndex(index)
        elif target:
            self.port_combo.setEditText(target)
        else:
            self.port_combo.setCurrentIndex(0)
        self._update_emulator_options()

    def _select_emulator_url(self, url: str) -> None:
        query = parse_qs(urlsplit(url).query)
        scene = query.get("scene", [None])[0]
        timing = query.get("timing", [None])[0]
        extra = set(query) - {"scene", "timing", "seed"}
        if extra:
            # Fault or profile options only a typed URL can carry: keep it as typed.
            self.port_combo.setEditText(url)
        else:
            self.port_combo.setCurrentIndex(0)
        if scene:
            self.set_scene(scene)
        if timing:
            self.set_timing(timing)
        self._update_emulator_options()

    def set_scene(self, scene: str) -> None:
        if self.scene_combo.findText(scene) < 0:
            self.scene_combo.addItem(scene)
        self.scene_combo.setCurrentText(scene)

    def set_timing(self, timing: str) -> None:
        if self.timing_combo.findText(timing) < 0:
            self.timing_combo.addItem(timing)
        self.timing_combo.setCurrentText(timing)

    def url(self) -> str:
        """The URL to open for the current choice."""
        target = self.target()
        if target == EMULATOR_ITEM:
            return emulator_url(self.scene_combo.currentText(), self.timing_combo.currentText())
        return target

    def baudrate(self) -> int:
        try:
            return int(self.baud_combo.currentText())
        except ValueError:
            return DEFAULT_BAUDRATE

    def set_baudrate(self, baudrate: int) -> None:
        self.baud_combo.setCurrentText(str(baudrate))

    def _update_emulator_options(self, *_: object) -> None:
        """Scene and Timing choose the emulator as it starts, the baud rate the port as it
        opens: each is off (its tooltip says why) where it can't take effect."""
        emulator = self.target() == EMULATOR_ITEM
        why = ""
        if self._connected and emulator:
            why = " (chosen when the emulator starts: Disconnect to change it)"
        elif not emulator:
            why = " (the built-in emulator's only)"
        for widget in (self.scene_label, self.timing_label):
            widget.setEnabled(emulator and not self._connected)
        for combo, tip in ((self.scene_combo, SCENE_TIP), (self.timing_combo, TIMING_TIP)):
            combo.setEnabled(emulator and not self._connected)
            combo.setToolTip(tip + why)
        baud_matters = not self.url().startswith(("emulator://", "socket://"))
        self.baud_combo.setEnabled(baud_matters and not self._connected)
        self.baud_combo.setToolTip(BAUD_TIP + (" (set when the port opens: Disconnect to "
                                               "change it)" if self._connected else ""))

    # -- state ---------------------------------------------------------------------------------

    def _on_connect_clicked(self) -> None:
        if self._replay_name is not None:
            self.close_recording_requested.emit()
        elif self._connected:
            self.disconnect_requested.emit()
        else:
            self.connect_requested.emit(self.url(), self.baudrate())

    def toggle(self) -> None:
        self._on_connect_clicked()

    def set_state(self, text: str, level: str = "info", connected: bool | None = None) -> None:
        """Show the connection state; ``level`` is "info", "ok", "warn" or "error"."""
        self.state_label.setText(text)
        self.state_label.setToolTip(text)
        self.state_label.setStyleSheet(state_style(level))
        if connected is not None:
            self._connected = connected
            self._update_button()
            for widget in (self.port_combo, self.refresh_button):
                widget.setEnabled(not connected)
            self._update_emulator_options()

    def set_replay(self, name: str | None, path: str = "") -> None:
        """Show that the recording ``name`` is open (or, with None, the live port box again).

        The port box keeps the live choice meanwhile, so leaving replay offers it again.
        """
        self._replay_name = name
        replaying = name is not None
        self.replay_label.setText(f"replay: {name}" if replaying else "")
        self.replay_label.setToolTip(path or (name or ""))
        self.replay_label.setVisible(replaying)
        self.port_combo.setVisible(not replaying)
        self.port_label.setVisible(not replaying)
        for widget in (self.refresh_button, self.baud_combo, self.auto_reconnect_check,
                       self.scene_combo, self.timing_combo, self.scene_label, self.timing_label):
            widget.setEnabled(not replaying)
        if not replaying:
            self.refresh_button.setEnabled(not self._connected)
            self._update_emulator_options()
        self._update_button()

    def _update_button(self) -> None:
        if self._replay_name is not None:
            self.connect_button.setText("Close recording")
            self.connect_button.setToolTip(
                "Close the recording and go back to live mode, disconnected (Ctrl+L, as "
                "File > Close recording)"
            )
            return
        self.connect_button.setText("Disconnect" if self._connected else "Connect")
        self.connect_button.setToolTip(
            "Disconnect from the device (Ctrl+L)" if self._connected
            else "Connect to the chosen port (Ctrl+L)"
        )

    def set_busy(self, busy: bool) -> None:
        """While connecting, the button cancels instead."""
        if busy:
            self._connected = True
            self.connect_button.setText("Cancel")
            self.port_combo.setEnabled(False)
            self._update_emulator_options()

    def show_device(self, info: HelloReply | None) -> None:
        self.device_label.setText(describe_device(info))
