"""A recorded emulator session for the replay tests: one recording, the messages seen live."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

from eyes_of_gui.protocol.link import Link, LinkStats
from eyes_of_gui.protocol.messages import SetReference
from eyes_of_gui.protocol.transports import open_transport
from eyes_of_gui.recording import Recorder, RecordingTransport


def record_session(path: Path, url: str, on_message: Callable[[object], None],
                   done: threading.Event, timeout_s: float = 30) -> LinkStats:
    """Record ``url`` into ``path`` from its first byte: handshake, SET_REFERENCE, then every
    message to ``on_message`` until it sets ``done``; the link's statistics at the end."""
    tap = RecordingTransport(open_transport(url))
    recorder = Recorder(tap)
    recorder.start(path, port=url)
    link = Link(tap, on_message=on_message)
    try:
        recorder.note_handshake(link.open())
        assert link.request(SetReference()).ok
        assert done.wait(timeout_s)
        return link.stats
    finally:
        link.close()
        recorder.stop()
