"""Recording, replay, export and offline analysis of Eyes OF sessions (no Qt).

- ``container``: the file format (docs/recording.md): ``RecordingWriter``, ``RecordingReader``.
- ``tap`` and ``recorder``: ``RecordingTransport`` wraps the port a ``Link`` reads, ``Recorder``
  starts and stops writing what crosses it (File > Record, ``--record``).
- ``decode``: ``MessageStream``, the recorded messages decoded as the link decoded them.
- ``replay`` and ``urlhandler``: ``ReplaySource`` and the ``replay://`` port for a ``Link``.
- ``tables``, ``export_csv``, ``export_npz``: streaming exports (``eyes-of-export``).
- ``flow_comparison``: the flow recomputed from recorded frames, compared with the device's.
- ``__main__``: the ``eyes-of-export`` command (``python -m eyes_of_gui.recording``).

Importing this package registers ``replay://`` with pyserial (``serial_for_url`` and
``protocol.transports.open_transport`` then open recordings).
"""

from eyes_of_gui.protocol.transports import register_url_handler_package
from eyes_of_gui.recording.container import (
    RecordingFormatError,
    RecordingHeader,
    RecordingReader,
    RecordingWriter,
    RecordKind,
    make_header,
)
from eyes_of_gui.recording.decode import MessageStream, RecordedEvent, RecordedMessage
from eyes_of_gui.recording.recorder import Recorder, RecordingSummary
from eyes_of_gui.recording.replay import MAX_SPEED, ReplaySource
from eyes_of_gui.recording.tap import RecordingTransport
from eyes_of_gui.recording.urlhandler.protocol_replay import replay_url

register_url_handler_package("eyes_of_gui.recording.urlhandler")

__all__ = [
    "MAX_SPEED",
    "MessageStream",
    "RecordKind",
    "RecordedEvent",
    "RecordedMessage",
    "Recorder",
    "RecordingFormatError",
    "RecordingHeader",
    "RecordingReader",
    "RecordingSummary",
    "RecordingTransport",
    "RecordingWriter",
    "ReplaySource",
    "make_header",
    "replay_url",
]
