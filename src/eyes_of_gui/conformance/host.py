"""A small synchronous host on the raw bytes: send frames, read frames, wait for answers.

``Host(port)`` reads the port only when asked (no thread). Every run of bytes between zeros is
kept as a ``Received`` (its wire bytes, body, header, and the message ``framing.StreamDecoder``
made of it, or why it made none), and every frame written as a ``Sent``, in one numbering, so a
check can show exactly the bytes that prove its point. ``exchange`` sends a command and waits for
the ACK or NAK of its seq, retransmitting with ``FLAG_RETRANSMIT`` as the spec's retry rule does.

Waits are measured in device time (the newest ``t_us`` of STATUS, ATTITUDE, FLOW or
STEREO_FRAME seen), with the wall clock as a cap, so they hold when an emulator runs faster than
real time. A frame larger than the decoder takes but intact (its CRC and version right) is
kept as ``TOO_LARGE``, with its body, for the rules on sizes. PARAM_STORAGE of anything but LOAD
and DEFAULTS is refused here, whoever asks: STORE, or an action a firmware might take for it,
would overwrite the user's flash.
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, fields

import serial

from eyes_of_gui.conformance.frames import decode_body, raw_frame, type_name
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.reading import drain_for, read_available

READ_TIMEOUT_S = 0.005
ANSWER_WAITS_S = (0.25, 0.5, 1.0)
"""How long ``exchange`` waits for the answer of each transmission (three in all)."""
SILENT_AFTER = 5
"""Exchanges in a row without any answer after which the device counts as gone."""


TOO_LARGE = "too large"
"""The problem of an intact frame beyond the decoder's largest payload."""


class DeviceSilentError(Exception):
    """The device stopped answering commands; the checks left can only be skipped."""


class PortLostError(Exception):
    """The port failed (unplugged, closed); the message says how."""


@dataclass
class Sent:
    """One frame written to the device."""

    index: int
    wall: float
    wire: bytes
    seq: int
    type_id: int
    flags: int
    what: str
    dev_us: int | None = None
    """The device time known when it was written."""


@dataclass
class Received:
    """One run of bytes between zeros from the device, decoded or not."""

    index: int
    wall: float
    wire: bytes
    """The run with its zeros as they came (the leading one only if the device sent it)."""
    body: bytes | None
    message: m.Message | None
    problem: str | None
    """None for a delivered message; else "invalid COBS", "short", "bad CRC", "version",
    "unknown type", "bad payload" or "oversize"."""
    leading_zero: bool | None
    """Whether an empty run (a second zero) came just before it; None for the first frame."""
    dev_us: int | None = None
    """The device time known when it arrived (its own, if it carries one)."""

    @property
    def _header(self) -> bytes | None:
        return self.body if self.body is not None and len(self.body) >= 8 else None

    @property
    def seq(self) -> int | None:
        head = self._header
        return int.from_bytes(head[2:4], "little") if head is not None else None

    @property
    def type_id(self) -> int | None:
        head = self._header
        return head[1] if head is not None else None

    @property
    def flags(self) -> int | None:
        head = self._header
        return head[0] & 0x0F if head is not None else None


@dataclass
class Outgoing:
    """A command to send: a message, or a type id and payload made by hand."""

    type_id: int
    payload: bytes
    what: str
    reply_type: int | None = None
    """The type id of the command's reply; by default that of the command its type id names."""

    def __post_init__(self) -> None:
        kind = m.COMMAND_TYPES.get(self.type_id)
        if self.reply_type is None and kind is not None and kind.REPLY_TYPE is not None:
            self.reply_type = kind.REPLY_TYPE.TYPE_ID

    @classmethod
    def of(cls, command: m.Command) -> Outgoing:
        reply = command.REPLY_TYPE.TYPE_ID if command.REPLY_TYPE is not None else None
        args = ", ".join(str(int(v)) if isinstance(v, int) else repr(v)
                         for v in (getattr(command, f.name) for f in fields(command)))
        what = type_name(command.TYPE_ID) + (f"({args})" if args else "")
        return cls(command.TYPE_ID, command.encode_payload(), what, reply)

    def wire(self, seq: int, flags: int = 0) -> bytes:
        return raw_frame(self.type_id, self.payload, seq, flags)


