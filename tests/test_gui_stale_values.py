"""Every value on screen belongs to the current device and frame, or says it does not.

Driven as a person would, against the emulator: Stop and Disconnect grey what is no longer true
(with since when); a reconnection, to another device or after an unplug, shows nothing of the
device before and a latency of the new boot; a seek or a step in a replay shows the recording's
numbers at the new position, and its drops (none) rather than the jump's sequence gap.
"""

from __future__ import annotations

import re
import threading

import pytest

import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
from eyes_of_gui.app.model.telemetry import DeviceClock
from eyes_of_gui.app.session.bridge import LinkState
from eyes_of_gui.app.views.readout import FIELD_GROUPS, NO_VALUE, format_px
from eyes_of_gui.app.window.main_window import MainWindow
from eyes_of_gui.protocol.messages import FlowReport, StatusFlags, StereoFrame
from eyes_of_gui.sim.device import binding as firmware
from gui_window import connect_to, open_window
from recorded_session import record_session

FLOWING = "emulator://?seed=21&timing=fast&fps=60&mode=flow&scene=walker"
IDLE = "emulator://?seed=22&timing=fast&fps=60&mode=idle&scene=lab"
WAIT_MS = 10_000
SINCE = re.compile(r" — stale since \d\d:\d\d:\d\d$")
PART_SINCE = re.compile(r" — frame→screen stale since \d\d:\d\d:\d\d$")
FLOW_FIELDS = FIELD_GROUPS["flow"]
GROUPED = tuple(name for names in FIELD_GROUPS.values() for name in names)


def _shows_values(qtbot, window: MainWindow, names) -> None:
    qtbot.waitUntil(lambda: all(window.readout.text(n) != NO_VALUE for n in names),
                    timeout=WAIT_MS)


def _latency_ms(window: MainWindow) -> float:
    return float(window.readout.text("latencyLabel").split()[0])


def _after_figures(qtbot, window: MainWindow, updates: int = 2) -> None:
    """Wait until the readout's figures have been worked out ``updates`` more times."""
    done = window.display.metrics.figures + updates
    qtbot.waitUntil(lambda: window.display.metrics.figures >= done, timeout=WAIT_MS)


def test_stop_greys_the_numbers_of_frames_and_flow_and_start_brings_them_back(qtbot, settings):
    window = open_window(qtbot, settings)
    connect_to(qtbot, window, FLOWING)
    _shows_values(qtbot, window, (*FLOW_FIELDS, "leftSqualLabel", "latencyLabel"))
    assert not any(window.readout.is_stale(n) for n in GROUPED)

    window.controls.stop_button.click()
    qtbot.waitUntil(lambda: window.readout.text("modeLabel") == "IDLE", timeout=WAIT_MS)
    stopped = (*FLOW_FIELDS, "leftSqualLabel", "rightSqualLabel", "latencyLabel")
    qtbot.waitUntil(lambda: all(window.readout.is_stale(n) for n in stopped), timeout=WAIT_MS)
    for name in stopped:
        # The device box's mode and counters still update: its title names what is stale.
        since = PART_SINCE if name == "latencyLabel" else SINCE
        assert since.search(window.readout.title_of(name)), window.readout.title_of(name)
        assert "Not current: last received at" in window.readout.labels[name].toolTip()
    qtbot.waitUntil(lambda: window.readout.text("deviceFpsLabel") == "— fps (rx    0.0)",
                    timeout=WAIT_MS)
    for name in ("modeLabel", "flagsLabel", "pitchLabel", "linkStatsLabel"):
        assert not window.readout.is_stale(name), name  # the device still says these
    assert window.readout.title_of("pitchLabel") == "Attitude (IMU)"

    window.controls.start_button.click()
    window.controls.reference_button.click()
    qtbot.waitUntil(lambda: not any(window.readout.is_stale(n) for n in stopped),
                    timeout=WAIT_MS)
    assert window.readout.title_of("leftDxLabel") == "Optical flow (px)"
    qtbot.waitUntil(lambda: window.readout.text("deviceFpsLabel").startswith("  60.0 fps"),
                    timeout=WAIT_MS)


def test_disconnect_greys_every_value_at_once_and_none_is_current_again(qtbot, settings):
    window = open_window(qtbot, settings)
    connect_to(qtbot, window, FLOWING)
    _shows_values(qtbot, window, GROUPED)

    window.connection.connect_button.click()  # "Disconnect"
    assert window.bridge.state is LinkState.DISCONNECTED
    assert all(window.readout.is_stale(n) for n in GROUPED)
    for name in GROUPED:
        assert SINCE.search(window.readout.title_of(name)), window.readout.title_of(name)
    assert window.readout.text("deviceFpsLabel") == "— fps (rx    0.0)"
    assert window.readout.text("displayFpsLabel") == "  0.0 fps"
    assert not window.left_view.flow_arrow.isVisible()

    _after_figures(qtbot, window, updates=1)  # what was received before is shown, greyed
    texts = {n: window.readout.text(n) for n in GROUPED}
    _after_figures(qtbot, window)
    assert all(window.readout.is_stale(n) for n in GROUPED)
    assert {n: window.readout.text(n) for n in GROUPED} == texts


