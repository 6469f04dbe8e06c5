"""What the display shows after one of its ticks, for the panels that read it (no Qt).

The display timer (``session/display.py``) drains the telemetry store once per tick and
publishes one ``DisplaySnapshot``: the frame on screen and whether it is new, the messages that
came since the last tick, the device's STATUS, which readout groups are stale, and whether the
link is open. A panel that reads it (``reads=SNAPSHOT`` in the window's panel registry) gets it
in ``show_snapshot`` on the GUI thread, after the built-in widgets were updated.
"""

from __future__ import annotations

from dataclasses import dataclass

from eyes_of_gui.protocol.messages import Attitude, FlowReport, Status, StereoFrame


@dataclass(frozen=True)
class DisplaySnapshot:
    """One display tick's state (times on the host's monotonic clock, s)."""

    now_s: float
    frame: StereoFrame | None
    """The frame on screen (None before the first, and once a new source cleared it)."""
    new_frame: bool
    """``frame`` was drawn in this tick."""
    flows: tuple[FlowReport, ...]
    attitudes: tuple[Attitude, ...]
    """The FLOW reports and ATTITUDE samples that came since the previous tick, oldest first."""
    status: Status | None
    """The device's newest STATUS."""
    status_new: bool
    """``status`` came in this tick (a panel that mirrors it follows new ones only, not a
    button the user just toggled)."""
    stale: frozenset[str]
    """The readout groups whose values are no longer true (``views.readout.FIELD_GROUPS``)."""
    link_open: bool
