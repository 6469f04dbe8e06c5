"""Wire frames: messages to bytes and an incremental stream decoder that never raises.

A frame is ``0x00 COBS(ver_flags u8 | msg_type u8 | seq u16 LE | payload | CRC-32 LE) 0x00``
(``docs/protocol.md`` section 2). The zero byte is the only delimiter, so the decoder resyncs at
the next zero whatever came before; bad frames are dropped and counted in ``DecoderStats``.

``encode`` is a pure function (any thread). A ``StreamDecoder`` holds the bytes of an unfinished
frame and belongs to one thread at a time: the link's reader thread, or the emulator's loop.
"""

from __future__ import annotations

import logging
import struct
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import NamedTuple

from cobs import cobs

from eyes_of_gui.protocol.messages import MESSAGE_TYPES, Message

logger = logging.getLogger(__name__)

FRAME_VERSION = 1
"""High nibble of ver_flags; a frame with another value is a framing error."""
FLAG_RETRANSMIT = 0x01
"""ver_flags bit 0: the host sends this command again (same seq) after a missing ACK."""
HEADER_SIZE = 4
CRC_SIZE = 4
DEFAULT_MAX_PAYLOAD = 2048
"""Largest payload accepted until the device declares its own in HELLO_REPLY."""
ABSOLUTE_MAX_PAYLOAD = 65535
"""HELLO_REPLY.max_payload is a u16."""

CRC_RESIDUE = 0x2144DF1C
"""CRC-32 (reflected, final xor) of any data followed by its own CRC in little-endian order,
so one crc32 call checks a whole body without slicing the CRC off."""

_HEADER = struct.Struct("<BBH")
_DELIMITER = b"\x00"


def encode(message: Message, seq: int, *, flags: int = 0) -> bytes:
    """The whole wire frame for ``message``, leading and trailing zero bytes included.

    ``seq`` is taken modulo 65536. ``flags`` fills the low nibble of ver_flags
    (``FLAG_RETRANSMIT``). A field outside its wire type's range raises ``ValueError``.
    """
    try:
        payload = message.encode_payload()
        body = _HEADER.pack((FRAME_VERSION << 4) | (flags & 0x0F), message.TYPE_ID, seq & 0xFFFF)
    except struct.error as exc:
        raise ValueError(f"cannot encode {type(message).__name__}: {exc}") from exc
    body += payload
    body += zlib.crc32(body).to_bytes(4, "little")
    return b"\x00" + cobs.encode(body) + b"\x00"


def max_encoded_size(max_payload: int) -> int:
    """Longest COBS-encoded frame (delimiters excluded) for payloads up to ``max_payload``."""
    decoded = HEADER_SIZE + max_payload + CRC_SIZE
    return decoded + decoded // 254 + 1


class Decoded(NamedTuple):
    """One message taken from the stream, with the seq and ver_flags low nibble it came with."""

    seq: int
    message: Message
    flags: int = 0


class Rejected(NamedTuple):
    """An intact frame (CRC good) that can't be delivered: ``reason`` is ``"unknown type"`` or
    ``"bad payload"``. A device answers such a command with a NAK (``docs/protocol.md``)."""

    seq: int
    type_id: int
    flags: int
    reason: str


@dataclass
class DecoderStats:
    """What a decoder has seen; every dropped frame is counted in exactly one error field.

    ``frames`` counts messages delivered. ``framing_errors``: invalid COBS, a frame shorter than
    header + CRC, or an unknown frame version. ``oversize``: a run of bytes longer than the
    largest frame (discarded up to the next zero). ``unknown_types``: intact frames of a type not
    in the registry. ``bad_payloads``: intact frames whose payload doesn't decode. ``seq_gaps``:
    sequence numbers skipped between intact frames (dropped frames); ``seq_rewinds``: a seq at or
    behind the previous one (a device restart, or a duplicate). ``sync_bytes``: bytes before the
    first delimiter after a start or reset, i.e. the tail of a frame the host opened the port in
    the middle of; they are skipped, not counted as an error, because the device streams from
    power-on and a host that connects mid-frame has lost nothing it could have had.
    """

    bytes: int = 0
    frames: int = 0
    crc_errors: int = 0
    framing_errors: int = 0
    oversize: int = 0
    unknown_types: int = 0
    bad_payloads: int = 0
    seq_gaps: int = 0
    seq_rewinds: int = 0
    sync_bytes: int = 0

    @property
    def dropped(self) -> int:
        """Frames received but not delivered, for whatever reason."""
        return (
            self.crc_errors + self.framing_errors + self.oversize + self.unknown_types
            + self.bad_payloads
        )

    def as_dict(self) -> dict[str, int]:
        return asdict(self)


