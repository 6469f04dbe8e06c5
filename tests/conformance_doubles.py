"""Devices that break (or keep) one rule of docs/protocol.md: test doubles for the tester.

The device is the emulator (the C core); a double is a ``Tap`` between the tester and it that
changes the bytes crossing: the commands the device receives (dropped, rewritten, answered by
the tap instead) and the frames it sends (dropped, rewritten, added). The tap renumbers the
device's frames as it sends them on, so a double breaks Q-1 only when it means to. ``Double``
subclasses say what they change; ``MUTATIONS`` maps each to the rule ids the tester must fail,
``CORRECT`` lists devices that break nothing and must pass. Runs on the tester's thread.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, replace
from typing import ClassVar

from cobs import cobs

from eyes_of_gui.conformance import frames
from eyes_of_gui.protocol import messages as m

MT = m.MessageType
RETRANSMIT = 0x01


@dataclass(frozen=True)
class Body:
    """One decoded frame crossing the tap."""

    version: int
    flags: int
    type_id: int
    seq: int
    payload: bytes

    def wire(self) -> bytes:
        data = frames.body(self.type_id, self.payload, self.seq, self.flags, self.version)
        return b"\x00" + cobs.encode(data) + b"\x00"


def parse(run: bytes) -> Body | None:
    """The intact frame in one run between zeros, or None (not COBS, short, bad CRC)."""
    try:
        data = cobs.decode(run)
    except cobs.DecodeError:
        return None
    if len(data) < 8 or zlib.crc32(data[:-4]) != int.from_bytes(data[-4:], "little"):
        return None
    seq = int.from_bytes(data[2:4], "little")
    return Body(data[0] >> 4, data[0] & 0x0F, data[1], seq, data[4:-4])


def command_of(body: Body) -> m.Message | None:
    """The command a frame carries, or None (not a command, or a payload cut short)."""
    kind = m.COMMAND_TYPES.get(body.type_id)
    try:
        return kind.decode_payload(body.payload) if kind is not None else None
    except (ValueError, struct.error):
        return None


class Double:
    """Passes everything on unchanged: a correct device. Subclasses break one thing."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        """The command as the device gets it (None: it never gets it)."""
        return body

    def from_host_run(self, tap: Tap, run: bytes) -> bytes:
        """A run that is not an intact frame (garbage, bad CRC), as the device gets it."""
        return run

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        """What the host gets for one frame the device sent."""
        return [body]


class Tap:
    """A pyserial-like port: the tester's side of ``port`` through ``double``."""

    def __init__(self, port, double: Double) -> None:
        self.port = port
        self.double = double
        self._out = bytearray()
        self._from_device = b""
        self._from_host = b""
        self._seq: int | None = None
        self.mode: int | None = None
        """The mode of the last STATUS the device sent."""

    # ------------------------------------------------------------------ pyserial's face

    @property
    def timeout(self) -> float | None:
        return self.port.timeout

    @timeout.setter
    def timeout(self, value: float | None) -> None:
        self.port.timeout = value

    @property
    def in_waiting(self) -> int:
        return len(self._out) or self.port.in_waiting

    @property
    def emulator(self):
        return self.port.emulator

    def read(self, size: int = 1) -> bytes:
        if not self._out:
            self._pull()
        data = bytes(self._out[:size])
        del self._out[:size]
        return data

    def write(self, data: bytes) -> int:
        runs = (self._from_host + data).split(b"\x00")
        self._from_host = runs.pop()
        out = bytearray()
        for run in runs:
            if not run:
                out += b"\x00"
                continue
            body = parse(run)
            if body is None:
                out += self.double.from_host_run(self, run) + b"\x00"
                continue
            passed = self.double.from_host(self, body)
            if passed is not None:
                out += cobs.encode(frames.body(passed.type_id, passed.payload, passed.seq,
                                               passed.flags, passed.version)) + b"\x00"
        if out:
            self.port.write(bytes(out))
        return len(data)

    def reset_input_buffer(self) -> None:
        self.port.reset_input_buffer()
        self._out.clear()
        self._from_device = b""

    def close(self) -> None:
        self.port.close()

    # ------------------------------------------------------------------ the device's side

    def _pull(self) -> None:
        data = self.port.read(self.port.in_waiting or 1)
        runs = (self._from_device + data).split(b"\x00")
        self._from_device = runs.pop()
        for run in runs:
            body = parse(run) if run else None
            if body is None:
                continue
            if body.type_id == MT.STATUS:
                self.mode = m.Status.decode_payload(body.payload).mode
            for sent in self.double.from_device(self, body):
                self.send(sent)

    def send(self, body: Body) -> None:
        """Send ``body`` on to the host under the tap's own sequence numbers."""
        self._seq = body.seq if self._seq is None else (self._seq + 1) & 0xFFFF
        self._out += replace(body, seq=self._seq).wire()

    def send_bytes(self, data: bytes) -> None:
        """Bytes that are not a frame, to the host as they are."""
        self._out += data

    def answer(self, command: Body, message: m.Message) -> None:
        """Answer ``command`` as the device would have (a reply, an ACK or a NAK)."""
        self.send(Body(1, 0, message.TYPE_ID, 0, message.encode_payload()))

    def ack(self, command: Body) -> None:
        self.answer(command, m.Ack(command.seq, command.type_id))

    def nak(self, command: Body, code: m.NakCode) -> None:
        self.answer(command, m.Nak(command.seq, command.type_id, code, 1, 1))