@dataclass
class Exchange:
    """A command, its transmissions, and what came back up to its ACK or NAK."""

    outgoing: Outgoing
    seq: int
    sends: list[Sent] = field(default_factory=list)
    answer: Received | None = None
    frames: list[Received] = field(default_factory=list)
    """Everything received from the first transmission to the answer, the answer included."""
    rtt_s: float | None = None

    @property
    def replies(self) -> list[Received]:
        """Frames of the command's reply type before the answer."""
        kind = self.outgoing.reply_type
        before = self.frames[:-1] if self.answer is not None else self.frames
        return [f for f in before if kind is not None and f.type_id == kind]

    @property
    def reply(self) -> m.Message | None:
        replies = self.replies
        return replies[-1].message if replies else None

    @property
    def ack(self) -> bool:
        return self.answer is not None and isinstance(self.answer.message, m.Ack)

    @property
    def nak_code(self) -> int | None:
        message = self.answer.message if self.answer is not None else None
        return message.code if isinstance(message, m.Nak) else None

    @property
    def outcome(self) -> str:
        """``ACK``, ``NAK <code>`` or ``no answer``, for explanations."""
        if self.answer is None:
            return "no answer"
        if self.ack:
            return "ACK"
        try:
            return f"NAK {m.NakCode(self.nak_code).name}"
        except ValueError:
            return f"NAK code {self.nak_code}"


def _stamp(message: m.Message | None) -> int | None:
    """The device time a stream message carries, in microseconds."""
    if isinstance(message, (m.Status, m.Attitude, m.FlowReport)):
        return message.t_us
    if isinstance(message, m.StereoFrame):
        return message.t_end_us
    return None


