"""The app's plain-Python parts: ring buffer, step fit, telemetry, verdicts, start target."""

from __future__ import annotations

import threading
from functools import partial

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyes_of_gui.app.model.command_status import (
    command_name,
    describe_result,
    technical_result,
)
from eyes_of_gui.app.model.telemetry import DeviceClock, RateMeter, TelemetryStore
from eyes_of_gui.app.plots.ring_buffer import RingBuffer
from eyes_of_gui.app.session.command_queue import CommandQueue
from eyes_of_gui.app.session.display import link_figures
from eyes_of_gui.app.session.resume import resume_commands
from eyes_of_gui.app.startup import choose_start_target
from eyes_of_gui.app.views.flow_verdict import invalid_reason
from eyes_of_gui.protocol.framing import DecoderStats
from eyes_of_gui.protocol.link import CommandResult
from eyes_of_gui.protocol.messages import (
    Ack,
    Attitude,
    FlowReport,
    FlowValid,
    Move,
    NakCode,
    SensorFlags,
    SensorFrame,
    SetReference,
    SetTracking,
    Start,
    Status,
    StatusFlags,
)
from eyes_of_gui.protocol.ports import PortInfo
from eyes_of_gui.step_fit import fit_first_order
from message_factories import stereo_frame


def _flow(frame_id: int) -> FlowReport:
    return FlowReport(frame_id, frame_id * 1000, 1, 2, 3, 4, 5, 6, 7, 15, 8, 9, 10, 11)


def _attitude(t_us: int) -> Attitude:
    return Attitude(t_us, 1.0, 0.0, 0.0, 0.0, 100, 200, 300, (1, 2, 3), (4, 5, 6))


@settings(max_examples=60, deadline=None)
@given(
    capacity=st.integers(1, 40),
    chunks=st.lists(st.integers(0, 60), max_size=12),
)
def test_ring_buffer_keeps_the_last_rows_in_order(capacity, chunks):
    ring = RingBuffer(capacity, 2)
    written = []
    counter = 0
    for n in chunks:
        rows = np.array([[counter + i, -(counter + i)] for i in range(n)], dtype=float)
        counter += n
        written.extend(rows.tolist())
        ring.extend(rows.reshape(-1, 2))
    expected = written[-capacity:] if written else []
    assert ring.view().tolist() == expected
    assert len(ring) == len(expected)
    last = ring.last()
    assert (last is None) == (not expected)
    if expected:
        assert last.tolist() == expected[-1]


def test_ring_buffer_since_selects_by_sorted_column():
    ring = RingBuffer(5, 2)
    ring.extend(np.array([[t, t * 10] for t in range(8)], dtype=float))
    assert ring.since(0, 5.0)[:, 0].tolist() == [5.0, 6.0, 7.0]
    assert ring.since(0, 100.0).shape == (0, 2)


@settings(max_examples=80, deadline=None)
@given(capacity=st.integers(1, 30), written=st.integers(0, 90),
       threshold=st.floats(-5.0, 100.0))
def test_ring_buffer_since_equals_filtering_the_whole_view(capacity, written, threshold):
    """Wherever the wrap-around falls, ``since`` is the view's rows from ``threshold`` on."""
    ring = RingBuffer(capacity, 2)
    ring.extend(np.array([[t, -t] for t in range(written)], dtype=float).reshape(-1, 2))
    view = ring.view()
    expected = view[view[:, 0] >= threshold]
    assert np.array_equal(ring.since(0, threshold), expected)


def test_ring_buffer_rejects_empty_shapes():
    with pytest.raises(ValueError):
        RingBuffer(0, 1)


@pytest.mark.parametrize("tau_s", [0.05, 0.154, 0.6])
def test_step_fit_recovers_time_constant(tau_s):
    rng = np.random.default_rng(3)
    t = np.arange(-0.2, 2.0, 0.01)
    y = 1.5 + 5.0 * (1 - np.exp(-np.clip(t, 0, None) / tau_s)) + rng.normal(0, 0.02, t.size)
    fit = fit_first_order(t, y, 0.0)
    assert fit is not None
    assert fit.tau_s == pytest.approx(tau_s, rel=0.05)
    assert fit.amplitude == pytest.approx(5.0, rel=0.02)
    assert fit.y0 == pytest.approx(1.5, abs=0.05)


