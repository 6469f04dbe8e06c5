"""LinkBridge: the only object of the app that touches a ``Link`` (lives on the GUI thread).

Every source is a URL opened by ``connect_to`` on the ``eyes-of-connect`` worker, which reports
back by queued signals; the link's reader thread only stores messages and emits. A live link
reads through the recorder's tap and is reopened after a loss (auto-reconnect, growing
interval); a recording's ``replay://FILE`` has neither, nor a handshake, and ``replay_started``
hands over its port's player. Command outcomes arrive as ``command_finished``.
"""

from __future__ import annotations

import enum
import logging
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial
from typing import Any

import serial
from PySide6.QtCore import QObject, QTimer, Signal, Slot

from eyes_of_gui.app.model.telemetry import TelemetryStore
from eyes_of_gui.app.session.message_log import MessageLog, MessageTap
from eyes_of_gui.protocol.errors import ProtocolVersionError
from eyes_of_gui.protocol.link import CommandResult, Link, LinkStats
from eyes_of_gui.protocol.messages import Ack, Attitude, Command, HelloReply, Message, Nak
from eyes_of_gui.protocol.ports import PortInfo
from eyes_of_gui.protocol.transports import DEFAULT_BAUDRATE, url_scheme
from eyes_of_gui.recording import Recorder, RecordingTransport, ReplaySource
from eyes_of_gui.recording.urlhandler.protocol_replay import SCHEME as REPLAY_SCHEME

logger = logging.getLogger(__name__)

ANSWERS_DATED = 64
"""How many answers ``attitude_before_answer`` remembers."""

CONNECT_THREAD_PREFIX = "eyes-of-connect"
RECONNECT_FIRST_S = 0.3
RECONNECT_MAX_S = 2.0


class LinkState(enum.Enum):
    DISCONNECTED = "disconnected"
    CONNECTING = "connecting"
    CONNECTED = "connected"
    LOST = "lost"
    REPLAYING = "replaying"


@dataclass(frozen=True)
class ConnectionInfo:
    """What a successful (re)connection found out."""

    url: str
    device_info: HelloReply | None
    port_info: PortInfo | None
    reconnected: bool
    different_device: str | None = None
    """A reconnection that found another device than the one lost: that device and the lost
    one, in one phrase (``Link.different_device``); None for the same device or a connection."""
    player: ReplaySource | None = None
    """For a recording: its port's player (pause, speed, seek, step)."""