class StreamDecoder:
    """Turns bytes, in chunks of any size, into messages; never raises on wire data.

    Work per call is a ``bytes.split`` on the zero delimiter plus C calls (COBS, CRC, struct)
    per frame: no Python loop over bytes.
    """

    def __init__(self, max_payload: int = DEFAULT_MAX_PAYLOAD, *, track_seq: bool = True,
                 on_rejected: Callable[[Rejected], None] | None = None) -> None:
        """``on_rejected`` is called, during ``feed``, with each intact frame of an unknown type
        or an undecodable payload (they are counted either way)."""
        self.stats = DecoderStats()
        self._track_seq = track_seq
        self._on_rejected = on_rejected
        self._pending = b""
        self._discarding = False
        self._last_seq: int | None = None
        self._synced = False
        self.max_payload = max_payload

    @property
    def max_payload(self) -> int:
        return self._max_payload

    @max_payload.setter
    def max_payload(self, value: int) -> None:
        if not 0 < value <= ABSOLUTE_MAX_PAYLOAD:
            raise ValueError(f"max_payload must be in 1..{ABSOLUTE_MAX_PAYLOAD}, got {value}")
        self._max_payload = value
        self._max_encoded = max_encoded_size(value)

    @property
    def partial(self) -> bool:
        """Whether the last ``feed`` ended inside a frame (its bytes are held, or skipped)."""
        return bool(self._pending) or self._discarding

    def reset(self) -> None:
        """Forget a partial frame and the last seq (after reopening the port); keep the stats."""
        self._pending = b""
        self._discarding = False
        self._last_seq = None
        self._synced = False

    def feed(self, data: bytes | bytearray | memoryview) -> list[Decoded]:
        """Messages completed by ``data``, in stream order."""
        stats = self.stats
        stats.bytes += len(data)
        if not data:
            return []
        chunk = data if type(data) is bytes else bytes(data)
        if not self._synced:
            zero = chunk.find(_DELIMITER)
            if zero < 0:
                stats.sync_bytes += len(chunk)
                return []
            self._synced = True
            stats.sync_bytes += zero
            chunk = chunk[zero + 1:]
        if self._discarding:
            zero = chunk.find(_DELIMITER)
            if zero < 0:
                return []
            self._discarding = False
            chunk = chunk[zero + 1:]
        buffer = self._pending + chunk if self._pending else chunk
        parts = buffer.split(_DELIMITER)
        tail = parts.pop()
        if len(tail) > self._max_encoded:
            stats.oversize += 1
            self._discarding = True
            tail = b""
        self._pending = tail
        out: list[Decoded] = []
        max_encoded = self._max_encoded
        types = MESSAGE_TYPES
        cobs_decode = cobs.decode
        crc32 = zlib.crc32
        unpack_header = _HEADER.unpack_from
        track_seq = self._track_seq
        last_seq = self._last_seq
        for part in parts:
            if not part:
                continue
            if len(part) > max_encoded:
                stats.oversize += 1
                continue
            try:
                body = cobs_decode(part)
            except cobs.DecodeError:
                stats.framing_errors += 1
                continue
            if len(body) < HEADER_SIZE + CRC_SIZE:
                stats.framing_errors += 1
                continue
            if crc32(body) != CRC_RESIDUE:
                stats.crc_errors += 1
                continue
            ver_flags, type_id, seq = unpack_header(body)
            if ver_flags >> 4 != FRAME_VERSION:
                stats.framing_errors += 1
                continue
            if track_seq:
                if last_seq is not None:
                    skipped = (seq - last_seq - 1) & 0xFFFF
                    if skipped:
                        if skipped < 0x8000:
                            stats.seq_gaps += skipped
                        else:
                            stats.seq_rewinds += 1
                last_seq = seq
            cls = types.get(type_id)
            if cls is None:
                stats.unknown_types += 1
                if self._on_rejected is not None:
                    self._on_rejected(Rejected(seq, type_id, ver_flags & 0x0F, "unknown type"))
                continue
            try:
                message = cls.decode_payload(body[HEADER_SIZE:-CRC_SIZE])
            except (ValueError, struct.error) as exc:
                stats.bad_payloads += 1
                logger.debug("dropped %s frame seq %d: %s", cls.__name__, seq, exc)
                if self._on_rejected is not None:
                    self._on_rejected(Rejected(seq, type_id, ver_flags & 0x0F, "bad payload"))
                continue
            stats.frames += 1
            out.append(Decoded(seq, message, ver_flags & 0x0F))
        self._last_seq = last_seq
        return out