def _status(body: Body) -> m.Status:
    return m.Status.decode_payload(body.payload)


def _with_status(body: Body, **changes: int) -> Body:
    status = replace(_status(body), **changes)
    return replace(body, payload=status.encode_payload())


# ---------------------------------------------------------------------- mode rules (issue 13)

class StateBeforeRange(Double):
    """MOVE in TRACKING NAKed BAD_STATE before its range is looked at (A-10)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        if body.type_id == MT.MOVE and tap.mode == m.DeviceMode.TRACKING:
            tap.nak(body, m.NakCode.BAD_STATE)
            return None
        return body


class TrackingOffInQuietModes(Double):
    """SET_TRACKING(0) ACKed in IDLE and STREAMING (M-5)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        if body.type_id == MT.SET_TRACKING and body.payload[:1] == b"\x00" and \
                tap.mode in (m.DeviceMode.IDLE, m.DeviceMode.STREAMING):
            tap.ack(body)
            return None
        return body


class TrackingOnInStreaming(Double):
    """SET_TRACKING(1) in STREAMING ACKed (M-5)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        if body.type_id == MT.SET_TRACKING and body.payload[:1] not in (b"", b"\x00") and \
                tap.mode == m.DeviceMode.STREAMING:
            tap.ack(body)
            return None
        return body


class MoveInTracking(Double):
    """MOVE in TRACKING ACKed when its fields are in range (M-7)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        move = command_of(body)
        if isinstance(move, m.Move) and move.direction < 6 and move.step_cdeg <= 9000 and \
                tap.mode == m.DeviceMode.TRACKING:
            tap.ack(body)
            return None
        return body


class StopKeepsReference(Double):
    """STOP leaves REFERENCE_SET on (M-3): IDLE's STATUS keeps the flag it had."""

    had = False

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id != MT.STATUS:
            return [body]
        status = _status(body)
        flag = int(m.StatusFlags.REFERENCE_SET)
        if status.mode == m.DeviceMode.IDLE and self.had:
            return [_with_status(body, flags=status.flags | flag)]
        self.had = bool(status.flags & flag)
        return [body]


# ---------------------------------------------------------------------- duplicates and counts

REPLY_OF = {MT.PARAM_VALUE: (MT.SET_PARAM, MT.GET_PARAM), MT.PID_VALUES: (MT.SET_PID, MT.GET_PID)}


