"""How the link's reader takes bytes from a pyserial transport, whatever its ``in_waiting`` says.

pyserial's transports disagree about ``in_waiting``: a serial port (FIONREAD on a tty,
ClearCommError on Windows), ``loop://`` and ``rfc2217://`` count the bytes waiting, but
``socket://`` says 0 or 1 (whether the socket is readable). What they all get right is whether
it is zero. So ``read_available`` blocks (up to the port's read timeout) for the first bytes, at
most ``in_waiting`` of them (one byte after a quiet line), and while ``in_waiting`` is non-zero
afterwards drains the rest without waiting, in one of two ways:

- ``drain_by_count``, for the transports known to count (``COUNTING_TRANSPORTS``):
  ``read(in_waiting)`` while that is non-zero. Changing an rfc2217 port's timeout renegotiates
  the line settings with the server (a 50 ms sleep at least), and a tty's costs a lock and a
  settings read (about 11 us each way);
- ``drain_at_zero_timeout``, for every other transport (``socket://``, ours, any other): the
  timeout is set to 0 for the moment and ``read(READ_CHUNK)`` repeated until a read returns less
  than it asked for, which needs no count at all.

Runs on the link's reader thread (``drain_for`` on the thread that opens the link).
"""

from __future__ import annotations

from collections.abc import Callable

import serial
import serial.rfc2217
from serial.urlhandler import protocol_loop

READ_CHUNK = 4096
MAX_DRAIN_CHUNKS = 16
"""A drain stops after this many full chunks (64 KiB), so that a stream faster than the reader
still hands on what it decoded and checks its command deadlines between reads."""

COUNTING_TRANSPORTS: tuple[type[serial.SerialBase], ...] = (
    serial.Serial, serial.rfc2217.Serial, protocol_loop.Serial,
)
"""pyserial transports whose ``in_waiting`` is the number of bytes waiting (``serial.Serial``
is the platform's serial port class, which ``spy://`` extends)."""

Drain = Callable[[serial.SerialBase], bytes]
"""Takes, without waiting, what has already arrived on a transport."""


def read_available(transport: serial.SerialBase, drain: Drain) -> bytes:
    """The bytes that have arrived, waiting up to the transport's read timeout for the first.

    ``in_waiting`` sizes the first read (all of it at once on a port that counts); when it is
    still non-zero after that read, ``drain`` takes the rest, so a transport that says 1 for
    "some" (``socket://``) loses nothing. Empty when nothing came within the timeout.
    """
    first = transport.read(transport.in_waiting or 1)
    if not first or not transport.in_waiting:
        return first
    return first + drain(transport)


def drain_at_zero_timeout(transport: serial.SerialBase) -> bytes:
    """What has already arrived, read with the timeout set to 0 for the moment (then restored).

    Right for any transport, however it answers ``in_waiting``.
    """
    timeout_s = transport.timeout
    transport.timeout = 0
    try:
        return _read_full_chunks(transport)
    finally:
        transport.timeout = timeout_s


def drain_by_count(transport: serial.SerialBase) -> bytes:
    """What has already arrived, read ``in_waiting`` bytes at a time while that is non-zero.

    Only for ``COUNTING_TRANSPORTS``: elsewhere a count too small would leave bytes behind.
    """
    chunks: list[bytes] = []
    for _ in range(MAX_DRAIN_CHUNKS):
        waiting = transport.in_waiting
        if not waiting:
            break
        chunks.append(transport.read(min(waiting, READ_CHUNK)))
    return b"".join(chunks)


def drain_for(transport: serial.SerialBase) -> Drain:
    """The drain that suits ``transport`` (the port itself, before any tap is put over it)."""
    if isinstance(transport, COUNTING_TRANSPORTS):
        return drain_by_count
    return drain_at_zero_timeout


def _read_full_chunks(transport: serial.SerialBase) -> bytes:
    """``read(READ_CHUNK)`` until a read returns less (at most ``MAX_DRAIN_CHUNKS`` reads); the
    transport's timeout is 0, so no read waits."""
    chunks: list[bytes] = []
    for _ in range(MAX_DRAIN_CHUNKS):
        chunk = transport.read(READ_CHUNK)
        if chunk:
            chunks.append(chunk)
        if len(chunk) < READ_CHUNK:
            break
    return b"".join(chunks)