def test_another_device_shows_nothing_of_the_one_before(qtbot, settings):
    """Connected to a flowing emulator, then to an idle one: no flow, frame or latency of the
    first stays (the idle one sends none), and its mode and link are its own."""
    window = open_window(qtbot, settings)
    connect_to(qtbot, window, FLOWING)
    _shows_values(qtbot, window, GROUPED)
    window.connection.connect_button.click()  # "Disconnect"
    connect_to(qtbot, window, IDLE)
    qtbot.waitUntil(lambda: window.readout.text("modeLabel") == "IDLE", timeout=WAIT_MS)
    _after_figures(qtbot, window)
    for name in (*FLOW_FIELDS, *FIELD_GROUPS["frame"]):
        assert window.readout.text(name) == NO_VALUE, name
    assert window.readout.text("deviceFpsLabel").startswith("— fps")
    assert not window.readout.is_stale("modeLabel")
    assert window.left_view.pixels is None
    messages = int(window.readout.text("linkStatsLabel").split()[2])
    assert messages < window.bridge.stats().decoder.frames + 1


def test_after_an_auto_reconnect_the_latency_is_the_new_boots(qtbot, settings):
    """The emulator is unplugged after 4 s and boots again, its clock from zero: the latency
    shown for its frames is a frame's, not the 4 s the old clock alignment would add."""
    window = open_window(qtbot, settings)
    url = ("emulator://?seed=23&timing=fast&fps=5&mode=flow&scene=walker"
           "&unplug_after=4&replug_after=0.3")
    connect_to(qtbot, window, url)
    qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= 5, timeout=WAIT_MS)
    assert _latency_ms(window) < 1000
    with qtbot.waitSignal(window.bridge.lost, timeout=WAIT_MS):
        pass
    assert all(window.readout.is_stale(n) for n in GROUPED)
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS) as again:
        pass
    assert again.args[0].reconnected
    shown = window.display.metrics.frames_shown
    qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= shown + 3, timeout=WAIT_MS)
    _after_figures(qtbot, window, updates=1)
    assert _latency_ms(window) < 1000, window.readout.text("latencyLabel")
    assert not window.readout.is_stale("latencyLabel")


def test_a_stranger_after_an_auto_reconnect_gets_a_clean_window(qtbot, settings, monkeypatch):
    """Another device answers where the lost one was: the readout, the frames and the plots
    start empty, as for a new connection."""
    window = open_window(qtbot, settings)
    url = "emulator://?seed=24&timing=fast&fps=60&mode=flow&scene=walker&unplug_after=1.5"
    connect_to(qtbot, window, url + "&replug_after=0.3")
    _shows_values(qtbot, window, FLOW_FIELDS)
    qtbot.waitUntil(lambda: len(window.plots.flow) > 0, timeout=WAIT_MS)
    monkeypatch.setattr(firmware, "FIRMWARE_VERSION", "eyes-of-emulator 9.9")
    seen: list[dict] = []
    window.bridge.connected.connect(lambda info: seen.append({
        "different": info.different_device,
        "texts": {n: window.readout.text(n) for n in GROUPED},
        "plotted": len(window.plots.flow) + len(window.plots.attitude),
        "pixels": window.left_view.pixels,
    }))
    with qtbot.waitSignal(window.bridge.connected, timeout=WAIT_MS):
        pass
    (state,) = seen
    assert state["different"] is not None
    assert state["texts"] == dict.fromkeys(GROUPED, NO_VALUE)
    assert state["plotted"] == 0
    assert state["pixels"] is None


def test_the_device_clock_starts_again_when_the_device_time_goes_back():
    clock = DeviceClock()
    for i in range(64):
        clock.observe(10_000_000 + i * 200_000, 100.0 + i * 0.2 + 0.002)
    assert clock.to_host_s(10_000_000) == pytest.approx(100.002)
    clock.observe(50_000, 120.0)  # rebooted: its clock from zero
    assert clock.to_host_s(50_000) == pytest.approx(120.0)
    clock.observe(9_000, 120.01)  # a FLOW report a little older than the frame: same clock
    assert clock.to_host_s(50_000) == pytest.approx(120.0)


