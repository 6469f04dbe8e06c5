"""Hand-over of decoded messages from the link's reader thread to the GUI thread (no Qt).

The reader thread calls ``TelemetryStore.put``, which only stores (the newest frame in one slot,
FLOW and ATTITUDE in bounded deques, the newest STATUS) under one short lock; the display timer
``drain``s it on the GUI thread. The first frame or flow report after a drain calls ``wake``,
and the stored frame's FLOW report once more; a frame stored without it is
``frame_awaits_flow``; ``clear(until_frame_id=...)`` drops what comes before a replay's seek
target, and ``after_frame`` stores, right after a given frame, the numbers a replay read for
it from the file (docs/app.md, "How it works").
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from eyes_of_gui.protocol.messages import (
    Attitude,
    FlowReport,
    Message,
    Status,
    StereoFrame,
)

DEFAULT_TELEMETRY_DEPTH = 8192
DEVICE_CLOCK_BACK_S = 1.0
"""A device time this far behind the newest one seen is a new clock (the board restarted, or a
replay went back): the host alignment starts again; so does one that falls this far behind
the host's for ``CLOCK_BEHIND_SAMPLES`` samples in a row (a device that was paused)."""
CLOCK_BEHIND_SAMPLES = 3


@dataclass(frozen=True)
class TimedFrame:
    """A STEREO_FRAME and the host's monotonic time (s) when its last byte was decoded."""

    frame: StereoFrame
    t_rx_s: float


@dataclass(frozen=True)
class TimedFlow:
    """A FLOW report and the host's monotonic receive time (s)."""

    report: FlowReport
    t_rx_s: float


@dataclass(frozen=True)
class FrameFollow:
    """What to store right after the STEREO_FRAME ``frame_id`` arrives (``after_frame``)."""

    frame_id: int
    messages: tuple[Message, ...] = ()
    then: Callable[[], None] | None = None
    """Called on the putting thread once they are stored (outside the lock)."""


@dataclass
class Drained:
    """Everything that arrived since the previous ``drain``, oldest first."""

    frame: TimedFrame | None = None
    frames_received: int = 0
    frames_overwritten: int = 0
    flows: list[TimedFlow] = field(default_factory=list)
    attitudes: list[Attitude] = field(default_factory=list)
    status: Status | None = None
    telemetry_overflow: int = 0


class TelemetryStore:
    """Latest-frame slot plus bounded deques; ``put`` from any thread, ``drain`` from one."""

    def __init__(
        self,
        depth: int = DEFAULT_TELEMETRY_DEPTH,
        clock: Callable[[], float] = time.monotonic,
        wake: Callable[[], None] | None = None,
    ) -> None:
        self._lock = threading.Lock()
        self._clock = clock
        self.wake = wake
        self._wake_armed = True
        self._pair_wake_armed = True
        self._frame: TimedFrame | None = None
        self._frames_received = 0
        self._frames_overwritten = 0
        self._flows: deque[TimedFlow] = deque(maxlen=depth)
        self._attitudes: deque[Attitude] = deque(maxlen=depth)
        self._status: Status | None = None
        self._overflow = 0
        self._discard_until_id: int | None = None
        self._follow: FrameFollow | None = None
        self.discarded = 0
        """Messages dropped while waiting for the frame a seek asked for (``clear``)."""
        self.total_frames = 0

    def put(self, message: Message) -> None:
        """Store one decoded message (called on the link's reader thread)."""
        t_rx_s = self._clock()
        follow = None
        with self._lock:
            if self._discard_until_id is not None:
                if (not isinstance(message, StereoFrame)
                        or message.frame_id != self._discard_until_id):
                    self.discarded += 1
                    return
                self._discard_until_id = None
            wake = self._store(message, t_rx_s)
            if (isinstance(message, StereoFrame) and self._follow is not None
                    and self._follow.frame_id == message.frame_id):
                follow, self._follow = self._follow, None
                for extra in follow.messages:
                    wake |= self._store(extra, t_rx_s)
        if follow is not None and follow.then is not None:
            follow.then()
        if wake and self.wake is not None:
            self.wake()

    def _store(self, message: Message, t_rx_s: float) -> bool:
        """Keep one message (lock held); whether the display should be woken for it."""
        wake = False
        if isinstance(message, StereoFrame):
            if self._frame is not None:
                self._frames_overwritten += 1
            self._frame = TimedFrame(message, t_rx_s)
            self._frames_received += 1
            self.total_frames += 1
            wake, self._wake_armed = self._wake_armed, False
        elif isinstance(message, FlowReport):
            self._append(self._flows, TimedFlow(message, t_rx_s))
            paired = (self._pair_wake_armed and self._frame is not None
                      and self._frame.frame.frame_id == message.frame_id)
            wake = self._wake_armed or paired
            self._wake_armed = False
            self._pair_wake_armed &= not paired
        elif isinstance(message, Attitude):
            self._append(self._attitudes, message)
        elif isinstance(message, Status):
            self._status = message
        return wake

    def after_frame(self, frame_id: int | None, messages: Sequence[Message] = (),
                    then: Callable[[], None] | None = None) -> None:
        """When the STEREO_FRAME ``frame_id`` is stored, store ``messages`` right after it, as
        if they had arrived with it, and call ``then`` (any thread; one such wish at a time, a
        new one replaces it, ``clear`` forgets it; None: none).

        A replay paused on a frame has not read what follows it (its FLOW report): the window
        reads those numbers from the file and hands them over here, so they are shown with
        their frame and never before it.
        """
        with self._lock:
            self._follow = None if frame_id is None else FrameFollow(
                frame_id, tuple(messages), then)

    def _append(self, queue: deque, item: object) -> None:
        if len(queue) == queue.maxlen:
            self._overflow += 1
        queue.append(item)

    def drain(self) -> Drained:
        """Take everything stored since the last call (called on the GUI thread)."""
        with self._lock:
            out = Drained(
                frame=self._frame,
                frames_received=self._frames_received,
                frames_overwritten=self._frames_overwritten,
                flows=list(self._flows),
                attitudes=list(self._attitudes),
                status=self._status,
                telemetry_overflow=self._overflow,
            )
            self._empty()
        return out

    def clear(self, until_frame_id: int | None = None) -> None:
        """Drop everything not drained yet (any thread).

        With ``until_frame_id``, also drop every message put after this call until the
        STEREO_FRAME with that id arrives (a replay seek: call it before the player restarts,
        so the frame sought to can't come first and be dropped). Without it, any such wait ends.
        Either way an ``after_frame`` wish is forgotten.
        """
        with self._lock:
            self._empty()
            self._discard_until_id = until_frame_id
            self._follow = None

    def _empty(self) -> None:
        """Forget the stored items and counters (lock held)."""
        self._frame = None
        self._frames_received = 0
        self._frames_overwritten = 0
        self._flows.clear()
        self._attitudes.clear()
        self._status = None
        self._overflow = 0
        self._wake_armed = True
        self._pair_wake_armed = True

    @property
    def frame_awaits_flow(self) -> bool:
        """A frame is stored without its FLOW report (the last one stored is another frame's),
        so the display may hold it back briefly and show both in one repaint."""
        with self._lock:
            frame = self._frame
            return frame is not None and not (
                self._flows and self._flows[-1].report.frame_id == frame.frame.frame_id)

    def backlog(self) -> int:
        """Items waiting for the next drain (a growing backlog means the GUI can't keep up)."""
        with self._lock:
            return len(self._flows) + len(self._attitudes)