class HelloKeepsDuplicates(Double):
    """HELLO does not empty the duplicate memory (H-5): the tap answers a retransmission of a
    command answered before the last HELLO from what it saw, without passing it on."""

    def __init__(self) -> None:
        self.answers: dict[tuple[int, int], list[Body]] = {}
        self.before_hello: set[tuple[int, int]] = set()

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        key = (body.seq, body.type_id)
        if body.flags & RETRANSMIT and key in self.before_hello and self.answers.get(key):
            for answer in self.answers[key]:
                tap.send(answer)
            return None
        if body.type_id == MT.HELLO:
            self.before_hello = set(self.answers)
        if not body.flags & RETRANSMIT:
            self.answers.pop(key, None)
            self.before_hello.discard(key)
        return body

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id in (MT.ACK, MT.NAK):
            seq, type_id = struct.unpack_from("<HB", body.payload)
            self.answers.setdefault((seq, type_id), []).append(body)
        elif body.type_id in REPLY_OF:
            message = m.MESSAGE_TYPES[body.type_id].decode_payload(body.payload)
            for kind in REPLY_OF[body.type_id]:
                self.answers.setdefault((message.command_seq, kind), []).append(body)
        return [body]


class HelloRetransmissionCarriedOut(Double):
    """A retransmitted HELLO carried out again (it empties the duplicate memory) (D-1)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        if body.type_id == MT.HELLO and body.flags & RETRANSMIT:
            return replace(body, flags=body.flags & ~RETRANSMIT)
        return body


class DuplicatesNotCounted(Double):
    """STATUS.commands_received leaves out the retransmissions (A-9)."""

    retransmissions = 0

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        self.retransmissions += bool(body.flags & RETRANSMIT)
        return body

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id != MT.STATUS:
            return [body]
        count = _status(body).commands_received - self.retransmissions
        return [_with_status(body, commands_received=max(0, count))]


class BadCrcCounted(Double):
    """Frames with a bad CRC are counted in STATUS.commands_received (A-9)."""

    bad = 0

    def from_host_run(self, tap: Tap, run: bytes) -> bytes:
        try:
            data = cobs.decode(run)
        except cobs.DecodeError:
            return run
        self.bad += len(data) >= 8 and data[1] < 0x80
        return run

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id != MT.STATUS:
            return [body]
        return [_with_status(body, commands_received=_status(body).commands_received + self.bad)]


# ---------------------------------------------------------------------- a device that says little

class AnswersOnlyHello(Double):
    """Answers HELLO and nothing else: most rules can't be checked (the run must not pass)."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id in (MT.ACK, MT.NAK):
            return [body] if body.payload[2] == MT.HELLO else []
        if body.type_id in (MT.PID_VALUES, MT.PARAM_VALUE, MT.PARAM_INFO):
            return []
        return [body]


class SilentPort(Double):
    """Nothing ever comes back (a port with no device)."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        return []


class FloodingPort(Double):
    """Text without a zero byte instead of frames (a device printing debug text only)."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        tap.send_bytes(b"debug: still booting\r\n" * 4)
        return []


# ---------------------------------------------------------------------- framing and answers

class FirstPingAfterGarbageLost(Double):
    """A PING right after garbage on the line is lost, its retransmission answered (F-6)."""

    after_garbage = False

    def from_host_run(self, tap: Tap, run: bytes) -> bytes:
        self.after_garbage = True
        return run

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        lost = self.after_garbage and body.type_id == MT.PING and not body.flags & RETRANSMIT
        self.after_garbage = False
        return None if lost else body


