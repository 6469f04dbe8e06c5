"""A disk that fills up: files opened for writing fail with ENOSPC after a number of bytes in all.

``SmallDisk.install(monkeypatch)`` replaces ``io.open`` (which ``open``, ``Path.open`` and
``zipfile`` call) so that every file opened for writing goes through a raw layer counting the
bytes that reach it; the write that would pass ``capacity`` writes what fits and raises
``OSError(ENOSPC)``, as a full disk does, at the moment the buffers are flushed. With
``capacity=None`` nothing fails and ``writes`` records ``(path, bytes)`` of every raw write,
to choose where a second run's disk should fill up.
"""

from __future__ import annotations

import errno
import io
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

_real_open = io.open


class _FillingRaw(io.RawIOBase):
    """A raw file whose writes are counted against the disk's capacity."""

    def __init__(self, raw: io.FileIO, disk: SmallDisk) -> None:
        super().__init__()
        self._raw = raw
        self._disk = disk
        self.name = raw.name
        self.mode = raw.mode

    def readable(self) -> bool:
        return self._raw.readable()

    def writable(self) -> bool:
        return self._raw.writable()

    def seekable(self) -> bool:
        return self._raw.seekable()

    def readinto(self, buffer: Any) -> int:
        return self._raw.readinto(buffer)

    def write(self, data: Any) -> int:
        size = len(memoryview(data).cast("B"))
        room = self._disk.room()
        if room is not None and size > room:
            if room:
                self._raw.write(memoryview(data).cast("B")[:room])
                self._disk.used += room
            self._disk.failures.append(Path(self.name))
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.name))
        written = self._raw.write(data)
        self._disk.used += written
        self._disk.writes.append((Path(self.name), written))
        return written

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        return self._raw.seek(offset, whence)

    def tell(self) -> int:
        return self._raw.tell()

    def truncate(self, size: int | None = None) -> int:
        return self._raw.truncate(size)

    def fileno(self) -> int:
        return self._raw.fileno()

    def close(self) -> None:
        if not self.closed:
            self._raw.close()
        super().close()


class SmallDisk:
    """Counts the bytes written through ``io.open``; fails once ``capacity`` is reached."""

    def __init__(self, capacity: int | None = None) -> None:
        self.capacity = capacity
        self.used = 0
        self.writes: list[tuple[Path, int]] = []
        self.failures: list[Path] = []

    def room(self) -> int | None:
        return None if self.capacity is None else max(0, self.capacity - self.used)

    def install(self, monkeypatch: Any) -> None:
        monkeypatch.setattr(io, "open", self.open)

    def bytes_before(self, wanted: Callable[[Path], bool]) -> int:
        """Bytes written before the first write to a file ``wanted`` says yes to."""
        total = 0
        for path, size in self.writes:
            if wanted(path):
                return total
            total += size
        raise AssertionError("no write matched")

    def open(  # noqa: PLR0917 (io.open's signature: pathlib passes six of them by position)
        self, file: Any, mode: str = "r", buffering: int = -1, encoding: str | None = None,
        errors: str | None = None, newline: str | None = None, closefd: bool = True,
        opener: Any = None,
    ) -> Any:
        """``io.open``; a file opened for writing counts its bytes against the capacity."""
        if not set(mode) & set("wax+"):
            return _real_open(file, mode, buffering, encoding, errors, newline, closefd, opener)
        raw_mode = mode.replace("b", "").replace("t", "")
        raw = _FillingRaw(io.FileIO(file, raw_mode, closefd, opener=opener), self)
        buffered: io.BufferedIOBase = (io.BufferedRandom(raw) if "+" in mode
                                       else io.BufferedWriter(raw))
        if "b" in mode:
            return buffered
        return io.TextIOWrapper(buffered, encoding, errors, newline)