def test_step_fit_finds_the_start_when_asked():
    t = np.arange(-0.2, 1.5, 0.01)
    y = -3.0 * (1 - np.exp(-np.clip(t - 0.04, 0, None) / 0.15))
    fit = fit_first_order(t, y, 0.0, t0_search_s=(0.05, 0.1))
    assert fit is not None
    assert fit.t0_s == pytest.approx(0.04, abs=0.01)
    assert fit.tau_s == pytest.approx(0.15, rel=0.05)
    assert fit.amplitude < 0


def test_step_fit_refuses_flat_or_short_records():
    t = np.arange(0.0, 1.0, 0.01)
    assert fit_first_order(t, np.zeros_like(t), 0.0) is None
    assert fit_first_order(t[:3], np.arange(3.0), 0.0) is None
    with pytest.raises(ValueError):
        fit_first_order(t, t[:-1], 0.0)


def test_step_fit_with_the_known_level_reads_a_critically_damped_response_right():
    """Critically damped: a free start level shortens tau; the measured one keeps the 63 % time."""
    omega = 1.0 / 0.08
    t = np.arange(-0.2, 1.5, 0.01)
    after = np.clip(t, 0.0, None)
    y = 2.0 + 5.0 * (1.0 - (1.0 + omega * after) * np.exp(-omega * after))
    held = fit_first_order(t, y, 0.0, y0=2.0)
    free = fit_first_order(t, y, 0.0)
    assert held.y0 == 2.0
    assert free.tau_s < held.tau_s
    rise_63_s = float(t[np.argmax(y - 2.0 >= 0.632 * 5.0)])
    assert held.tau_s == pytest.approx(rise_63_s, rel=0.2)


def test_store_keeps_newest_frame_and_counts_overwrites():
    store = TelemetryStore()
    for i in range(5):
        store.put(stereo_frame(i))
    store.put(_flow(4))
    store.put(_attitude(10))
    store.put(Status(1, 1, 1, 0, 5, 0, 0, 211_300))
    store.put(Ack(1, 3))
    drained = store.drain()
    assert drained.frame is not None and drained.frame.frame.frame_id == 4
    assert drained.frames_received == 5
    assert drained.frames_overwritten == 4
    assert [f.report.frame_id for f in drained.flows] == [4]
    assert [a.t_us for a in drained.attitudes] == [10]
    assert drained.status is not None and drained.status.frame_period_us == 211_300
    empty = store.drain()
    assert empty.frame is None and not empty.flows and empty.status is None
    assert store.total_frames == 5


def test_store_is_bounded_and_counts_overflow():
    store = TelemetryStore(depth=10)
    for t in range(25):
        store.put(_attitude(t))
    drained = store.drain()
    assert [a.t_us for a in drained.attitudes] == list(range(15, 25))
    assert drained.telemetry_overflow == 15


def test_store_clear_drops_what_came_before_the_frame_sought():
    store = TelemetryStore()
    store.put(stereo_frame(3))
    store.put(_attitude(10))
    store.clear(until_frame_id=7)
    assert store.drain().frame is None
    arriving = (
        _flow(3), stereo_frame(4), _attitude(11), stereo_frame(7), _flow(7), stereo_frame(8)
    )
    for message in arriving:
        store.put(message)
    drained = store.drain()
    assert drained.frame is not None and drained.frame.frame.frame_id == 8
    assert drained.frames_received == 2
    assert [f.report.frame_id for f in drained.flows] == [7]
    assert not drained.attitudes
    assert store.discarded == 3
    store.clear(until_frame_id=9)
    store.clear()
    store.put(stereo_frame(5))
    assert store.drain().frame is not None, "a plain clear ends the wait"


def test_store_put_from_another_thread_loses_nothing():
    store = TelemetryStore(depth=100_000)
    n = 5000

    def produce():
        for t in range(n):
            store.put(_attitude(t))

    thread = threading.Thread(target=produce, name="eyes-of-test-producer")
    thread.start()
    seen = []
    while thread.is_alive():
        seen.extend(a.t_us for a in store.drain().attitudes)
    thread.join()
    seen.extend(a.t_us for a in store.drain().attitudes)
    assert seen == list(range(n))


def test_device_clock_uses_the_least_delayed_sample():
    clock = DeviceClock(window=4)
    assert clock.to_host_s(0) is None
    clock.observe(1_000_000, 101.05)
    clock.observe(2_000_000, 102.01)
    clock.observe(3_000_000, 103.2)
    assert clock.to_host_s(4_000_000) == pytest.approx(104.01)


def test_rate_meter_counts_events_per_second():
    meter = RateMeter(window_s=2.0)
    assert meter.rate(0.0) == 0.0
    for i in range(21):
        meter.add(i * 0.1)
    assert meter.rate(2.0) == pytest.approx(10.0, rel=0.05)
    assert meter.rate(10.0) == 0.0