class DeviceClock:
    """Maps device microseconds to host monotonic seconds.

    The offset is the smallest (host receive - device time) seen over the last ``window``
    samples: the least-delayed message bounds the true offset from above, and a sliding window
    follows the slow drift between the two crystals. A device time more than
    ``DEVICE_CLOCK_BACK_S`` behind the newest one is another clock (a restarted board, a replay
    gone back) and starts the alignment again: kept, the old, smaller offsets would put every
    later frame seconds in the past (latency read 5-16 s after an auto-reconnect). So does a
    device clock that fell more than that behind the host's and stays there (a paused device).
    """

    def __init__(self, window: int = 64) -> None:
        self._offsets: deque[float] = deque(maxlen=window)
        self._offset_s: float | None = None
        self._newest_us: int | None = None
        self._behind = 0
        """Samples in a row whose offset is more than ``DEVICE_CLOCK_BACK_S`` above the one
        in force."""

    def observe(self, t_device_us: int, t_host_s: float) -> None:
        newest = self._newest_us
        if newest is not None and t_device_us < newest - DEVICE_CLOCK_BACK_S * 1e6:
            self.reset()
            newest = None
        offset_s = t_host_s - t_device_us * 1e-6
        if self._offset_s is not None and offset_s > self._offset_s + DEVICE_CLOCK_BACK_S:
            # The device's clock fell behind the host's (it was paused, or could not keep up:
            # an emulator after SIGSTOP): after a few such samples, align afresh; kept, the old
            # offset read the latency 10 s high for 24 s after a 10 s pause. One late message
            # (a host stall) is no reason.
            self._behind += 1
            if self._behind >= CLOCK_BEHIND_SAMPLES:
                self.reset()
                newest = None
        else:
            self._behind = 0
        self._newest_us = t_device_us if newest is None else max(newest, t_device_us)
        self._offsets.append(offset_s)
        self._offset_s = min(self._offsets)

    def reset(self) -> None:
        """Forget the alignment (a new device, a reconnection, a replay that jumped)."""
        self._behind = 0
        self._offsets.clear()
        self._offset_s = None
        self._newest_us = None

    def to_host_s(self, t_device_us: int) -> float | None:
        if self._offset_s is None:
            return None
        return t_device_us * 1e-6 + self._offset_s


class RateMeter:
    """Events per second over a sliding window of host time (GUI thread)."""

    def __init__(self, window_s: float = 2.0) -> None:
        self._window_s = window_s
        self._events: deque[tuple[float, int]] = deque()
        self._count = 0

    def add(self, t_s: float, count: int = 1) -> None:
        if count <= 0:
            return
        self._events.append((t_s, count))
        self._count += count
        self._expire(t_s)

    def _expire(self, now_s: float) -> None:
        while self._events and now_s - self._events[0][0] > self._window_s:
            self._count -= self._events.popleft()[1]

    def reset(self) -> None:
        self._events.clear()
        self._count = 0

    def rate(self, now_s: float) -> float:
        """Events per second; 0 when fewer than two events are in the window."""
        self._expire(now_s)
        if len(self._events) < 2:
            return 0.0
        span_s = max(now_s - self._events[0][0], 1e-6)
        return (self._count - self._events[0][1]) / span_s
