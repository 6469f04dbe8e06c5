"""Commands sent one after the other, each once the previous one was answered (GUI thread).

The emulator demo (Start, Start flow, Tracking on) and the resume after a reconnect
(``resume``) need their commands in order: the device refuses SET_REFERENCE before START. Each
is sent when the previous one's ``CommandResult`` arrives, whatever it says, so one NAK doesn't
stall the rest.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from eyes_of_gui.protocol.messages import Command, SetReference, SetTracking, Start

DEMO_COMMANDS = (Start(), SetReference(), SetTracking(True))


class CommandQueue:
    """Sends queued commands through ``send``, one per answered predecessor."""

    def __init__(self, send: Callable[[Command], None]) -> None:
        self._send = send
        self._queue: list[Command] = []
        self._pending: Command | None = None

    @property
    def busy(self) -> bool:
        return self._pending is not None or bool(self._queue)

    def run(self, commands: list[Command] | tuple[Command, ...]) -> None:
        """Replace whatever was queued with ``commands`` and send the first."""
        self._queue = list(commands)
        self._pending = None
        self._next()

    def clear(self) -> None:
        self._queue = []
        self._pending = None

    def finished(self, result: Any) -> bool:
        """Feed every command result; True when it was the queue's own (the next is sent)."""
        if self._pending is None or result.command is not self._pending:
            return False
        self._next()
        return True

    def _next(self) -> None:
        if not self._queue:
            self._pending = None
            return
        self._pending = self._queue.pop(0)
        self._send(self._pending)

