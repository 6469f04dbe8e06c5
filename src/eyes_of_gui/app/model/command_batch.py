"""Many commands to one device, a few in flight at a time (no Qt; GUI thread).

The link allows 8 commands unanswered; a panel that reads or writes a whole parameter list
keeps to ``limit`` of them so the buttons' commands still go out at once. ``finished`` is fed
every command result; a result is the batch's when its command is one it sent (the same
object), and the next waiting command goes out then. After ``cancel`` the commands still
unanswered stay ``owned`` until their results come, which ``finished`` then swallows.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from eyes_of_gui.protocol.messages import Command

DEFAULT_LIMIT = 4


class CommandBatch:
    """Sends queued commands through ``send``, at most ``limit`` unanswered."""

    def __init__(self, send: Callable[[Command], None], limit: int = DEFAULT_LIMIT) -> None:
        self._send = send
        self._limit = limit
        self._waiting: deque[Command] = deque()
        self._in_flight: list[Command] = []
        self._cancelled: list[Command] = []

    @property
    def idle(self) -> bool:
        return not self._waiting and not self._in_flight

    def add(self, commands: Iterable[Command]) -> None:
        """Queue ``commands`` after those waiting; send as many as the limit allows."""
        self._waiting.extend(commands)
        self._fill()

    def cancel(self) -> None:
        """Send nothing more; the results of what was sent are no longer the batch's."""
        self._waiting.clear()
        self._cancelled += self._in_flight
        self._in_flight = []

    def owns(self, command: Any) -> bool:
        """Whether ``command`` was sent by the batch and is unanswered (cancelled or not)."""
        return any(command is sent for sent in (*self._in_flight, *self._cancelled))

    def finished(self, result: Any) -> bool:
        """Feed every command result; True when it answers one of the batch's commands (not
        one cancelled: that one is forgotten)."""
        for i, sent in enumerate(self._cancelled):
            if sent is result.command:
                del self._cancelled[i]
                return False
        for i, sent in enumerate(self._in_flight):
            if sent is result.command:
                del self._in_flight[i]
                self._fill()
                return True
        return False

    def _fill(self) -> None:
        while self._waiting and len(self._in_flight) < self._limit:
            command = self._waiting.popleft()
            self._in_flight.append(command)
            self._send(command)
