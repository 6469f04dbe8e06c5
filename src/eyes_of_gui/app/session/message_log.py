"""The console's memory: the last messages in and out and the link's events, bounded (no Qt).

``MessageTap`` sits where the recorder's tap sits, under the link (it is a ``RecordingTransport``
that also hands every frame crossing it to a ``MessageLog``): the bytes the reader reads, on the
reader thread, and every frame written, on whichever thread sends (the sender, the reader when
it retransmits, the connect worker for HELLO). It only cuts them at the zero delimiters and
appends the COBS-encoded frames with their time; opening and wording them is left to the console
(``views.message_text``), which does it only for what it shows. ``MessageLog`` is a fixed-size
pair of rings behind one short lock, streams apart from the rest (commands, answers, events),
each of fixed size: an hour at 1000 frames a second costs no more memory than a minute, the
commands of that hour stay, and a reader that asks ``since`` a position learns how many
entries it missed. Entries are plain tuples (``LogEntry``), which the garbage collector leaves
alone.
"""

from __future__ import annotations

import heapq
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from eyes_of_gui.app.model.message_text import EVENT, RX, TX, LogEntry
from eyes_of_gui.protocol.messages import MessageType
from eyes_of_gui.recording import RecordingTransport

DEFAULT_CAPACITY = 5000
"""Stream messages kept (about 40 s of the paper's streams: attitude at 100 Hz)."""
OTHER_CAPACITY = 20000
"""Commands, answers, replies and link events kept: hours of a person's commands."""
STREAM_TYPES = (MessageType.STEREO_FRAME, MessageType.FLOW, MessageType.ATTITUDE,
                MessageType.STATUS)
_STREAM_IDS = frozenset(int(t) for t in STREAM_TYPES)
_DELIMITER = b"\x00"
MAX_PENDING_BYTES = 1 << 16
"""Bytes kept of a frame not finished yet; longer runs without a delimiter are dropped."""


class MessageLog:
    """Two rings: the last ``stream_capacity`` stream messages the device sends on its own, and
    the last ``other_capacity`` of the rest (commands, answers, replies, link events), so the
    100 Hz attitude stream can't push the handshake and the user's commands out within a
    minute. ``add_frames`` and ``note`` from any thread; positions count every entry."""

    def __init__(self, stream_capacity: int = DEFAULT_CAPACITY,
                 other_capacity: int = OTHER_CAPACITY,
                 clock: Callable[[], float] = time.time) -> None:
        self.stream_capacity, self.other_capacity = stream_capacity, other_capacity
        self.clock = clock
        self._lock = threading.Lock()
        self._streams: deque[_Kept] = deque(maxlen=stream_capacity)
        self._others: deque[_Kept] = deque(maxlen=other_capacity)
        self._total = 0

    @property
    def capacity(self) -> int:
        """Entries kept at most, both rings together."""
        return self.stream_capacity + self.other_capacity

    @property
    def total(self) -> int:
        """Entries added since the log was made (``clear`` keeps counting): the position of
        the next one."""
        return self._total

    @property
    def oldest(self) -> int:
        """The position of the oldest entry still kept."""
        with self._lock:
            heads = [ring[0][0] for ring in (self._streams, self._others) if ring]
            return min(heads) if heads else self._total

    def add_frames(self, kind: str, frames: list[bytes], t_s: float | None = None) -> None:
        """Keep ``frames`` (COBS-encoded, without delimiters) crossing in direction ``kind``."""
        if not frames:
            return
        stamp = self.clock() if t_s is None else t_s
        with self._lock:
            for frame in frames:
                ring = self._streams if kind == RX and is_stream(frame) else self._others
                ring.append((self._total, stamp, kind, frame))
                self._total += 1

    def note(self, text: str, t_s: float | None = None) -> None:
        """Keep a line about the link (connected, lost, reconnected, the handshake...)."""
        stamp = self.clock() if t_s is None else t_s
        with self._lock:
            self._others.append((self._total, stamp, EVENT, text))
            self._total += 1

    def since(self, position: int) -> tuple[list[LogEntry], int, int]:
        """The entries from ``position`` on, oldest first; the position after them; and how
        many entries from ``position`` on are no longer kept (missed)."""
        with self._lock:
            total = self._total
            parts = [_from(ring, position) for ring in (self._streams, self._others)]
        kept = list(heapq.merge(*parts))
        missed = max(total - position, 0) - len(kept)
        return [(t, kind, data) for _seq, t, kind, data in kept], total, max(missed, 0)

    def clear(self) -> None:
        """Forget every entry kept; positions go on counting."""
        with self._lock:
            self._streams.clear()
            self._others.clear()


_Kept = tuple[int, float, str, "bytes | str"]
"""An entry as a ring keeps it: its position, then the ``LogEntry``'s three values."""


def _from(ring: deque[_Kept], position: int) -> list[_Kept]:
    """The ring's entries at ``position`` or after, oldest first (lock held)."""
    out = []
    for kept in reversed(ring):
        if kept[0] < position:
            break
        out.append(kept)
    out.reverse()
    return out


def is_stream(frame: bytes) -> bool:
    """Whether a COBS-encoded frame is one of the device's streams (frames, flow, attitude,
    status), from its type byte: the second of the frame, third of its COBS encoding (the
    header's first bytes are never zero, so the code byte covers them)."""
    return len(frame) > 2 and frame[0] >= 3 and frame[2] in _STREAM_IDS


class MessageTap(RecordingTransport):
    """The recorder's tap that also copies each frame crossing it into ``log``.

    Bytes read before the first delimiter after (re)opening are the end of a frame the host
    joined in the middle of: they are skipped, as the link's decoder skips them.
    """

    def __init__(self, inner: Any, log: MessageLog, *,
                 clock: Callable[[], float] | None = None, **kwargs: Any) -> None:
        """``clock``: the time (s since the epoch) to stamp entries with (a replay's recorded
        time); None: the log's, now."""
        super().__init__(inner, **kwargs)
        self.log = log
        self.clock = clock
        self._pending = b""
        self._synced = False

    def _stamp(self) -> float | None:
        return self.clock() if self.clock is not None else None

    def replace_inner(self, inner: Any) -> None:
        super().replace_inner(inner)
        self._pending = b""
        self._synced = False

    def read(self, size: int = 1) -> bytes:
        data = super().read(size)
        if data:
            self._take_rx(bytes(data))
        return data

    def write(self, data: bytes | bytearray | memoryview) -> int | None:
        written = super().write(data)
        sent = bytes(data) if written is None else bytes(data)[:written]
        # The link writes whole frames, each between its two delimiters.
        self.log.add_frames(TX, [part for part in sent.split(_DELIMITER) if part],
                            self._stamp())
        return written

    def _take_rx(self, data: bytes) -> None:
        """Cut ``data`` at the delimiters (the reader thread is the only caller)."""
        if not self._synced:
            zero = data.find(_DELIMITER)
            if zero < 0:
                return
            self._synced = True
            data = data[zero:]
        parts = (self._pending + data).split(_DELIMITER) if self._pending else data.split(
            _DELIMITER)
        tail = parts.pop()
        self._pending = tail if len(tail) <= MAX_PENDING_BYTES else b""
        self.log.add_frames(RX, [part for part in parts if part], self._stamp())
