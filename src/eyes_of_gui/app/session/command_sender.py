"""Hands commands to the link on a thread of their own, ``eyes-of-send`` (never the GUI thread).

``Link.send`` writes the frame on the calling thread: quick on a healthy port, but a wedged USB
adapter can hold a write for the link's write timeout, and the in-process emulator advances its
model inside ``write``. A single worker keeps the commands in the order they were asked for;
their outcome still arrives as the bridge's ``command_finished`` signal.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from eyes_of_gui.protocol.messages import Command

logger = logging.getLogger(__name__)

SEND_THREAD_PREFIX = "eyes-of-send"


class CommandSender:
    """Calls ``send(command)`` on the sender thread, in submission order."""

    def __init__(self, send: Callable[[Command], Any]) -> None:
        self._send = send
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix=SEND_THREAD_PREFIX)
        self._closed = False

    def submit(self, command: Command) -> None:
        if self._closed:
            return
        self._executor.submit(self._run, command)

    def _run(self, command: Command) -> None:
        try:
            self._send(command)
        except Exception:
            logger.exception("sending %s failed", type(command).__name__)

    def shutdown(self) -> None:
        """Finish what was submitted (each send returns at once once the link is closed)."""
        self._closed = True
        self._executor.shutdown(wait=True)
