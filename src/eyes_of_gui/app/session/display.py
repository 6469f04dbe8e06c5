"""The display timer: drains the telemetry store and updates every widget once per tick.

GUI thread, at most 60 ticks a second. Each tick shows the newest frame and its arrows; numbers
and plots change with a frame, at most 10 times a second (on the timer alone while no frames
come), rates twice a second. The single-shot ``displayTimer`` is armed 100 ms after each tick,
and sooner when the store wakes it for a new frame or flow report (docs/app.md, "How it works").
Each tick ends with a ``DisplaySnapshot`` (``snapshot_ready``) for the panels that read it.
With each readout write, and twice a second, it also greys what is no longer true: numbers
of a device that stopped, went quiet or whose link closed (``stale_groups``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtCore import QObject, Qt, QTimer, Signal

from eyes_of_gui.app.model.freshness import FLOW_STALE_S, FRAMES_STOPPED_S, Freshness
from eyes_of_gui.app.model.snapshot import DisplaySnapshot
from eyes_of_gui.app.model.telemetry import DeviceClock, Drained, RateMeter, TelemetryStore
from eyes_of_gui.app.plots.live_plots import LivePlots
from eyes_of_gui.app.views.flow_verdict import invalid_reason
from eyes_of_gui.app.views.frame_view import FrameView
from eyes_of_gui.app.views.readout import LinkFigures, ReadoutPanel
from eyes_of_gui.protocol.framing import DecoderStats
from eyes_of_gui.protocol.link import LinkStats
from eyes_of_gui.protocol.messages import (
    Attitude,
    FlowReport,
    FlowValid,
    Status,
    StatusFlags,
    StereoFrame,
)

logger = logging.getLogger(__name__)

DEFAULT_DISPLAY_RATE_HZ = 60.0
"""Most ticks per second; also the fastest rate frames are drawn."""
READOUT_PERIOD_S = 0.1
"""Numbers and plots are redrawn 10 times a second (frames and arrows as they come): faster
numbers are unreadable, and every repaint of the window costs the same whatever changed."""
FLOW_WAIT_S = 0.010
"""How long a new frame may wait for its FLOW report, so image and arrows change in one repaint
(the emulator's follows 2-3 ms after the frame); a later report gets a refresh of its own."""
FIGURES_PERIOD_S = 0.5


@dataclass
class DisplayMetrics:
    """What the display has done, for the readout, tests and the benchmark."""

    frames_shown: int = 0
    last_frame_id: int | None = None
    last_display_delay_s: float | None = None
    max_display_delay_s: float = 0.0
    last_latency_s: float | None = None
    frames_overwritten: int = 0
    ticks: int = 0
    figures: int = 0
    """Times the rates, latency and link figures were worked out (and stale values greyed)."""


class DisplayController(QObject):
    """Owns the display timer and the per-tick update of the widgets it is given."""

    frame_shown = Signal(object)
    """The frame id just drawn (an int up to 2**32 - 1: wider than a Qt int)."""
    snapshot_ready = Signal(object)
    """A ``DisplaySnapshot`` at the end of every tick, for the panels that read it."""
    _data_ready = Signal()

    def __init__(
        self,
        *,
        store: TelemetryStore,
        left: FrameView,
        right: FrameView,
        readout: ReadoutPanel,
        plots: LivePlots,
        link_stats: Callable[[], LinkStats | None],
        drops_mark: Callable[[], int] = lambda: 0,
        rate_hz: float = DEFAULT_DISPLAY_RATE_HZ,
        parent: QObject | None = None,
        clock_s: Callable[[], float] = time.monotonic,
    ) -> None:
        """``clock_s`` is the host's monotonic clock (s): the store's receive times are on it.
        ``drops_mark``: sequence gaps that are not the device's drops (a replay's jumps)."""
        super().__init__(parent)
        self._clock_s = clock_s
        self.store = store
        self.left, self.right = left, right
        self.readout, self.plots = readout, plots
        self._link_stats = link_stats
        self._drops_mark = drops_mark
        self.metrics = DisplayMetrics()
        self.clock = DeviceClock()
        self._rx_meter = RateMeter()
        self._display_meter = RateMeter()
        self.fresh = Freshness()
        """The STATUS and when each stream last came: what is stale (``model/freshness``)."""
        self._last_frame: StereoFrame | None = None
        self._latency_due = False
        """A frame was shown since the latency was last written."""
        self._vectors_shown = False
        self._figures_due_s = 0.0
        self._readout_due_s = 0.0
        self._pending_flow: FlowReport | None = None
        self._pending_attitude: Attitude | None = None
        self._pending_status: Status | None = None
        self._pending_squal: tuple[int, int] | None = None
        self._bytes_mark: tuple[float, int] | None = None
        self._min_interval_s = 1.0 / min(rate_hz, DEFAULT_DISPLAY_RATE_HZ)
        self._last_tick_s = 0.0
        self._last_frame_wall_s: float | None = None
        """Wall-clock time the frame on screen was shown, for "stale: last frame at"."""
        self._running = False
        self.timer = QTimer(self)
        self.timer.setObjectName("displayTimer")
        self.timer.setSingleShot(True)
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(self._on_timer)
        self._data_ready.connect(self._on_data_ready)

    def start(self) -> None:
        self._running = True
        self.store.wake = self._data_ready.emit
        self.timer.start(0)

    def stop(self) -> None:
        self._running = False
        self.store.wake = None
        self.timer.stop()

    @property
    def running(self) -> bool:
        return self._running

    def _on_timer(self) -> None:
        self.tick()
        if self._running:
            self.timer.start(round(READOUT_PERIOD_S * 1000))

    def _on_data_ready(self) -> None:
        """Something to show: tick as soon as the rate limit allows."""
        if not self._running:
            return
        wait_s = self._last_tick_s + self._min_interval_s - self._clock_s()
        if self.store.frame_awaits_flow:
            wait_s = max(wait_s, FLOW_WAIT_S)
        wait_ms = max(0, int(wait_s * 1000) + 1) if wait_s > 0 else 0
        if not self.timer.isActive() or self.timer.remainingTime() > wait_ms:
            self.timer.start(wait_ms)

    def reset(self, *, live: bool = True) -> None:
        """A new source (a device, a reconnection, a recording: ``live`` False): nothing of the
        previous one is shown again; the device clock, rates and latency start again."""
        self.clock.reset()
        self._rx_meter.reset()
        self._display_meter.reset()
        self.fresh.reset(live=live)
        self._last_frame = None
        self._last_frame_wall_s = None
        self._pending_flow = self._pending_attitude = None
        self._pending_status = self._pending_squal = None
        self._bytes_mark = None
        self._latency_due = False
        m = self.metrics
        m.last_frame_id = m.last_display_delay_s = m.last_latency_s = None

    def link_ended(self, *_: object) -> None:
        """The link closed or was lost: every value it gave is greyed at once (and what it had
        delivered but was not shown yet is shown greyed), the arrows go, the rates drop to
        zero."""
        self.fresh.link_open = False
        self._rx_meter.reset()
        self._display_meter.reset()
        if self._vectors_shown:
            self._clear_vectors()
        self._show_figures(self._clock_s())

    def restart_clock(self) -> None:
        """Device times stopped following the host's (a replay paused, sped up or jumped):
        align them afresh, so the latency is not off by the pause."""
        self.clock.reset()

    def forget_flow(self) -> None:
        """The source jumped (a replay seek or step back): the flow numbers and arrows wait
        for those of the frame jumped to (none, if it has no FLOW report)."""
        self._pending_flow = None
        self.readout.clear_groups(("flow",))
        if self._vectors_shown:
            self._clear_vectors()

    @property
    def status(self) -> Status | None:
        return self.fresh.status

    @property
    def last_frame(self) -> StereoFrame | None:
        """The frame on screen (None before the first one, and once a new source cleared it)."""
        return self._last_frame

    def tick(self, force: bool = False) -> None:
        """One display refresh (the timer's slot); ``force`` skips the rate limits."""
        drained = self.store.drain()
        now_s = self._clock_s()
        self._last_tick_s = now_s
        self.metrics.ticks += 1
        if drained.status is not None:
            self._show_status(drained.status)
        if drained.frame is not None:
            self._show_frame(drained)
            self.fresh.frame_s = now_s
            self._last_frame_wall_s = time.time()
        if drained.frames_received:
            self._rx_meter.add(now_s, drained.frames_received)
        self.metrics.frames_overwritten += drained.frames_overwritten
        if drained.flows:
            for timed in drained.flows[-4:]:
                self.clock.observe(timed.report.t_us, timed.t_rx_s)
            self._show_flow(drained.flows[-1].report)
            self.fresh.flow_s = now_s
            self.plots.add_flows([f.report for f in drained.flows])
        elif (
            self._vectors_shown
            and self.fresh.flow_s is not None
            and now_s - self.fresh.flow_s > FLOW_STALE_S
        ):
            self._clear_vectors()
        if drained.attitudes:
            self.fresh.attitude_s = now_s
            self._pending_attitude = drained.attitudes[-1]
            self.plots.add_attitudes(drained.attitudes)
        # Numbers and plots change in a frame's tick (at most 10 times a second), so they belong
        # to the frame shown and the window repaints once for all; a frame's numbers held back
        # by that limit, or its late FLOW report, on the next tick; without frames, on the timer.
        frames_stopped = (self.fresh.frame_s is None
                          or now_s - self.fresh.frame_s > FRAMES_STOPPED_S)
        frame_numbers_wait = self._pending_squal is not None or self._pending_flow is not None
        if force or (now_s >= self._readout_due_s
                     and (drained.frame is not None or frames_stopped or frame_numbers_wait)):
            self._readout_due_s = now_s + READOUT_PERIOD_S
            self._write_readout()
            self._show_stale(self.stale_groups(now_s))
            self.plots.refresh(now_s, force=force)
        if force or now_s >= self._figures_due_s:
            self._figures_due_s = now_s + FIGURES_PERIOD_S
            self._show_figures(now_s)
        self.snapshot_ready.emit(DisplaySnapshot(
            now_s=now_s, frame=self._last_frame, new_frame=drained.frame is not None,
            flows=tuple(f.report for f in drained.flows), attitudes=tuple(drained.attitudes),
            status=self.fresh.status, status_new=drained.status is not None,
            stale=frozenset(self.stale_groups(now_s)),
            link_open=self.fresh.link_open))

    # -- pieces --------------------------------------------------------------------------------

    def _write_readout(self) -> None:
        if self._pending_flow is not None:
            self.readout.show_flow(self._pending_flow)
        if self._pending_attitude is not None:
            self.readout.show_attitude(self._pending_attitude)
        if self._pending_status is not None:
            self.readout.show_status(self._pending_status)
        if self._pending_squal is not None:
            self.readout.show_squal(*self._pending_squal)
        self._pending_flow = self._pending_attitude = None
        self._pending_status = self._pending_squal = None

    def _show_status(self, status: Status) -> None:
        self.fresh.status = status
        self._pending_status = status
        if not status.flags & StatusFlags.FLOW_ON and self._vectors_shown:
            self._clear_vectors()

    def _show_frame(self, drained: Drained) -> None:
        timed = drained.frame
        assert timed is not None
        frame = timed.frame
        self.left.show_frame(frame.left.pixels)
        self.right.show_frame(frame.right.pixels)
        self._pending_squal = (frame.left.squal, frame.right.squal)
        self._last_frame = frame
        self.clock.observe(frame.t_end_us, timed.t_rx_s)
        shown_s = self._clock_s()
        delay_s = shown_s - timed.t_rx_s
        start_s = self.clock.to_host_s(frame.t_start_us)
        m = self.metrics
        m.frames_shown += 1
        m.last_frame_id = frame.frame_id
        m.last_display_delay_s = delay_s
        m.max_display_delay_s = max(m.max_display_delay_s, delay_s)
        m.last_latency_s = None if start_s is None else shown_s - start_s
        self._latency_due = True
        self._display_meter.add(shown_s)
        self.frame_shown.emit(frame.frame_id)

    def _flow_on(self, report: FlowReport) -> bool:
        status = self.fresh.status
        if status is not None:
            return bool(status.flags & StatusFlags.FLOW_ON)
        return bool(report.valid_flags & FlowValid.REFERENCE_SET)

    def _show_flow(self, report: FlowReport) -> None:
        self._pending_flow = report
        if not self._flow_on(report):
            if self._vectors_shown:
                self._clear_vectors()
            return
        frame = self._last_frame
        for view, bit, dx, dy, sensor in (
            (self.left, FlowValid.LEFT_VALID, report.left_dx, report.left_dy,
             frame.left if frame is not None else None),
            (self.right, FlowValid.RIGHT_VALID, report.right_dx, report.right_dy,
             frame.right if frame is not None else None),
        ):
            if report.valid_flags & bit:
                view.show_flow(dx, dy)
            else:
                view.show_flow_invalid(invalid_reason(report.valid_flags, sensor))
            view.show_correction(report.correction_dx, report.correction_dy)
        self._vectors_shown = True

    def _clear_vectors(self) -> None:
        self.left.clear_vectors()
        self.right.clear_vectors()
        self._vectors_shown = False

    def _show_figures(self, now_s: float) -> None:
        """Rates, latency and link figures; then grey what is no longer true."""
        self.metrics.figures += 1
        self.readout.show_rates(
            self.fresh.device_fps(), self._rx_meter.rate(now_s), self._display_meter.rate(now_s)
        )
        if self._latency_due:
            self._latency_due = False
            self.readout.show_latency(self.metrics.last_latency_s,
                                      self.metrics.last_display_delay_s)
        stats = self._link_stats() if self.fresh.link_open else None
        if stats is not None:
            self._show_link(stats, now_s)
        self._show_stale(self.stale_groups(now_s))

    def _show_stale(self, stale: set[str]) -> None:
        """Grey the readout's stale groups; dim the frames once frames are stale."""
        self.readout.set_stale(stale)
        since = None
        if "frame" in stale and self._last_frame_wall_s is not None:
            since = time.strftime("%H:%M:%S", time.localtime(self._last_frame_wall_s))
        self.left.set_stale(since)
        self.right.set_stale(since)

    def _show_link(self, stats: LinkStats, now_s: float) -> None:
        decoder = stats.decoder
        bytes_per_s = 0.0
        if self._bytes_mark is not None:
            t0, b0 = self._bytes_mark
            if now_s > t0 and decoder.bytes >= b0:
                bytes_per_s = (decoder.bytes - b0) / (now_s - t0)
        self._bytes_mark = (now_s, decoder.bytes)
        self.readout.show_link(link_figures(decoder, bytes_per_s, self._drops_mark()))

    def stale_groups(self, now_s: float) -> set[str]:
        """The readout groups whose values are no longer true (``Freshness.stale_groups``)."""
        return self.fresh.stale_groups(now_s)


def link_figures(decoder: DecoderStats, bytes_per_s: float, drops_mark: int = 0) -> LinkFigures:
    """The readout's link field. Drops are the device's messages that never arrived intact (the
    sequence gaps, less ``drops_mark``: those a replay's jump made): a message broken on the wire
    is one drop whatever broke it (its CRC error or framing error is counted as well), and junk
    bytes between messages are no drop at all."""
    return LinkFigures(bytes_per_s=bytes_per_s, messages=decoder.frames,
                       crc_errors=decoder.crc_errors,
                       drops=max(decoder.seq_gaps - drops_mark, 0))
