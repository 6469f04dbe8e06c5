"""The main window: a rework of the paper's "Eyes OF Gimbal Platform" interface (GUI thread).

Composition and wiring only: the frame views (1) (2) and controls (3)-(7) in the centre, the
numeric readout (8) on the right, connection on top, live plots, PID and analysis below, all in
docks whose layout is remembered (``settings``); the menus are built from the table in
``actions``. The parts are made first, each from what it needs (the bridge, the settings, a
status sink), never from the window; then they are placed and wired. Commands from any panel
go through ``LinkBridge.send``; their outcome comes back as a signal and is shown on the button
that asked and in the status bar. The display timer (``DisplayController``) is the only path
from received data to widgets; ``LinkStatus`` says how the link is doing.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pyqtgraph as pg
from PySide6.QtCore import QSettings, Qt, QTimer, Slot
from PySide6.QtGui import QCloseEvent, QResizeEvent, QShowEvent
from PySide6.QtWidgets import QApplication, QDockWidget, QHBoxLayout, QMainWindow, QWidget

from eyes_of_gui.app.model.command_status import command_name, describe_result
from eyes_of_gui.app.record_replay.export_control import ExportControl
from eyes_of_gui.app.record_replay.recording_control import RecordingControl
from eyes_of_gui.app.record_replay.replay_control import ReplayControl, describe_recording
from eyes_of_gui.app.session.bridge import ConnectionInfo, LinkBridge, LinkState
from eyes_of_gui.app.session.command_queue import DEMO_COMMANDS, CommandQueue
from eyes_of_gui.app.session.command_sender import CommandSender
from eyes_of_gui.app.session.display import DEFAULT_DISPLAY_RATE_HZ, DisplayController
from eyes_of_gui.app.session.frame_check import FrameCheck
from eyes_of_gui.app.session.link_events import note_link_events
from eyes_of_gui.app.session.resume import ResumeTracker
from eyes_of_gui.app.startup import StartTarget
from eyes_of_gui.app.status_sink import StatusSink
from eyes_of_gui.app.theme import ThemeManager, style_plot
from eyes_of_gui.app.views.controls import ControlPanel
from eyes_of_gui.app.views.frame_tools import FrameTools
from eyes_of_gui.app.views.frame_view import FrameView
from eyes_of_gui.app.views.scrolling import scrolled
from eyes_of_gui.app.window import settings as window_settings
from eyes_of_gui.app.window.about import HelpMenu
from eyes_of_gui.app.window.actions import MOVE_KEYS, build_menu_bar
from eyes_of_gui.app.window.key_guard import guard_arrow_keys
from eyes_of_gui.app.window.link_status import LinkStatus
from eyes_of_gui.app.window.message_bar import MessageBar
from eyes_of_gui.app.window.panels import PANELS, SNAPSHOT, Panel, PanelContext
from eyes_of_gui.app.window.screenshot import ask_screenshot, save_screenshot
from eyes_of_gui.protocol.link import CommandResult
from eyes_of_gui.protocol.messages import (
    Command,
    DeviceMode,
    GetPid,
    Move,
    PidValues,
    SetReference,
    SetTracking,
    StatusFlags,
)
from eyes_of_gui.protocol.transports import url_scheme
from eyes_of_gui.recording.urlhandler.protocol_replay import SCHEME as REPLAY_SCHEME
from eyes_of_gui.recording.urlhandler.protocol_replay import parse_replay_url

if TYPE_CHECKING:
    from eyes_of_gui.app.plots.live_plots import LivePlots
    from eyes_of_gui.app.record_replay.analysis_panel import AnalysisPanel
    from eyes_of_gui.app.views.connection_panel import ConnectionPanel
    from eyes_of_gui.app.views.console import ConsolePanel
    from eyes_of_gui.app.views.histogram import PixelHistogram
    from eyes_of_gui.app.views.param_panel import ParamPanel
    from eyes_of_gui.app.views.pid_panel import PidPanel
    from eyes_of_gui.app.views.readout import ReadoutPanel

logger = logging.getLogger(__name__)


DOCK_SIZES_SETTLE_MS = 1000
"""How long after the first show a resize still lays the docks out by default."""
CONTROLS_WIDTH_PX = 230
"""The controls' column, its scroll bar included."""