class Host:
    """The host side of one conformance run on an open pyserial port."""

    def __init__(self, port: serial.SerialBase) -> None:
        self.port = port
        port.timeout = READ_TIMEOUT_S
        self._drain = drain_for(port)
        self._decoder = framing.StreamDecoder(framing.ABSOLUTE_MAX_PAYLOAD, track_seq=False,
                                              on_rejected=self._rejected)
        self._decoder.feed(b"\x00")
        self._rejection: str | None = None
        self._synced = False
        self._pending = b""
        self._gap = False
        """An empty run (two zeros in a row) came since the last frame."""
        self._index = 0
        self._seq = 0
        self._silent = 0
        self.received: list[Received] = []
        self.sent: list[Sent] = []
        self.device_us: int | None = None
        self.sync_bytes = 0

    # ------------------------------------------------------------------ reading

    def poll(self, wait: bool = True) -> list[Received]:
        """Read what has arrived (waiting up to the read timeout for the first byte)."""
        try:
            data = read_available(self.port, self._drain) if wait else self._drain(self.port)
        except (serial.SerialException, OSError) as exc:
            raise PortLostError(str(exc) or type(exc).__name__) from exc
        return self._take(data, time.monotonic()) if data else []

    def _take(self, data: bytes, wall: float) -> list[Received]:
        if not self._synced:
            zero = data.find(b"\x00")
            if zero < 0:
                self.sync_bytes += len(data)
                return []
            self.sync_bytes += zero
            self._synced = True
            data = data[zero + 1:]
        parts = (self._pending + data).split(b"\x00")
        self._pending = parts.pop()
        out = []
        for run in parts:
            if not run:
                self._gap = True
                continue
            out.append(self._frame(run, wall))
        return out

    def _frame(self, run: bytes, wall: float) -> Received:
        stats = self._decoder.stats
        before = (stats.crc_errors, stats.framing_errors, stats.oversize)
        self._rejection = None
        decoded = self._decoder.feed(run + b"\x00")
        body = decode_body(run)
        problem = self._rejection
        if not decoded and problem is None:
            after = (stats.crc_errors, stats.framing_errors, stats.oversize)
            if after[0] > before[0]:
                problem = "bad CRC"
            elif after[2] > before[2]:
                problem = TOO_LARGE if _intact(body) else "oversize"
            elif body is None:
                problem = "invalid COBS"
            elif len(body) < 8:
                problem = "short"
            else:
                problem = "version"
        message = decoded[0].message if decoded else None
        leading: bool | None = self._gap or (None if not self.received else False)
        self._gap = False
        wire = (b"" if leading is False else b"\x00") + run + b"\x00"
        frame = Received(self._next_index(), wall, wire, body, message, problem, leading)
        stamp = _stamp(message)
        if stamp is not None and (self.device_us is None or stamp > self.device_us):
            self.device_us = stamp
        frame.dev_us = self.device_us
        self.received.append(frame)
        return frame

    def _rejected(self, frame: framing.Rejected) -> None:
        self._rejection = frame.reason

    def _next_index(self) -> int:
        self._index += 1
        return self._index

    def since(self, index: int) -> list[Received]:
        """The frames received after the event numbered ``index``, oldest first."""
        out = []
        for frame in reversed(self.received):
            if frame.index <= index:
                break
            out.append(frame)
        out.reverse()
        return out

    # ------------------------------------------------------------------ waiting

    def wait_for(self, match: Callable[[Received], bool], seconds: float) -> Received | None:
        """The first frame from now on that ``match`` accepts, or None after ``seconds``."""
        found: list[Received] = []

        def done(frame: Received) -> bool:
            if match(frame):
                found.append(frame)
                return True
            return False

        self.run_for(seconds, done)
        return found[0] if found else None

    def run_for(self, seconds: float, stop: Callable[[Received], bool] | None = None
                ) -> list[Received]:
        """Everything received in the next ``seconds`` of device time (or until ``stop``).

        The wall clock caps the wait at three times ``seconds`` while device time moves, and
        at 1.5 times when the device sends nothing that carries it.
        """
        start_dev = self.device_us
        start_wall = time.monotonic()
        out: list[Received] = []
        while True:
            for frame in self.poll():
                out.append(frame)
                if stop is not None and stop(frame):
                    return out
            now_dev = self.device_us
            if start_dev is None and now_dev is not None:
                start_dev = now_dev
            moved = start_dev is not None and now_dev is not None and now_dev > start_dev
            if moved and now_dev - start_dev >= seconds * 1e6:
                return out
            cap = 3.0 if moved else 1.5
            if time.monotonic() - start_wall >= seconds * cap:
                return out

    # ------------------------------------------------------------------ sending

    def next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFFFF
        return self._seq

    def send_wire(self, wire: bytes, seq: int, type_id: int, flags: int, what: str) -> Sent:
        """Write one frame as it is (after taking in what has arrived)."""
        _refuse_store(wire)
        self.poll(wait=False)
        try:
            self.port.write(wire)
        except (serial.SerialException, OSError) as exc:
            raise PortLostError(str(exc) or type(exc).__name__) from exc
        sent = Sent(self._next_index(), time.monotonic(), wire, seq, type_id, flags, what,
                    self.device_us)
        self.sent.append(sent)
        return sent

    def send(self, outgoing: Outgoing, seq: int | None = None, flags: int = 0) -> Sent:
        seq = self.next_seq() if seq is None else seq
        return self.send_wire(outgoing.wire(seq, flags), seq, outgoing.type_id, flags,
                              outgoing.what)

    def exchange(self, command: m.Command | Outgoing, *, seq: int | None = None,
                 flags: int = 0, waits: tuple[float, ...] = ANSWER_WAITS_S) -> Exchange:
        """Send ``command`` and wait for its ACK or NAK, retransmitting as the spec says."""
        outgoing = command if isinstance(command, Outgoing) else Outgoing.of(command)
        seq = self.next_seq() if seq is None else seq
        result = Exchange(outgoing, seq)

        def answers(frame: Received) -> bool:
            result.frames.append(frame)
            return isinstance(frame.message, (m.Ack, m.Nak)) and \
                frame.message.command_seq == seq

        for attempt, wait in enumerate(waits):
            sent = self.send(outgoing, seq, flags | (framing.FLAG_RETRANSMIT if attempt else 0))
            result.sends.append(sent)
            answer = self.wait_for(answers, wait)
            if answer is not None:
                result.answer = answer
                result.rtt_s = answer.wall - sent.wall
                self._silent = 0
                return result
        self._silent += 1
        if self._silent >= SILENT_AFTER:
            raise DeviceSilentError(f"{SILENT_AFTER} commands in a row got no answer")
        return result


def _intact(body: bytes | None) -> bool:
    """A body of version 1 whose CRC is right."""
    return body is not None and len(body) >= 8 and body[0] >> 4 == 1 and \
        zlib.crc32(body[:-4]) == int.from_bytes(body[-4:], "little")


SAFE_STORAGE = (m.StorageAction.LOAD, m.StorageAction.DEFAULTS)
"""The only PARAM_STORAGE actions that leave the host."""


def _refuse_store(wire: bytes) -> None:
    """Never let PARAM_STORAGE STORE, or any action a firmware might take for it, out."""
    for run in wire.split(b"\x00"):
        data = decode_body(run) if run else None
        if data is not None and len(data) >= 8 and data[1] == m.MessageType.PARAM_STORAGE:
            payload = data[4:-4]
            if len(payload) != 1 or payload[0] not in SAFE_STORAGE:
                raise ValueError("the conformance tester sends PARAM_STORAGE LOAD and DEFAULTS "
                                 "only, never STORE or an action a device might take for it")
