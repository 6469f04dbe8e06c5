"""Which of the numbers on screen are still true: the session's STATUS and when each stream last
came, judged against the time now (no Qt; GUI thread).

The display timer notes what arrives (``Freshness``) and asks, with each readout write and
twice a second, which readout groups are stale: every group once the link ended; frames and
flow of a device that says it stopped, flow when it says flow is off; live, also what has not
come for a while (a paused replay's numbers are those of the frame it shows, however old).
"""

from __future__ import annotations

from dataclasses import dataclass

from eyes_of_gui.protocol.messages import Status, StatusFlags

GROUPS = ("flow", "frame", "attitude", "status", "link")
"""The readout's groups of fields, by where their values come from (``views.readout``)."""
FRAMES_STOPPED_S = 1.0
"""With no frame for this long, frames are stale (and numbers change on the timer alone)."""
FLOW_STALE_S = 2.0
"""Flow older than this (no new FLOW report) is stale: the arrows are taken down."""
ATTITUDE_STALE_S = 1.0
"""Attitude angles older than this (the IMU stream is off or the link quiet) are stale."""


@dataclass
class Freshness:
    """The device's newest STATUS and when frames, flow and attitude last came (host monotonic
    s); whether the link is open, and live (a replay is not)."""

    status: Status | None = None
    frame_s: float | None = None
    flow_s: float | None = None
    attitude_s: float | None = None
    link_open: bool = True
    live: bool = True

    def reset(self, *, live: bool = True) -> None:
        """A new source: nothing has come yet."""
        self.status = None
        self.frame_s = self.flow_s = self.attitude_s = None
        self.link_open, self.live = True, live

    def stale_groups(self, now_s: float) -> set[str]:
        """The groups whose values are no longer true (see the module docstring)."""
        if not self.link_open:
            return set(GROUPS)
        stale: set[str] = set()
        status = self.status
        if status is not None and not status.flags & StatusFlags.RUNNING:
            stale |= {"frame", "flow"}
        elif status is not None and not status.flags & StatusFlags.FLOW_ON:
            stale.add("flow")
        if self.live:
            for group, last_s, limit_s in (("frame", self.frame_s, FRAMES_STOPPED_S),
                                           ("flow", self.flow_s, FLOW_STALE_S),
                                           ("attitude", self.attitude_s, ATTITUDE_STALE_S)):
                if last_s is None or now_s - last_s > limit_s:
                    stale.add(group)
        return stale

    def device_fps(self) -> float | None:
        """The frame rate the device says it runs at, while it runs (None: it doesn't)."""
        status = self.status
        if (not self.link_open or status is None or not status.frame_period_us
                or not status.flags & StatusFlags.RUNNING):
            return None
        return 1e6 / status.frame_period_us
