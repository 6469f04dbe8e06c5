"""What the device was doing, to bring it back after an unplug (no Qt; GUI thread).

The window hands ``observe`` each STATUS it shows while connected, and ``connected`` each
(re)connection. After a reconnection to the same device, the first STATUS the device sends as
it comes back (another time stamp than the last one before the loss) gives the commands that
restore what it was doing: streaming, flow, tracking. A new or different device gets none.
"""

from __future__ import annotations

from eyes_of_gui.protocol.messages import (
    Command,
    SetReference,
    SetTracking,
    Start,
    Status,
    StatusFlags,
)


def resume_commands(before: int, now: int) -> list[Command]:
    """Commands that bring a device from STATUS flags ``now`` back to ``before``."""
    queue: list[Command] = []
    if before & StatusFlags.RUNNING and not now & StatusFlags.RUNNING:
        queue.append(Start())
    if before & StatusFlags.FLOW_ON and not now & StatusFlags.FLOW_ON:
        queue.append(SetReference())
    if before & StatusFlags.TRACKING_ON and not now & StatusFlags.TRACKING_ON:
        queue.append(SetTracking(True))
    return queue


class ResumeTracker:
    """Remembers the last STATUS flags; after a reconnection, what to send to restore them."""

    def __init__(self) -> None:
        self._last_flags: int | None = None
        self._last_t_us: int | None = None
        self._restore_flags: int | None = None
        self._lost_t_us: int | None = None

    def forget(self) -> None:
        """A connection to another port: nothing to bring back."""
        self._restore_flags = None
        self._last_flags = None

    def connected(self, *, same_device_back: bool) -> None:
        """A (re)connection; only the same device back after a loss gets its state again."""
        if same_device_back:
            self._restore_flags = self._last_flags
            self._lost_t_us = self._last_t_us
        else:
            self.forget()

    def observe(self, status: Status) -> list[Command]:
        """The newest STATUS of the connected device; the commands to resume, once."""
        commands: list[Command] = []
        if self._restore_flags is not None and status.t_us != self._lost_t_us:
            commands = resume_commands(self._restore_flags, status.flags)
            self._restore_flags = None
        self._last_flags = status.flags
        self._last_t_us = status.t_us
        return commands
