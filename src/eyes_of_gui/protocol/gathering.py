"""When the link's reader reads again: small reads are gathered, what is awaited is not delayed.

A UART behind a pseudo-terminal or a USB bridge arrives in pieces, and the platform sends
ATTITUDE 100 times a second: waking and decoding for each piece or message costs far more than
the decoding itself (on a small virtual machine a wake-up alone is about 0.1 ms of CPU). So
after a small read the reader waits before it reads again, and what arrives meanwhile waits
with it:

- ``GATHER_S`` after a read that ended inside a message or brought something a reply may follow
  (a frame's FLOW report follows the frame), or while a command awaits its answer;
- ``QUIET_GATHER_S`` after a read that brought only routine telemetry (``ROUTINE_MESSAGES``):
  nothing the host waits for is due, and the 100 Hz ATTITUDE costs a quarter of the wake-ups;
- but never past the moment the next stereo frame is expected (the median of the last frame
  intervals, ``FRAME_LEAD_S`` early): from then on the short wait, so that a frame is read
  within ``GATHER_S`` of arriving, as if there were no quiet wait;
- no wait after a big read (a fast stream).

A command sent during a wait ends it (the Link's business); after a quiet line the first bytes
are read as soon as they arrive.
"""

from __future__ import annotations

import statistics
from collections import deque

from eyes_of_gui.protocol.messages import Attitude, Message, Status

GATHER_S = 0.010
"""The short wait: less than one 60 Hz display period."""
QUIET_GATHER_S = 0.040
"""The wait after routine telemetry while no frame is due: at 100 ATTITUDE a second, about 25
reads a second instead of 100 (reader 2.6 -> 1.2 % of a core on a small virtual machine)."""
FRAME_LEAD_S = 0.010
"""How long before a frame is expected the short waits take over (the frames' jitter)."""
FRAME_HISTORY = 5
"""Frame intervals the expected next frame is estimated from (their median: one late or
dropped frame doesn't move it)."""
MAX_FRAME_INTERVAL_S = 2.0
"""Frames further apart are not a stream to wait for."""
GATHER_BELOW_BYTES = 256
"""A read at least this big means a fast stream: read again at once."""
ROUTINE_MESSAGES: tuple[type[Message], ...] = (Attitude, Status)
"""Periodic telemetry that nothing waits on: reading it a few milliseconds late costs nothing."""


class GatherPolicy:
    """The reader's wait after each read; told when each stereo frame arrives.

    Used by the Link's reader thread only. The defaults are the module's constants; a benchmark
    or a test may give other waits, or ``foresee_frames=False`` for a reader that ignores when
    the next frame is due (the quiet wait then runs its full length before a frame as well).
    """

    def __init__(self, *, gather_s: float = GATHER_S, quiet_gather_s: float = QUIET_GATHER_S,
                 foresee_frames: bool = True) -> None:
        self.gather_s = gather_s
        """The short wait."""
        self.quiet_gather_s = quiet_gather_s
        """The wait after routine telemetry."""
        self.foresee_frames = foresee_frames
        """Whether the quiet wait ends ``FRAME_LEAD_S`` before the next frame is expected."""
        self._intervals: deque[float] = deque(maxlen=FRAME_HISTORY)
        self._last_frame_s: float | None = None

    def reset(self) -> None:
        """A new connection: forget the frame timing."""
        self._intervals.clear()
        self._last_frame_s = None

    def note_frame(self, now_s: float) -> None:
        last, self._last_frame_s = self._last_frame_s, now_s
        if last is None:
            return
        interval = now_s - last
        if interval > MAX_FRAME_INTERVAL_S:
            self._intervals.clear()
        else:
            self._intervals.append(interval)

    def frame_interval_s(self) -> float | None:
        """The median of the last frame intervals, or None (no steady stream). Worked out when
        a wait asks (at 1000 frames/s reads are big and rarely do), not for every frame."""
        return statistics.median(self._intervals) if self._intervals else None

    def next_frame_s(self) -> float | None:
        """When the next stereo frame is expected to arrive, or None (no steady stream)."""
        interval_s = self.frame_interval_s()
        if interval_s is None or self._last_frame_s is None:
            return None
        return self._last_frame_s + interval_s

    def wait_s(self, now_s: float, read_bytes: int, *, routine_only: bool, partial: bool,
               awaiting_answer: bool) -> float:
        """How long to let bytes gather after a read of ``read_bytes`` (0: read at once).

        ``routine_only``: the read completed nothing but ``ROUTINE_MESSAGES`` (or nothing at
        all); ``partial``: it ended inside a message; ``awaiting_answer``: a command's ACK is
        outstanding.
        """
        if read_bytes >= GATHER_BELOW_BYTES:
            return 0.0
        gather_s = self.gather_s
        if not routine_only or partial or awaiting_answer:
            return gather_s
        quiet_s = self.quiet_gather_s
        due_s = self.next_frame_s() if self.foresee_frames else None
        if due_s is None or now_s > due_s + (self.frame_interval_s() or 0.0):
            # No stream, or the frame is a whole interval overdue: it isn't coming soon.
            return quiet_s
        lead_s = due_s - FRAME_LEAD_S - now_s
        if lead_s >= quiet_s:
            return quiet_s
        return max(lead_s, gather_s)