class LinkBridge(QObject):
    """Owns the Link; turns its thread callbacks into Qt signals and stores its messages."""

    connected = Signal(object)
    connect_failed = Signal(str)
    lost = Signal(str)
    reconnect_failed = Signal(int, str)
    disconnected = Signal()
    command_finished = Signal(object)
    replay_started = Signal(object)

    _opened = Signal(int, object, object, bool)
    _open_failed = Signal(int, str, bool)
    _lost_from_reader = Signal(int, str)
    _finished_from_link = Signal(object)

    def __init__(
        self,
        store: TelemetryStore | None = None,
        parent: QObject | None = None,
        host_name: str = "eyes-of-gui",
    ) -> None:
        super().__init__(parent)
        self.store = store if store is not None else TelemetryStore()
        self.host_name = host_name
        self.auto_reconnect = True
        self.recorder = Recorder()
        self.message_log = MessageLog()
        """Every frame in and out and the link's events, for the console (its tap below)."""
        self.drops_mark = 0
        """Sequence gaps of this link that are no drops of the device: those up to a replay's
        last jump (``mark_drops``); 0 for a live link."""
        self._replaying = False
        self._players: list[ReplaySource] = []
        """The player of the replay port being opened (set on the connect worker)."""
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix=CONNECT_THREAD_PREFIX)
        self._link: Link | None = None
        self._url: str | None = None
        self._baudrate = DEFAULT_BAUDRATE
        self._generation = 0
        self._last_attitude_us: int | None = None
        self._attitude_at_answer: OrderedDict[int, int | None] = OrderedDict()
        """Per command seq, the device time of the last ATTITUDE before its ACK or NAK."""
        self._state = LinkState.DISCONNECTED
        self._closed = False
        self._reconnect_attempt = 0
        self._reconnect_timer = QTimer(self)
        self._reconnect_timer.setObjectName("reconnectTimer")
        self._reconnect_timer.setSingleShot(True)
        self._reconnect_timer.timeout.connect(self._try_reopen)
        self._opened.connect(self._on_opened)
        self._open_failed.connect(self._on_open_failed)
        self._lost_from_reader.connect(self._on_lost)
        self._finished_from_link.connect(self._on_finished)

    # -- state ---------------------------------------------------------------------------------

    @property
    def state(self) -> LinkState:
        return self._state

    @property
    def url(self) -> str | None:
        return self._url

    @property
    def baudrate(self) -> int:
        return self._baudrate

    @property
    def is_connected(self) -> bool:
        return self._state is LinkState.CONNECTED

    @property
    def device_info(self) -> HelloReply | None:
        return self._link.device_info if self._link is not None else None

    @property
    def port_info(self) -> PortInfo | None:
        """The USB identity of the live link's port, when the OS lists it."""
        return self._link.port_info if self._link is not None else None

    def stats(self) -> LinkStats | None:
        return self._link.stats if self._link is not None else None

    def mark_drops(self) -> None:
        """Count drops from here on (any thread): a replay that jumped to another frame skipped
        sequence numbers that the device never lost, and the decoder counted them as gaps.
        Called once the frame jumped to is decoded, so that jump is behind the mark."""
        stats = self.stats()
        self.drops_mark = stats.decoder.seq_gaps if stats is not None else 0

    # -- connect / disconnect --------------------------------------------------------------------

    def connect_to(self, url: str, baudrate: int = DEFAULT_BAUDRATE) -> None:
        """Open ``url`` in the worker; ``connected`` (``replay_started`` for a ``replay://``
        recording) or ``connect_failed`` follows. What the store held is dropped."""
        if self._closed:
            return
        self._drop_link()
        self._generation += 1
        self._url = url
        self._baudrate = baudrate
        self._state = LinkState.CONNECTING
        self._reconnect_attempt = 0
        self._replaying = url_scheme(url) == REPLAY_SCHEME
        self._players = []
        self.drops_mark = 0
        self.store.clear()
        generation = self._generation
        if self._replaying:
            self.recorder.set_tap(None)
            wrap = partial(_found_player, self._players, MessageTap(None, self.message_log))
        else:
            tap = MessageTap(None, self.message_log)
            self.recorder.set_tap(tap)
            wrap = partial(_tapped, tap)
        link = Link(
            url,
            baudrate=baudrate,
            on_message=partial(self._deliver, generation),
            on_lost=lambda reason, g=generation: self._lost_from_reader.emit(g, reason),
            handshake=not self._replaying,
            host_name=self.host_name,
            wrap_transport=wrap,
        )
        self._link = link
        logger.info("%s %s at %d baud", "replaying" if self._replaying else "connecting to",
                    url, baudrate)
        self._executor.submit(self._open_in_worker, generation, link, False)

    @property
    def is_replaying(self) -> bool:
        return self._replaying and self._link is not None

    def disconnect_link(self) -> None:
        """Close the link (in the worker) and stop any reconnection."""
        was = self._state
        self._drop_link()
        self._generation += 1
        self._state = LinkState.DISCONNECTED
        if was is not LinkState.DISCONNECTED:
            self.disconnected.emit()

    def shutdown(self) -> None:
        """Stop the timer, close the link and join the worker (called when the window closes)."""
        if self._closed:
            return
        self._closed = True
        self._reconnect_timer.stop()
        self._generation += 1
        self._drop_link()
        self._executor.shutdown(wait=True)
        self.recorder.stop()
        self._state = LinkState.DISCONNECTED

    def _drop_link(self) -> None:
        self._reconnect_timer.stop()
        link, self._link = self._link, None
        if link is not None:
            self._executor.submit(_close_quietly, link)

    # -- commands --------------------------------------------------------------------------------

    def send(self, command: Command) -> Future[CommandResult]:
        """Send through the link; the outcome arrives as ``command_finished`` (never blocks)."""
        link = self._link
        if link is None or self._state is not LinkState.CONNECTED:
            future: Future[CommandResult] = Future()
            future.set_result(CommandResult(command, "closed", None, 0, None))
        else:
            future = link.send(command)
        future.add_done_callback(self._on_future_done)
        return future

    def _on_future_done(self, future: Future[CommandResult]) -> None:
        # Runs on the reader or sender thread: only hand over. ``command_finished`` is emitted
        # on the GUI thread, so its receivers are called as it is emitted, never by an event
        # queued for one that has meanwhile disconnected.
        if not self._closed:
            self._finished_from_link.emit(future.result())

    @Slot(object)
    def _on_finished(self, result: CommandResult) -> None:
        if not self._closed:
            self.command_finished.emit(result)

    # -- reader and worker side -----------------------------------------------------------------

    def _deliver(self, generation: int, message: Message) -> None:
        """Store a message of the link of ``generation`` (its reader thread): a link dropped
        by a disconnect or another connection may still read while it closes, and nothing it
        reads then may be shown as the new source's."""
        if generation == self._generation:
            if isinstance(message, Attitude):
                self._last_attitude_us = message.t_us
            elif isinstance(message, Ack | Nak):
                self._attitude_at_answer[message.command_seq] = self._last_attitude_us
                while len(self._attitude_at_answer) > ANSWERS_DATED:
                    self._attitude_at_answer.popitem(last=False)
            self.store.put(message)

    def attitude_before_answer(self, seq: int | None) -> int | None:
        """Device time of the last ATTITUDE received before the answer to command ``seq``:
        the command was carried out within one attitude period after it (the step test)."""
        return self._attitude_at_answer.get(seq) if seq is not None else None

    def _open_in_worker(self, generation: int, link: Link, reopen: bool) -> None:
        try:
            info = link.reopen() if reopen else link.open()
        except ProtocolVersionError as exc:
            self._open_failed.emit(generation, str(exc), False)
            return
        except OSError as exc:
            self._open_failed.emit(generation, str(exc), reopen)
            return
        except Exception as exc:
            logger.exception("opening %s failed", link.name)
            self._open_failed.emit(generation, f"{link.name}: {exc}", reopen)
            return
        if self._closed or generation != self._generation:
            _close_quietly(link)
            return
        self._opened.emit(generation, link, info, reopen)

    # -- GUI-thread slots ------------------------------------------------------------------------

    @Slot(int, object, object, bool)
    def _on_opened(self, generation: int, link: Link, info: Any, reopen: bool) -> None:
        if generation != self._generation or link is not self._link:
            return
        if self._replaying:
            self._state = LinkState.REPLAYING
            assert self._url is not None
            player = self._players[0] if self._players else None
            self.replay_started.emit(ConnectionInfo(self._url, None, None, False, player=player))
            return
        self._state = LinkState.CONNECTED
        self._reconnect_attempt = 0
        assert self._url is not None
        different_device = link.different_device if reopen else None
        if reopen:
            self._note_reopened(info, different_device)
        self.connected.emit(
            ConnectionInfo(self._url, info, link.port_info, reopen, different_device)
        )

    def _note_reopened(self, info: HelloReply | None, different_device: str | None) -> None:
        """Log and record a reconnection (GUI thread); the Link has logged a different device."""
        if different_device is None:
            logger.info("%s is back", self._url)
            self.recorder.note_event("reopened")
            return
        self.recorder.note_event("reopened", different_device=different_device)
        if info is not None:
            self.recorder.note_handshake(info)

    @Slot(int, str, bool)
    def _on_open_failed(self, generation: int, message: str, reopen: bool) -> None:
        if generation != self._generation:
            return
        if reopen and self.auto_reconnect:
            self._state = LinkState.LOST
            self.reconnect_failed.emit(self._reconnect_attempt, message)
            self._schedule_reopen()
            return
        logger.error("%s", message)
        self._link = None
        self._state = LinkState.DISCONNECTED
        self.connect_failed.emit(message)

    @Slot(int, str)
    def _on_lost(self, generation: int, reason: str) -> None:
        if generation != self._generation or self._closed:
            return
        self._state = LinkState.LOST
        self.recorder.note_event("lost", reason=reason)
        self.lost.emit(reason)
        if self.auto_reconnect and not self._replaying:
            self._reconnect_attempt = 0
            self._schedule_reopen()

    def set_auto_reconnect(self, enabled: bool) -> None:
        self.auto_reconnect = enabled
        if enabled and self._state is LinkState.LOST and not self._reconnect_timer.isActive():
            self._schedule_reopen()
        elif not enabled:
            self._reconnect_timer.stop()

    def _schedule_reopen(self) -> None:
        delay_s = min(RECONNECT_FIRST_S * (1.5 ** self._reconnect_attempt), RECONNECT_MAX_S)
        self._reconnect_timer.start(round(delay_s * 1000))

    @Slot()
    def _try_reopen(self) -> None:
        link = self._link
        if link is None or self._closed or self._state is not LinkState.LOST:
            return
        self._reconnect_attempt += 1
        logger.info("reconnecting to %s (attempt %d)", self._url, self._reconnect_attempt)
        self._executor.submit(self._open_in_worker, self._generation, link, True)


def _tapped(tap: RecordingTransport, transport: serial.SerialBase) -> Any:
    """The Link's ``wrap_transport``: the same tap (a duck-typed port) over each port it opens.

    Runs on the connect worker, at open and at every reopen.
    """
    tap.replace_inner(transport)
    return tap


def _found_player(found: list[ReplaySource], tap: MessageTap, port: serial.SerialBase) -> Any:
    """The Link's ``wrap_transport`` for a recording: keep its port's player, read the port
    through the console's tap, which stamps what it reads with the recorded time.

    Runs on the connect worker; the GUI thread reads ``found`` after ``_opened``.
    """
    player: ReplaySource = port.controller
    found.append(player)
    tap.clock = partial(recorded_time_s, player)
    tap.replace_inner(port)
    return tap


def recorded_time_s(player: ReplaySource) -> float:
    """When what the player is replaying now was recorded (s since the epoch)."""
    return player.header.start_unix_ns / 1e9 + player.position_s


def _close_quietly(link: Link) -> None:
    try:
        link.close()
    except Exception:
        logger.exception("closing %s failed", link.name)