# ------------------------------------------------------------------ replay

@pytest.fixture(scope="module")
def flowing_recording(tmp_path_factory):
    """An emulator session with flow from its start (no sequence gap), and its FLOW reports by
    frame id."""
    path = tmp_path_factory.mktemp("stale") / "flowing.eofrec"
    flows: dict[int, FlowReport] = {}
    frames: list[int] = []
    done = threading.Event()

    def collect(message) -> None:
        if isinstance(message, StereoFrame):
            frames.append(message.frame_id)
        elif isinstance(message, FlowReport):
            flows[message.frame_id] = message
            if len(flows) >= 300:
                done.set()

    assert record_session(path, FLOWING, collect, done).decoder.seq_gaps == 0
    return path, flows


def _replaying(qtbot, settings, path) -> MainWindow:
    window = open_window(qtbot, settings)
    assert window.replay.open(path)
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.REPLAYING, timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.replay.index is not None, timeout=WAIT_MS)
    return window


def _shows_flow_of_frame(qtbot, window: MainWindow, flows: dict[int, FlowReport]) -> int:
    """Wait until the frame shown has its own FLOW report's numbers in the readout; its id."""
    def matches() -> bool:
        frame_id = window.display.metrics.last_frame_id
        report = flows.get(frame_id)
        return report is not None and all(
            window.readout.text(f"{side}DxLabel") == format_px(getattr(report, f"{side}_dx"))
            and window.readout.text(f"{side}DyLabel") == format_px(getattr(report, f"{side}_dy"))
            for side in ("left", "right", "fused"))
    qtbot.waitUntil(matches, timeout=WAIT_MS)
    return window.display.metrics.last_frame_id


def _shows_frame_and_its_flow(qtbot, window: MainWindow, flows: dict[int, FlowReport],
                              frame_id: int) -> None:
    qtbot.waitUntil(lambda: window.display.metrics.last_frame_id == frame_id, timeout=WAIT_MS)
    assert _shows_flow_of_frame(qtbot, window, flows) == frame_id


def _drops(window: MainWindow) -> tuple[int, int]:
    """(messages, drops) as the readout's link field says."""
    words = window.readout.text("linkStatsLabel").split()
    return int(words[2]), int(words[-2])


def test_a_seek_in_a_paused_replay_shows_that_frames_numbers(qtbot, settings,
                                                             flowing_recording):
    path, flows = flowing_recording
    window = _replaying(qtbot, settings, path)
    replay = window.replay
    replay.bar.play_button.click()  # pause
    times = replay.index.frame_times_s() - replay.source.start_s
    ids = replay.index.frame_ids()
    for n in (len(times) * 3 // 4, len(times) // 4):  # forward, then back
        replay.bar.slider.setValue(round(times[n] * 1000) + 1)
        _shows_frame_and_its_flow(qtbot, window, flows, ids[n])
        assert not window.readout.is_stale("leftDxLabel")
        assert window.left_view.flow_arrow.isVisible()
    replay.bar.step_button.click()
    _shows_frame_and_its_flow(qtbot, window, flows, ids[len(times) // 4 + 1])
    replay.bar.step_back_button.click()
    _shows_frame_and_its_flow(qtbot, window, flows, ids[len(times) // 4])


def test_a_seek_in_a_playing_replay_counts_no_drops_for_the_jump(qtbot, settings,
                                                                 flowing_recording):
    path, flows = flowing_recording
    window = _replaying(qtbot, settings, path)
    replay = window.replay
    qtbot.waitUntil(lambda: window.display.metrics.frames_shown >= 10, timeout=WAIT_MS)
    times = replay.index.frame_times_s() - replay.source.start_s
    messages_before = _drops(window)[0] if window.readout.text("linkStatsLabel") != NO_VALUE \
        else 0
    replay.bar.slider.setValue(round(times[len(times) * 2 // 3] * 1000))
    _shows_flow_of_frame(qtbot, window, flows)
    qtbot.waitUntil(lambda: window.readout.text("linkStatsLabel") != NO_VALUE
                    and _drops(window)[0] > messages_before + 50, timeout=WAIT_MS)
    assert _drops(window)[1] == 0, window.readout.text("linkStatsLabel")
    assert window.bridge.stats().decoder.seq_gaps > 100  # the jump, which is no drop
    replay.bar.slider.setValue(round(times[5] * 1000))  # back: a rewind, no gap either
    _shows_flow_of_frame(qtbot, window, flows)
    assert _drops(window)[1] == 0
    assert not any(window.readout.is_stale(n) for n in FLOW_FIELDS)
    assert window.display.status is not None
    assert window.display.status.flags & StatusFlags.FLOW_ON
