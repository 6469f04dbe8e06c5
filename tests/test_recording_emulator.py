"""A recorded emulator session: replay, export and analysis agree with what the live link saw."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from eyes_of_gui.protocol.link import Link
from eyes_of_gui.protocol.messages import FlowReport, Message, SetReference, StereoFrame
from eyes_of_gui.protocol.transports import open_transport
from eyes_of_gui.recording import (
    MAX_SPEED,
    MessageStream,
    Recorder,
    RecordingReader,
    RecordingTransport,
    replay_url,
)
from eyes_of_gui.recording.export_npz import export_npz, load_npz
from eyes_of_gui.recording.flow_comparison import analyse

EMULATOR = "emulator://?seed=2&timing=paper&speed=max"
REPORTS = 12


class Collector:
    """Messages from the link's reader thread; ``done`` once enough FLOW reports (or messages)."""

    def __init__(self, reports: int | None = None, total: int | None = None) -> None:
        self.messages: list[Message] = []
        self._reports_wanted = reports
        self._reports = 0
        self._total = total
        self.done = threading.Event()

    def __call__(self, message: Message) -> None:
        self.messages.append(message)
        self._reports += isinstance(message, FlowReport)
        if (self._reports_wanted is not None and self._reports >= self._reports_wanted) or (
            self._total is not None and len(self.messages) >= self._total
        ):
            self.done.set()


@pytest.fixture(scope="module")
def live_session(tmp_path_factory):
    path = tmp_path_factory.mktemp("emulator") / "live.eofrec"
    tap = RecordingTransport(open_transport(EMULATOR))
    recorder = Recorder(tap)
    recorder.start(path, port=EMULATOR)
    live = Collector(reports=REPORTS)
    link = Link(tap, on_message=live)
    try:
        recorder.note_handshake(link.open())
        assert link.request(SetReference()).ok
        assert live.done.wait(60), "the emulator did not report flow in time"
    finally:
        link.close()
    summary = recorder.stop()
    assert summary is not None and summary.error is None
    return path, live.messages


def test_replay_yields_exactly_the_live_messages(live_session):
    path, live = live_session
    replayed = Collector(total=len(live))
    port = open_transport(replay_url(path, speed=MAX_SPEED))
    link = Link(port, on_message=replayed, handshake=False)
    link.open()
    try:
        assert replayed.done.wait(30)
    finally:
        link.close()
    assert replayed.messages[: len(live)] == live


def test_decoded_recording_is_the_live_stream(live_session):
    path, live = live_session
    stream = MessageStream(RecordingReader(path))
    recorded = [m.message for m in stream if m.from_device]
    assert recorded[: len(live)] == live
    assert stream.hello_reply is not None and stream.hello_reply in live


def test_fixed_point_analysis_reproduces_the_emulated_firmware(live_session):
    path, _ = live_session
    result = analyse(path, method="fixed")
    ok = result.columns["status"] == "ok"
    assert ok.sum() >= REPORTS - 1
    assert result.validity_disagreements == 0
    for stats in result.stats:
        assert stats.count > 0 and stats.max_abs_px == 0.0, stats
    float_paper = analyse(path)
    assert all(s.max_abs_px < 0.05 for s in float_paper.stats)


def test_npz_frames_are_the_live_frames(tmp_path, live_session):
    path, live = live_session
    data = load_npz(export_npz(path, tmp_path / "live.npz").out)
    frames = [m for m in live if isinstance(m, StereoFrame)]
    n = len(frames)
    assert np.array_equal(data["frames/left"][:n], np.stack([f.left.pixels for f in frames]))
    assert data["frames/frame_id"][:n].tolist() == [f.frame_id for f in frames]
    reports = [m for m in live if isinstance(m, FlowReport)]
    assert data["flow/fused_dx_px"][: len(reports)].tolist() == [r.fused_dx for r in reports]