class NakSaysOldVersion(Double):
    """NAKs carry version 1.0 while HELLO_REPLY says 1.1 (H-3)."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.NAK and len(body.payload) >= 6:
            return [replace(body, payload=body.payload[:4] + b"\x01\x00")]
        return [body]


class RefusedHostGetsOtherNaks(Double):
    """While a HELLO of another major is refused, an unknown type is NAKed UNKNOWN_COMMAND and a
    payload cut short BAD_PAYLOAD instead of VERSION_MISMATCH (H-3, section 7's order)."""

    refused = False

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        if body.type_id == MT.HELLO and body.payload:
            self.refused = body.payload[0] != m.PROTOCOL_MAJOR
            return body
        if not self.refused:
            return body
        if body.type_id not in m.COMMAND_TYPES:
            tap.nak(body, m.NakCode.UNKNOWN_COMMAND)
            return None
        if command_of(body) is None:
            tap.nak(body, m.NakCode.BAD_PAYLOAD)
            return None
        return body


class LaterMinorAppends(Double):
    """A device of minor 2 (HELLO_REPLY and NAKs say 1.2) that appends a field to STEREO_FRAME
    and STATUS, as section 14 lets a later minor do: it breaks nothing."""

    APPENDED: ClassVar[bytes] = b"\x5a\xa5"

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        payload = body.payload
        if body.type_id == MT.HELLO_REPLY:
            payload = payload[:1] + b"\x02" + payload[2:]
        elif body.type_id == MT.NAK and len(payload) >= 6:
            payload = payload[:5] + b"\x02" + payload[6:]
        elif body.type_id in (MT.STEREO_FRAME, MT.STATUS):
            payload = payload + self.APPENDED
        return [replace(body, payload=payload)]


class VersionZeroExecuted(Double):
    """Frames of version 0 are carried out as version 1 (F-4)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        return replace(body, version=1) if body.version == 0 else body


SHORT_PADDED: dict[int, int] = {MT.SET_TRACKING: 1, MT.GET_PARAM_INFO: 2}


class ShortPayloadsPadded(Double):
    """SET_TRACKING and GET_PARAM_INFO cut short are padded with zeros and carried out (A-6)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        size = SHORT_PADDED.get(body.type_id)
        if size is not None and len(body.payload) < size:
            return replace(body, payload=body.payload.ljust(size, b"\x00"))
        return body


LAYOUT_BYTES: dict[int, int] = {MT.SET_PID: 7, MT.MOVE: 3}


class TrailingBytesRefused(Double):
    """SET_PID and MOVE with bytes after their layout NAKed BAD_PAYLOAD (A-8)."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        size = LAYOUT_BYTES.get(body.type_id)
        if size is not None and len(body.payload) > size:
            tap.nak(body, m.NakCode.BAD_PAYLOAD)
            return None
        return body


# ---------------------------------------------------------------------- parameters

SKIPPED_BY_DEFAULTS = m.ParamId.TRACK_LEAD_MS
INJECTED_SEQ = 0xFF00
"""Seq of the commands the tap sends the device itself; their answers go no further."""


class DefaultsSkipsAParameter(Double):
    """PARAM_STORAGE DEFAULTS leaves TRACK_LEAD_MS as it was (P-4)."""

    value: int | None = None

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        command = command_of(body)
        if isinstance(command, m.SetParam) and command.param_id == SKIPPED_BY_DEFAULTS:
            self.value = command.value
        if body.type_id == MT.PARAM_STORAGE and body.payload == bytes([2]) and \
                self.value is not None:
            keep = m.SetParam(SKIPPED_BY_DEFAULTS, self.value).encode_payload()
            tap.port.write(body.wire() + Body(1, 0, MT.SET_PARAM, INJECTED_SEQ, keep).wire())
            return None
        return body

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        seq = int.from_bytes(body.payload[:2], "little")
        answers_injected = body.type_id in (MT.ACK, MT.NAK) and seq == INJECTED_SEQ
        value = body.type_id == MT.PARAM_VALUE and \
            m.ParamValue.decode_payload(body.payload).command_seq == INJECTED_SEQ
        return [] if answers_injected or value else [body]


class ParamInfoLiesAboutRange(Double):
    """PARAM_INFO gives TRACK_LEAD_MS a maximum of 2000; SET_PARAM refuses above 1000 (P-3)."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.PARAM_INFO:
            info = m.ParamInfo.decode_payload(body.payload)
            if info.param_id == m.ParamId.TRACK_LEAD_MS:
                return [replace(body, payload=replace(info, maximum=2000).encode_payload())]
        return [body]


MANY_PARAMS = 257
"""One more than the tester once capped the walk at."""
EXTRA_PARAMS = MANY_PARAMS - len(m.PARAMS)
EXTRA_FIRST_ID = 1000
EXTRA_DEFAULT = 5


class ManyParameters(Double):
    """A correct device with 257 parameters (the emulator's and enough extra ones): the tap
    answers for the extra ones (ids 1000.., INT 0..10, default 5) and gives every PARAM_INFO
    the count 257."""

    def __init__(self) -> None:
        self.base: int | None = None
        self.values = dict.fromkeys(range(EXTRA_FIRST_ID, EXTRA_FIRST_ID + EXTRA_PARAMS),
                                    EXTRA_DEFAULT)

    @property
    def count(self) -> int:
        return (self.base or 0) + EXTRA_PARAMS

    def _info(self, seq: int, index: int) -> m.ParamInfo:
        param_id = EXTRA_FIRST_ID + index - (self.base or 0)
        return m.ParamInfo(seq, index, self.count, param_id, m.ParamKind.INT, 0, 10,
                           EXTRA_DEFAULT, self.values[param_id], f"EXTRA_{param_id}", "1",
                           "a parameter of this device only")

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        command = command_of(body)
        if isinstance(command, m.GetParamInfo) and self.base is not None and \
                command.index >= self.base:
            if command.index >= self.count:
                tap.nak(body, m.NakCode.OUT_OF_RANGE)
            else:
                tap.answer(body, self._info(body.seq, command.index))
                tap.ack(body)
            return None
        if isinstance(command, (m.GetParam, m.SetParam)) and command.param_id in self.values:
            if isinstance(command, m.SetParam):
                if not 0 <= command.value <= 10:
                    tap.nak(body, m.NakCode.OUT_OF_RANGE)
                    return None
                self.values[command.param_id] = command.value
            value = self.values[command.param_id]
            tap.answer(body, m.ParamValue(command.param_id, value, body.seq))
            tap.ack(body)
            return None
        if isinstance(command, m.ParamStorage) and command.action == m.StorageAction.DEFAULTS:
            self.values = dict.fromkeys(self.values, EXTRA_DEFAULT)
        return body

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.PARAM_INFO:
            info = m.ParamInfo.decode_payload(body.payload)
            self.base = info.count
            return [replace(body, payload=replace(info, count=self.count).encode_payload())]
        return [body]


class RefusesEverySetParam(Double):
    """Every SET_PARAM NAKed OUT_OF_RANGE: the restore is refused for all parameters."""

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        if body.type_id == MT.SET_PARAM:
            tap.nak(body, m.NakCode.OUT_OF_RANGE)
            return None
        return body


# ---------------------------------------------------------------------- hostile devices

LARGE_PAYLOAD = 100_000


class HugeStereoFrame(Double):
    """One STEREO_FRAME of 100 kB instead of 678 bytes, intact (S-1, S-5)."""

    sent = False

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.STEREO_FRAME and not self.sent:
            self.sent = True
            return [replace(body, payload=body.payload.ljust(LARGE_PAYLOAD, b"\x01"))]
        return [body]


ESCAPED_NAME = "\x1b[2J\x1b[31mEyes OF\x1b[0m"


class AnsiName(Double):
    """A device name with ANSI escapes (clear the screen, red): a correct device."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.HELLO_REPLY:
            reply = m.HelloReply.decode_payload(body.payload)
            return [replace(body, payload=replace(reply, device_name=ESCAPED_NAME)
                            .encode_payload())]
        return [body]


class MajorTwo(Double):
    """A device of protocol 2.0: its HELLO_REPLY says so."""

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.HELLO_REPLY:
            reply = m.HelloReply.decode_payload(body.payload)
            return [replace(body, payload=replace(reply, protocol_major=2, protocol_minor=0)
                            .encode_payload())]
        return [body]


# ---------------------------------------------------------------------- streams

class NoStatusOnErrorBits(Double):
    """A STATUS that changes only the error bits is never sent (T-4)."""

    last: m.Status | None = None

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id != MT.STATUS:
            return [body]
        status, last = _status(body), self.last
        self.last = status
        if last is not None and (status.mode, status.flags) == (last.mode, last.flags) and \
                status.error_bits != last.error_bits:
            return []
        return [body]


class StatusMadeUp(Double):
    """After STATUS_PERIOD_MS changes, the next STATUS comes with three stale copies before it,
    200 ms apart back in time (T-3)."""

    pending = False

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        command = command_of(body)
        if isinstance(command, m.SetParam) and command.param_id == m.ParamId.STATUS_PERIOD_MS:
            self.pending = True
        return body

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id != MT.STATUS or not self.pending:
            return [body]
        self.pending = False
        t_us = _status(body).t_us
        stale = [_with_status(body, t_us=max(0, t_us - k * 200_000)) for k in (3, 2, 1)]
        return [*stale, body]


class AnswersBehindStreams(Double):
    """While ATTITUDE_PERIOD_MS is under 10, each ACK of a PING is held back until 6000 more
    bytes of stream went by (T-5)."""

    HOLD_BYTES: ClassVar[int] = 6000

    def __init__(self) -> None:
        self.held: list[tuple[int, Body]] = []
        self.streamed = 0
        self.heavy = False

    def from_host(self, tap: Tap, body: Body) -> Body | None:
        command = command_of(body)
        if isinstance(command, m.SetParam) and command.param_id == m.ParamId.ATTITUDE_PERIOD_MS:
            self.heavy = 0 < command.value < 10
        return body

    def from_device(self, tap: Tap, body: Body) -> list[Body]:
        if body.type_id == MT.ACK and body.payload[2] == MT.PING and self.heavy:
            self.held.append((self.streamed + self.HOLD_BYTES, body))
            return []
        self.streamed += len(body.wire())
        due = [b for when, b in self.held if when <= self.streamed]
        self.held = [(when, b) for when, b in self.held if when > self.streamed]
        return [body, *due]


MUTATIONS: dict[str, tuple[type[Double], frozenset[str]]] = {
    "SET_TRACKING(0) ACKed in IDLE and STREAMING": (TrackingOffInQuietModes, frozenset({"M-5"})),
    "SET_TRACKING(1) ACKed in STREAMING": (TrackingOnInStreaming, frozenset({"M-5"})),
    "MOVE ACKed in TRACKING": (MoveInTracking, frozenset({"M-7"})),
    "BAD_STATE before OUT_OF_RANGE": (StateBeforeRange, frozenset({"A-10"})),
    "STOP keeps REFERENCE_SET": (StopKeepsReference, frozenset({"M-3"})),
    "HELLO keeps the duplicate memory": (HelloKeepsDuplicates, frozenset({"H-5"})),
    "a retransmitted HELLO carried out again": (HelloRetransmissionCarriedOut,
                                                frozenset({"D-1"})),
    "duplicates not counted": (DuplicatesNotCounted, frozenset({"A-9"})),
    "bad-CRC frames counted": (BadCrcCounted, frozenset({"A-9"})),
    "first PING after garbage lost": (FirstPingAfterGarbageLost, frozenset({"F-6"})),
    "NAKs say 1.0, HELLO_REPLY 1.1": (NakSaysOldVersion, frozenset({"H-3"})),
    "version-0 frames carried out": (VersionZeroExecuted, frozenset({"F-4"})),
    "refused host: other NAKs before VERSION_MISMATCH": (RefusedHostGetsOtherNaks,
                                                         frozenset({"H-3"})),
    "short SET_TRACKING / GET_PARAM_INFO padded": (ShortPayloadsPadded,
                                                   frozenset({"A-6", "A-10"})),
    "SET_PID / MOVE with trailing bytes refused": (TrailingBytesRefused, frozenset({"A-8"})),
    "DEFAULTS skips TRACK_LEAD_MS": (DefaultsSkipsAParameter, frozenset({"P-4"})),
    "PARAM_INFO lies about a range": (ParamInfoLiesAboutRange, frozenset({"P-3"})),
    "a 100 kB STEREO_FRAME": (HugeStereoFrame, frozenset({"S-1", "S-5"})),
    "no STATUS on an error bit's change": (NoStatusOnErrorBits, frozenset({"T-4"})),
    "missed STATUS periods made up": (StatusMadeUp, frozenset({"T-3"})),
    "answers queued behind streams": (AnswersBehindStreams, frozenset({"T-5"})),
}
"""Injected violation -> the rules the tester must fail (and no other)."""

CORRECT: dict[str, type[Double]] = {
    "as it is": Double,
    "257 parameters": ManyParameters,
    "ANSI escapes in its name": AnsiName,
    "a later minor appending fields": LaterMinorAppends,
}
"""Devices that keep every rule: the tester must fail none of them."""