def _sensor(pixels: np.ndarray, flags: int = 3) -> SensorFrame:
    return SensorFrame(pixels.astype(np.uint8), 10, int(pixels.sum()), flags)


def test_invalid_reason_names_the_cause():
    ref = FlowValid.REFERENCE_SET
    yy, xx = np.mgrid[0:18, 0:18]
    uniform = _sensor(np.full((18, 18), 30))
    stripes = _sensor(32 + 20 * np.sin(xx / 2.0))
    texture = _sensor(32 + 12 * np.sin(xx / 2.0) + 12 * np.cos(yy / 1.7))
    timed_out = _sensor(np.zeros((18, 18)), flags=SensorFlags.TIMEOUT)
    assert invalid_reason(0, texture) == "no reference frame"
    assert invalid_reason(ref, uniform) == "no gradient at the reference shift"
    assert invalid_reason(ref, stripes).startswith("aperture problem")
    assert invalid_reason(ref, timed_out) == "sensor timeout"
    assert invalid_reason(ref, texture) == "estimate rejected"
    assert invalid_reason(ref, None) == "estimate rejected"


def _port(device: str, vid: int | None, likely: bool) -> PortInfo:
    return PortInfo(device, "board", vid, 0x374B if vid else None, "SN1" if vid else None, likely)


def test_start_target_precedence():
    stlink = _port("/dev/ttyACM1", 0x0483, True)
    other = _port("/dev/ttyS0", None, False)
    start = partial(choose_start_target, port=None, emulator=False, scene=None, timing=None,
                    remembered_url=None)
    t = start(port="socket://h:1", ports=[stlink])
    assert t.url == "socket://h:1" and not t.emulator
    t = start(emulator=True, scene="light", timing="fast", ports=[stlink])
    assert t.emulator and "scene=light" in t.url and "timing=fast" in t.url and not t.fallback
    t = start(ports=[other, stlink])
    assert t.url == "/dev/ttyACM1" and not t.emulator
    t = start(remembered_url="/dev/ttyACM1", ports=[other])
    assert t.emulator and t.fallback and "no platform found" in t.reason
    assert "scene=walker" in t.url and "timing=paper" in t.url


def test_command_descriptions():
    assert command_name(Move(2, 150)) == "Move E 1.50°"
    assert command_name(SetTracking(True)) == "Tracking on"
    ack = CommandResult(Start(), "ack", None, 1, 0.012)
    nak = CommandResult(Start(), "nak", NakCode.BAD_STATE, 1, 0.01)
    lost = CommandResult(Start(), "timeout", None, 4, None)
    assert describe_result(ack) == "Start: ACK in 12 ms"
    assert describe_result(nak).startswith("Start refused: ")  # tests/test_command_words.py
    assert technical_result(nak) == "Start: NAK (BAD_STATE)"
    assert "no answer after 4 attempts" in describe_result(lost)


def test_command_queue_sends_each_after_the_previous_answer():
    sent = []
    queue = CommandQueue(sent.append)
    commands = (Start(), SetReference(), SetTracking(True))
    queue.run(commands)
    assert sent == [Start()]
    assert not queue.finished(CommandResult(Start(), "ack", None, 1, 0.001))
    assert queue.finished(CommandResult(sent[0], "nak", NakCode.BAD_STATE, 1, 0.001))
    assert sent == [Start(), SetReference()]
    queue.finished(CommandResult(sent[1], "ack", None, 1, 0.001))
    queue.finished(CommandResult(sent[2], "ack", None, 1, 0.001))
    assert sent == list(commands)
    assert not queue.busy
    queue.run(commands)
    queue.clear()
    assert not queue.finished(CommandResult(sent[-1], "ack", None, 1, 0.001))


def test_resume_commands_bring_back_what_was_on():
    on = StatusFlags.RUNNING | StatusFlags.FLOW_ON | StatusFlags.TRACKING_ON
    assert resume_commands(on, 0) == [Start(), SetReference(), SetTracking(True)]
    assert resume_commands(on, StatusFlags.RUNNING) == [SetReference(), SetTracking(True)]
    assert resume_commands(on, on) == []
    assert resume_commands(0, 0) == []


def test_link_drops_are_frames_lost_not_junk_between_frames():
    stats = DecoderStats(frames=900, crc_errors=3, framing_errors=57, seq_gaps=5)
    figures = link_figures(stats, 1234.0)
    assert (figures.messages, figures.crc_errors, figures.drops) == (900, 3, 5)
