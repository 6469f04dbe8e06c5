"""The numbers a replay shows with a frame, read from the recording (no Qt; any thread).

A player that seeks or steps delivers the frame and stops there, before its FLOW report, which
follows it in the stream; paused, that report never comes, and the readout would keep the
numbers of wherever the replay was before. ``FrameNumbers.at`` reads, through the message
index, the frame's own FLOW report and the newest STATUS and ATTITUDE received before the
frame, so the window shows the recording's numbers at the new position
(``TelemetryStore.after_frame``). A few small reads per call.
"""

from __future__ import annotations

import logging

import numpy as np

from eyes_of_gui.protocol.framing import ABSOLUTE_MAX_PAYLOAD, StreamDecoder
from eyes_of_gui.protocol.messages import FlowReport, Message, MessageType
from eyes_of_gui.recording import RecordingFormatError, RecordingReader
from eyes_of_gui.recording.index import ReplayIndex
from eyes_of_gui.recording.segments import iter_segments

logger = logging.getLogger(__name__)


class FrameNumbers:
    """Looks up, for a frame of an indexed recording, the messages whose numbers go with it."""

    def __init__(self, reader: RecordingReader, index: ReplayIndex) -> None:
        self._reader = reader
        self._index = index
        types = index.type_id
        self._frame_rows = index.frame_rows
        self._status_rows = np.flatnonzero(types == MessageType.STATUS)
        self._attitude_rows = np.flatnonzero(types == MessageType.ATTITUDE)
        self._flow_rows = np.flatnonzero(types == MessageType.FLOW)

    def at(self, frame_row: int) -> list[Message]:
        """The newest STATUS and ATTITUDE before the frame at index row ``frame_row``, then its
        FLOW report (each only if the recording has one there and it can be read)."""
        found = [self._message_at(row) for row in (
            _last_before(self._status_rows, frame_row),
            _last_before(self._attitude_rows, frame_row),
        ) if row is not None]
        flow = self._flow_of(frame_row)
        if flow is not None:
            found.append(flow)
        return [message for message in found if message is not None]

    def _flow_of(self, frame_row: int) -> FlowReport | None:
        """The FLOW report of that frame: the first between it and the next frame."""
        after = int(np.searchsorted(self._flow_rows, frame_row, side="right"))
        if after == self._flow_rows.shape[0]:
            return None
        row = int(self._flow_rows[after])
        next_frame = int(np.searchsorted(self._frame_rows, frame_row, side="right"))
        if next_frame < self._frame_rows.shape[0] and row > self._frame_rows[next_frame]:
            return None
        report = self._message_at(row)
        frame_id = int(self._index.frame_id[frame_row])
        if isinstance(report, FlowReport) and report.frame_id == frame_id:
            return report
        return None

    def _message_at(self, row: int) -> Message | None:
        """Decode the one message that starts the segment of index row ``row``."""
        segments = iter_segments(self._reader, self._index.location(row))
        try:
            segment = next(segments, None)
        except (OSError, RecordingFormatError) as exc:
            logger.debug("cannot read row %d of %s: %s", row, self._reader.path, exc)
            return None
        finally:
            segments.close()
        if segment is None:
            return None
        decoder = StreamDecoder(ABSOLUTE_MAX_PAYLOAD, track_seq=False)
        decoder.feed(b"\x00")  # the segment starts at a frame boundary: in sync
        decoded = decoder.feed(segment.data)
        return decoded[0].message if decoded else None


def _last_before(rows: np.ndarray, row: int) -> int | None:
    """The last of the sorted ``rows`` before ``row``, or None."""
    at = int(np.searchsorted(rows, row)) - 1
    return int(rows[at]) if at >= 0 else None