@dataclass
class WindowOptions:
    """How the window starts: what to open, whether to run the demo, display rate, theme."""

    start: StartTarget | None = None
    baudrate: int | None = None
    demo: bool = True
    auto_reconnect: bool | None = None
    display_rate_hz: float = DEFAULT_DISPLAY_RATE_HZ
    theme: str | None = None
    record: Path | None = None
    """Record the start target's traffic into this file from its first byte."""
    replay: Path | None = None
    """Play this recording instead of connecting."""


class MainWindow(QMainWindow):
    """The app's window; ``bridge`` owns the link, ``display`` refreshes the widgets."""

    # The registry's panels (window/panels.py), made by ``_make_panels``, with their docks
    # (``<name>_dock``).
    connection: ConnectionPanel
    readout: ReadoutPanel
    plots: LivePlots
    pid: PidPanel
    params: ParamPanel
    analysis: AnalysisPanel
    console: ConsolePanel
    histogram: PixelHistogram
    connection_dock: QDockWidget
    readout_dock: QDockWidget
    plots_dock: QDockWidget
    pid_dock: QDockWidget
    params_dock: QDockWidget
    analysis_dock: QDockWidget
    console_dock: QDockWidget
    histogram_dock: QDockWidget

    def __init__(
        self,
        options: WindowOptions | None = None,
        settings: QSettings | None = None,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.setObjectName("mainWindow")
        self.options = options or WindowOptions()
        self.settings = settings if settings is not None else QSettings()
        self._closed = False
        self._demo = False
        self._resume = ResumeTracker()
        self._ports_at_loss: set[str] = set()
        """The ports listed when the link was lost (a new one is offered while reconnecting)."""

        # The parts, each made from what it needs.
        self.bridge = LinkBridge(parent=self)
        self.left_view = FrameView("left", "Left sensor (1)")
        self.right_view = FrameView("right", "Right sensor (2)")
        self.controls = ControlPanel()
        self.setStatusBar(MessageBar(self))
        self.status = StatusSink(self.statusBar(), self)
        self.panels = self._make_panels(PANELS)
        """Every panel of the registry by name (also the window's attributes of that name)."""
        self.display = DisplayController(
            store=self.bridge.store, left=self.left_view, right=self.right_view,
            readout=self.readout, plots=self.plots,
            link_stats=self.bridge.stats, drops_mark=lambda: self.bridge.drops_mark,
            rate_hz=self.options.display_rate_hz, parent=self,
        )
        self.queue = CommandQueue(self._send_queued)
        self.sender = CommandSender(self.bridge.send)
        self.link_status = LinkStatus(self.bridge, self.connection, self.status,
                                      self.setWindowTitle, parent=self)
        self.help = HelpMenu(self, self.link_status.firmware_text,
                             self.link_status.protocol_text)
        self.recording = RecordingControl(self.bridge, self.settings, self.status, self)
        self.replay = ReplayControl(self.bridge, self.settings, self.status, self)
        self.exporter = ExportControl(self.settings, self.status, lambda: self.replay.path, self)
        self.frame_tools = FrameTools(self.left_view, self.right_view,
                                      lambda: self.display.last_frame,
                                      lambda text: self.status.show(text, 6000), self)
        app = QApplication.instance()
        assert isinstance(app, QApplication)
        self.theme = ThemeManager(app)

        # Their places, the menus, the wiring; then what was remembered and what to open.
        self._build_layout()
        self._build_status_bar()
        self.menu_actions = build_menu_bar(self)
        self.key_guard = guard_arrow_keys(self, MOVE_KEYS.values())
        self._connect_signals()
        self._update_file_actions()
        overrides = {window_settings.THEME_KEY: self.options.theme,
                     window_settings.AUTO_RECONNECT_KEY: self.options.auto_reconnect}
        self._sizes_pending = not window_settings.restore(self, self.settings, overrides)
        self.link_status.stall_timer.timeout.connect(self._resume_if_back)
        self.link_status.stall_timer.start()
        self.display.start()
        self.link_status.update_title()
        self.recording.record_at_connect(self.options.record)
        if self.options.replay is not None:
            self.replay.open(self.options.replay)
        elif self.options.start is not None:
            self.open_target(self.options.start)

    # ------------------------------------------------------------------ construction

    def _build_layout(self) -> None:
        self.setDockNestingEnabled(True)
        central = QWidget()
        central.setObjectName("centralWidget")
        row = QHBoxLayout(central)
        row.setContentsMargins(4, 4, 4, 4)
        row.addWidget(self.left_view, stretch=1)
        row.addWidget(self.right_view, stretch=1)
        # The controls scroll on a short screen rather than hold the plots dock down.
        controls = scrolled(self.controls, keep_width=True)
        controls.setFixedWidth(CONTROLS_WIDTH_PX)
        self.controls.setFixedWidth(CONTROLS_WIDTH_PX - controls.verticalScrollBar().sizeHint()
                                    .width())
        row.addWidget(controls)
        self.setCentralWidget(central)
        self.addToolBar(Qt.ToolBarArea.TopToolBarArea, self.replay.bar)

        self._place_panels(PANELS)
        self.plots_dock.raise_()
        # The readout runs the full height on the right; the plots get the width beside it.
        self.setCorner(Qt.Corner.BottomRightCorner, Qt.DockWidgetArea.RightDockWidgetArea)
        self.setCorner(Qt.Corner.TopRightCorner, Qt.DockWidgetArea.TopDockWidgetArea)
        self._default_state = self.saveState(window_settings.SETTINGS_VERSION)

    def _make_panels(self, panels: tuple[Panel, ...]) -> dict[str, QWidget]:
        """Make every panel of the registry, in its order (a panel may use one made before);
        each is the window's attribute of its name."""
        context = PanelContext(self.bridge, self.settings, self.status, self.left_view,
                               self.right_view, self._device_tracks, {})
        for panel in panels:
            widget = panel.make(context)
            context.made[panel.name] = widget
            setattr(self, panel.name, widget)
        return context.made

    def _place_panels(self, panels: tuple[Panel, ...]) -> None:
        """A dock for each panel (``<name>Dock``, the window's ``<name>_dock``), tabbed as the
        registry says; ``docks`` are those the View menu lists."""
        docks: list[QDockWidget] = []
        self.replay_docks: list[QDockWidget] = []
        """The docks shown in replay mode only (the Analysis tab)."""
        for panel in panels:
            widget = self.panels[panel.name]
            # Panels taller than a small screen leaves them scroll (views/scrolling.py).
            content = scrolled(widget) if panel.scrolls else widget
            dock = self._dock(f"{panel.name}Dock", panel.title, content, panel.area)
            setattr(self, f"{panel.name}_dock", dock)
            if panel.tab_with is not None:
                self.tabifyDockWidget(getattr(self, f"{panel.tab_with}_dock"), dock)
            if panel.replay_only:
                dock.setVisible(False)
                self.replay_docks.append(dock)
            else:
                docks.append(dock)
        self.docks = tuple(docks)

    def _connect_panels(self, panels: tuple[Panel, ...]) -> None:
        """The panels that read the display's snapshot get it after every tick."""
        for panel in panels:
            if panel.reads == SNAPSHOT:
                self.display.snapshot_ready.connect(self.panels[panel.name].show_snapshot)

    def _dock(self, name: str, title: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(name)
        # Opaque contents: a label that changes repaints its box, not the dock under it too
        # (QDockWidget repaints its whole title bar, icons loaded anew, for any child region).
        widget.setAutoFillBackground(True)
        dock.setWidget(widget)  # movable, floatable and closable: Qt's default
        self.addDockWidget(area, dock)
        return dock

    def _build_status_bar(self) -> None:
        self.connection_indicator = self.link_status.indicator
        self.statusBar().setObjectName("statusBar")
        for indicator in (self.connection_indicator, self.recording.indicator):
            self.statusBar().addPermanentWidget(indicator)

    def _connect_signals(self) -> None:
        self.controls.command_requested.connect(self._send_control_command)
        self.pid.command_requested.connect(self.send_command)
        self.params.command_requested.connect(self.send_command)
        self.params.message.connect(lambda text: self.status.show(text, 8000))
        self.params.show_pid_requested.connect(self._show_pid_panel)
        bridge = self.bridge
        bridge.command_finished.connect(self._on_command_finished)
        bridge.connected.connect(self._on_connected)
        bridge.replay_started.connect(self._on_replay_started)
        bridge.connect_failed.connect(self._on_connect_failed)
        bridge.lost.connect(self._commands_off)
        bridge.disconnected.connect(self._commands_off)
        bridge.lost.connect(self.display.link_ended)
        bridge.disconnected.connect(self.display.link_ended)
        self.connection.connect_requested.connect(self.connect_to)
        self.connection.offer_taken.connect(self.connect_to)
        bridge.lost.connect(self._note_ports_at_loss)
        bridge.reconnect_failed.connect(self._offer_new_port)
        self.connection.disconnect_requested.connect(self.disconnect_link)
        self.connection.close_recording_requested.connect(self.replay.close_recording)
        self.connection.auto_reconnect_changed.connect(bridge.set_auto_reconnect)
        self.plots.paused_changed.connect(self._on_plots_paused)
        self.plots.message.connect(lambda text: self.status.show(text, 8000))
        self.console.saved.connect(lambda text: self.status.show(text, 8000))
        self.replay.entered.connect(self._on_replay_entered)
        self.replay.left.connect(self._on_replay_left)
        self.replay.rewound.connect(self.plots.clear)
        self.replay.rewound.connect(self.display.forget_flow)
        self.replay.retimed.connect(self.display.restart_clock)
        for changed in (self.recording.started, self.recording.stopped, self.recording.failed,
                        bridge.connected):
            changed.connect(self._update_file_actions)
        self.display.timer.timeout.connect(self.recording.tick)
        self.display.timer.timeout.connect(self.replay.tick)
        self._connect_panels(PANELS)
        self.display.snapshot_ready.connect(self.controls.show_snapshot)
        self.frame_check = FrameCheck()
        self.display.frame_shown.connect(self._check_frame)
        note_link_events(bridge)

    # ------------------------------------------------------------------ view settings

    def set_overlay(self, key: str, visible: bool) -> None:
        for view in (self.left_view, self.right_view):
            view.set_overlay_visible(key, visible)

    def set_false_colour(self, enabled: bool) -> None:
        for view in (self.left_view, self.right_view):
            view.set_false_colour(enabled)

    def set_arrow_gain(self, gain: float) -> None:
        for view in (self.left_view, self.right_view):
            view.set_arrow_gain(gain)
        self._check(f"arrowGain{gain:g}Action", True)

    def set_theme(self, name: str) -> None:
        colours = self.theme.apply(name)
        self._check(f"{name}ThemeAction", True)
        for view in (self.left_view, self.right_view):
            view.set_background(colours.frame_background)
        for plot in self.findChildren(pg.PlotWidget):  # every panel's, floating docks' too
            style_plot(plot, colours)

    def _check(self, action_name: str, on: bool) -> None:
        """Show a state in its menu entry (one that isn't in the menu is no error)."""
        action = self.menu_actions.get(action_name)
        if action is not None and action.isChecked() != on:
            action.setChecked(on)

    def _default_dock_sizes(self) -> None:
        self.resizeDocks([self.plots_dock], [340], Qt.Orientation.Vertical)
        self.resizeDocks([self.readout_dock], [360], Qt.Orientation.Horizontal)

    def reset_layout(self) -> None:
        self.restoreState(self._default_state, window_settings.SETTINGS_VERSION)
        for dock in self.docks:
            dock.setVisible(True)
        for dock in self.replay_docks:
            dock.setVisible(self.replay.active)
        self.plots_dock.raise_()
        self._default_dock_sizes()

    def _on_plots_paused(self, paused: bool) -> None:
        self._check("pausePlotsAction", paused)

    # ------------------------------------------------------------------ connection

    def open_target(self, target: StartTarget) -> None:
        """Connect to the start target; the emulator demo follows if asked for."""
        self.connection.set_target(target.url)
        self.statusBar().showMessage(target.reason, 8000)
        self._demo = target.emulator and self.options.demo
        baud = self.options.baudrate or self.connection.baudrate()
        self.connection.set_baudrate(baud)
        self.connect_to(target.url, baud, target)

    @Slot(str, int)
    def connect_to(self, url: str, baudrate: int, target: StartTarget | None = None) -> None:
        """Open ``url`` (in the bridge's worker); the window stays responsive meanwhile.

        A recording's ``replay://FILE`` is opened in replay mode, as File > Open recording.
        """
        if url_scheme(url) == REPLAY_SCHEME:
            path, speed, _paused = parse_replay_url(url)
            self.replay.bar.set_speed(speed)
            self.replay.open(Path(path))
            return
        self.replay.leave()
        self._clear_views()
        self.plots.clear()
        self.controls.reset()
        self._resume.forget()
        self.link_status.opening(url, fallback=target is not None and target.fallback)
        self.recording.before_connect(url)
        self.bridge.connect_to(url, baudrate)

    @Slot()
    def disconnect_link(self) -> None:
        self.connection.offer(None)
        self.queue.clear()
        self.bridge.disconnect_link()
        self._commands_off()
        self.link_status.disconnected()

    def _clear_views(self, *, live: bool = True) -> None:
        """A new source (a device, a reconnection, a recording: not ``live``): nothing of the
        previous one stays on screen or in the rates."""
        self.display.reset(live=live)
        self.left_view.clear()
        self.right_view.clear()
        self.readout.clear()

    @Slot(object)
    def _check_frame(self, _frame_id: object) -> None:
        """Say it once when a shown frame breaks S-5 (section 4: drawn, and reported)."""
        line = self.frame_check.check(self.display.last_frame)
        if line is not None:
            self.bridge.message_log.note(line)
            self.statusBar().showMessage(line, 10000)

    @Slot(object)
    def _on_connected(self, info: ConnectionInfo) -> None:
        device = info.device_info
        if device is not None:
            for view in (self.left_view, self.right_view):
                view.set_sensor_range(device.sensor_bits)
            self.frame_check.expect(device.sensor_width, device.sensor_height,
                                    device.sensor_bits)
        if info.reconnected:
            # The board may have restarted (its clock too) or be another one: nothing shown
            # from before the loss is its current state, and a stranger's plots start afresh.
            self._clear_views()
            if info.different_device is not None:
                self.plots.clear()
                self.controls.reset()
        # Nothing answered the handshake: there is no device to command (its streams, if any,
        # are still shown).
        self._set_commands_enabled(device is not None)
        capabilities = device.capabilities if device is not None else 0
        self.controls.set_capabilities(capabilities)
        self.pid.set_capabilities(capabilities)
        self.connection.offer(None)
        self.connection.set_recent(window_settings.remember_connection(
            self.settings, info.url, self.bridge.baudrate))
        if device is None:
            self._demo = False
            self.params.set_device(None)
            return
        same_device_back = info.reconnected and info.different_device is None
        self._resume.connected(same_device_back=same_device_back)
        if same_device_back:  # it may have restarted: what is in force is read again
            self.params.read_all(announce=False, keep_edits=True)
            return
        self.params.set_device(device)
        self.params.read_all(announce=False)  # the PID gains too
        if self._demo:
            self._demo = False
            self.queue.run(DEMO_COMMANDS)

    def _note_ports_at_loss(self, _reason: str) -> None:
        self._ports_at_loss = set(self.connection.listed())

    def _offer_new_port(self, _attempt: int, _message: str) -> None:
        """While the lost device is looked for on its path, a port that appeared since (a
        replug on another path, an emulator restarted) is offered."""
        new = [url for url in self.connection.listed() if url not in self._ports_at_loss]
        if new and self.connection.offered is None:
            self.connection.offer(new[0])
            self.status.show(f"A device appeared on {new[0]}: Connect to it from the "
                             "connection panel, or wait for the one lost", 15000)

    def _on_connect_failed(self, _message: str) -> None:
        self.queue.clear()
        self._commands_off()

    def _set_commands_enabled(self, enabled: bool) -> None:
        self.controls.set_connected(enabled)
        self.pid.set_connected(enabled)
        self.params.set_connected(enabled)

    def _show_pid_panel(self) -> None:
        self.pid_dock.show()
        self.pid_dock.raise_()

    def _device_tracks(self) -> bool:
        status = self.display.status
        return status is not None and bool(status.flags & StatusFlags.TRACKING_ON)

    def _commands_off(self, *_: object) -> None:
        """No device to command (not connected, lost, replaying)."""
        self._set_commands_enabled(False)

    @Slot()
    def _resume_if_back(self) -> None:
        """A device back after an unplug is asked to do again what it was doing."""
        status = self.display.status
        if self.bridge.state is not LinkState.CONNECTED or status is None:
            return
        resume = self._resume.observe(status)
        if resume:
            self.statusBar().showMessage(
                "Device came back: resuming " + ", ".join(command_name(c) for c in resume), 5000
            )
            self.queue.run(resume)

    # ------------------------------------------------------------------ replay mode

    def _on_replay_entered(self, path: Path) -> None:
        """A recording replaces the live connection: every view shows it, commands are off."""
        if self.recording.is_recording:
            self.recording.stop("a replay replaces the live connection")
        self.queue.clear()
        self._clear_views(live=False)
        header = self.replay.header
        bits = (header.handshake or {}).get("sensor_bits") if header is not None else None
        if isinstance(bits, int):
            for view in (self.left_view, self.right_view):
                view.set_sensor_range(bits)
        self.plots.clear()
        self._set_commands_enabled(False)
        self._move_keys(False)  # the arrow keys step the replay's frames now
        self.link_status.replaying(path)
        self.analysis.set_recording(path)
        for dock in self.replay_docks:
            dock.setVisible(True)
        self._update_file_actions()

    def _on_replay_started(self, info: ConnectionInfo) -> None:
        if info.player is not None:
            self.connection.device_label.setText(describe_recording(info.player))

    def _move_keys(self, on: bool) -> None:
        for direction in ("north", "south", "east", "west"):
            self.menu_actions[f"{direction}Action"].setEnabled(on)

    def _on_replay_left(self) -> None:
        self._move_keys(True)
        self.link_status.replay_left()
        self.analysis.set_recording(None)
        for dock in self.replay_docks:
            dock.setVisible(False)
        self._update_file_actions()

    def _update_file_actions(self, *_: object) -> None:
        """Record needs a live link; Stop recording a recording; Close recording a replay."""
        recording, replaying = self.recording.is_recording, self.replay.active
        self.menu_actions["recordAction"].setEnabled(not replaying and not recording)
        self.menu_actions["stopRecordingAction"].setEnabled(recording)
        self.menu_actions["closeRecordingAction"].setEnabled(replaying)

    # ------------------------------------------------------------------ commands

    @Slot(object)
    def send_command(self, command: Command) -> None:
        """Send ``command``; the outcome arrives as ``bridge.command_finished``."""
        if self.bridge.state is not LinkState.CONNECTED:
            self.statusBar().showMessage(f"{command_name(command)}: not connected", 4000)
        self.sender.submit(command)

    @Slot(object)
    def _send_control_command(self, command: Command) -> None:
        """A button's command; Tracking on while the device only streams starts flow with a
        reference first (the device tracks only from FLOW)."""
        status = self.display.status
        if (isinstance(command, SetTracking) and command.enabled and status is not None
                and status.mode == DeviceMode.STREAMING):
            self.queue.run([SetReference(), command])
            return
        self.send_command(command)

    def _send_queued(self, command: Command) -> None:
        button = self.controls.button_for(command)
        if button is not None:
            button.set_outcome("pending")
        self.send_command(command)

    @Slot(object)
    def _on_command_finished(self, result: CommandResult) -> None:
        if self._closed:
            return
        status = self.display.status
        mode = status.mode if status is not None else None
        batch = self.params.owns(result.command)  # the panel sums its commands up itself
        if not batch:
            self.controls.show_result(result, mode)
        if isinstance(result.command, Move) and self.pid.step_running:
            # The step test dates the step by the last attitude the device sent before the
            # MOVE's ACK, as the step experiment dates it by the command.
            self.pid.date_step(self.bridge.attitude_before_answer(result.seq))
        self.pid.show_result(result)
        self.params.show_result(result)
        if isinstance(result.reply, PidValues):
            self.pid.show_pid(result.reply)
        if isinstance(result.command, SetTracking) and result.outcome != "ack":
            self.controls.set_tracking_state(not result.command.enabled)
        if not batch and (not isinstance(result.command, GetPid) or result.outcome != "ack"):
            self.statusBar().showMessage(describe_result(result, mode), 6000)
        self.queue.finished(result)

    # ------------------------------------------------------------------ file and help

    def save_screenshot(self, path: str | Path) -> bool:
        """Write a PNG of the window; returns whether it was written."""
        return save_screenshot(self, path)

    def ask_screenshot(self) -> None:
        ask_screenshot(self.status)

    # ------------------------------------------------------------------ shutdown

    def showEvent(self, event: QShowEvent) -> None:  # noqa: N802 (Qt override)
        super().showEvent(event)
        if self._sizes_pending:
            # Dock sizes only take once the window has its real size: once shown, and again
            # as the window manager gives it (maximised on a small screen) in the first second.
            self._default_dock_sizes()
            QTimer.singleShot(DOCK_SIZES_SETTLE_MS, self._dock_sizes_settled)

    def _dock_sizes_settled(self) -> None:
        self._sizes_pending = False

    def resizeEvent(self, event: QResizeEvent) -> None:  # noqa: N802 (Qt override)
        super().resizeEvent(event)
        if self._sizes_pending and self.isVisible():
            self._default_dock_sizes()

    def closeEvent(self, event: QCloseEvent) -> None:  # noqa: N802 (Qt override)
        self.shutdown()
        super().closeEvent(event)

    def shutdown(self) -> None:
        """Stop timers, close the link and join its threads (idempotent)."""
        if self._closed:
            return
        self._closed = True
        window_settings.store(self, self.settings)
        self.link_status.stall_timer.stop()
        self.statusBar().clearMessage()  # also stops the status bar's message timer
        self.display.stop()
        self.pid.shutdown()
        self.exporter.shutdown()
        self.analysis.shutdown()
        self.replay.shutdown()
        self.bridge.shutdown()
        self.sender.shutdown()
        logger.debug("main window shut down")

