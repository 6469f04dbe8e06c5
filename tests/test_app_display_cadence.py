"""How often the display repaints: a frame and its FLOW report in one refresh."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QTimer

from eyes_of_gui.app.model.telemetry import TelemetryStore
from eyes_of_gui.app.plots.live_plots import LivePlots
from eyes_of_gui.app.session import display as display_module
from eyes_of_gui.app.session.display import DisplayController
from eyes_of_gui.app.views.frame_view import FrameView
from eyes_of_gui.app.views.readout import ReadoutPanel
from eyes_of_gui.protocol.framing import DecoderStats
from eyes_of_gui.protocol.messages import (
    Attitude,
    FlowReport,
    Status,
    StatusFlags,
)
from message_factories import stereo_frame


def _flow(frame_id: int) -> FlowReport:
    """Left dx, dy of ``frame_id`` and ``-frame_id`` pixels (the wire counts 1/256 px)."""
    q = 256 * frame_id
    return FlowReport(frame_id, frame_id * 1000, q, -q, 3, 4, 5, 6, 7, 15, 8, 9, 10, 11)


class _Wakes:
    def __init__(self) -> None:
        self.count = 0

    def __call__(self) -> None:
        self.count += 1


def test_store_wakes_the_display_again_for_the_stored_frames_flow():
    wakes = _Wakes()
    store = TelemetryStore(wake=wakes)
    store.put(stereo_frame(1))
    assert wakes.count == 1
    assert store.frame_awaits_flow
    store.put(_flow(1))
    assert wakes.count == 2, "the frame's flow wakes the display again before any drain"
    assert not store.frame_awaits_flow
    store.put(_flow(1))
    store.put(stereo_frame(2))
    store.put(_flow(2))
    assert wakes.count == 2, "at most two wake-ups per drain, however fast the device streams"
    store.drain()
    assert not store.frame_awaits_flow, "the frame is gone: nothing waits"


class ManualClock:
    """The host's monotonic clock, at ``now_s`` until the test moves it."""

    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


@pytest.fixture
def clock():
    return ManualClock()


@pytest.fixture
def display(qtbot, clock):
    left, right = FrameView("left", "Left"), FrameView("right", "Right")
    readout, plots = ReadoutPanel(), LivePlots()
    for widget in (left, right, readout, plots):
        qtbot.addWidget(widget)
    controller = DisplayController(
        store=TelemetryStore(clock=clock), left=left, right=right, readout=readout,
        plots=plots, link_stats=lambda: None, clock_s=clock,
    )
    yield controller
    controller.stop()


def test_frame_and_its_flow_are_shown_in_one_refresh(display, qtbot, clock):
    store = display.store
    display.left.set_arrow_gain(2.0)  # both arrows within the frame, neither cut at its edge
    store.put(Status(1, 1, int(StatusFlags.FLOW_ON | StatusFlags.RUNNING), 0, 5, 0, 0, 211_300))
    store.put(stereo_frame(1))
    store.put(_flow(1))
    display.tick(force=True)
    display.start()
    qtbot.waitUntil(lambda: display.metrics.ticks >= 2, timeout=2000)

    ticks_at_frame: list[int] = []
    display.frame_shown.connect(lambda _frame_id: ticks_at_frame.append(display.metrics.ticks))
    # The last refresh long ago, so the 60 Hz limit does not hold the frame anyway.
    clock.now_s += 1.0
    with qtbot.waitSignal(display.frame_shown, timeout=2000) as blocker:
        store.put(stereo_frame(2))
        assert store.frame_awaits_flow
        # The flow arrives after the frame's wake-up has armed the display timer.
        QTimer.singleShot(1, lambda: store.put(_flow(2)))
    assert blocker.args == [2]
    gain = display.left.arrow_gain
    assert display.left.flow_arrow.isVisible()
    assert display.left.flow_arrow.vector == (2 * gain, -2 * gain)
    assert ticks_at_frame == [display.metrics.ticks], "the arrows moved in the frame's tick"

def test_the_largest_frame_id_the_wire_carries_is_shown(display, qtbot):
    """Frame ids are 32-bit unsigned: 0xFFFFFFFF does not fit a Qt (signed) int."""
    last = 0xFFFF_FFFF
    display.store.put(stereo_frame(last))
    display.store.put(FlowReport(last, 1000, 256, -256, 3, 4, 5, 6, 7, 15, 8, 9, 10, 11))
    with qtbot.waitSignal(display.frame_shown, timeout=2000) as blocker:
        display.tick(force=True)
    assert blocker.args == [last]


def test_the_link_field_counts_messages_not_image_frames(display):
    display.readout.show_link(display_module.link_figures(DecoderStats(frames=1234), 0.0))
    text = display.readout.labels["linkStatsLabel"].text()
    assert "1234 messages" in text and "frames" not in text


def test_a_frame_whose_flow_does_not_come_is_shown_anyway(display, qtbot):
    store = display.store
    store.put(stereo_frame(1))
    store.put(_flow(1))
    display.start()
    qtbot.waitUntil(lambda: display.metrics.frames_shown == 1, timeout=2000)
    store.put(stereo_frame(2))
    with qtbot.waitSignal(display.frame_shown, timeout=2000) as blocker:
        pass
    assert blocker.args == [2]


def _readout_writes(display, clock, monkeypatch) -> list[float]:
    """The times (on ``clock``) the readout is written from now on."""
    writes: list[float] = []
    real_show_attitude = display.readout.show_attitude
    monkeypatch.setattr(display.readout, "show_attitude",
                        lambda a: (writes.append(clock.now_s), real_show_attitude(a)))
    return writes


def test_numbers_change_with_each_slow_frame_and_at_10_hz_without_frames(
        display, clock, monkeypatch):
    """At the paper's 4.7 frames/s the readout changes with each frame (so its numbers are the
    frame's); when frames stop, it goes on at 10 Hz from the attitude stream."""
    writes = _readout_writes(display, clock, monkeypatch)
    store = display.store
    t_us = [0]

    def tick_at(t_s: float, frame_id: int | None = None) -> None:
        clock.now_s = 100.0 + t_s
        t_us[0] += 10_000
        store.put(Attitude(t_us[0], 1, 0, 0, 0, t_us[0] // 1000, 0, 0, (0, 0, 0), (0, 0, 0)))
        if frame_id is not None:
            store.put(stereo_frame(frame_id))
            store.put(_flow(frame_id))
        display.tick()

    period = 0.2113
    for n in range(4):  # frames at the paper's rate, attitude-only ticks in between
        tick_at(n * period, frame_id=n + 1)
        tick_at(n * period + 0.1)
    assert [t - 100.0 for t in writes] == pytest.approx([0, period, 2 * period, 3 * period]), (
        "between two frames the readout waits for the next one")
    writes.clear()
    last = 3 * period
    for k in range(1, 21):  # frames stop for 2 s; attitude goes on
        tick_at(last + k * 0.1)
    assert len([t for t in writes if t - 100.0 > last + 1.0]) >= 8, "then at 10 Hz"
