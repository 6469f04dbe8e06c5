"""The parameter flash's medium: the record PARAM_STORAGE STORE writes, kept over a reboot.

The C core writes and reads one record of bytes (its magic, version and CRC inside,
``firmware/core/src/storage.c``); the medium keeps it as it is, in memory or in the file the
``flash`` option names, so that it survives the emulator too. The file is ours or untouched:

- at start it must be a regular file (a device, a FIFO or a folder is refused without being
  opened) of ``FILE_BYTES`` bytes starting with ``MAGIC``, with at least one intact copy of the
  record; anything else raises ``StorageError`` with the reason in one line, the file as it was;
- it holds the record twice, each copy with a sequence number and a CRC-32 over the copy.
  STORE rewrites copy A, then copy B, in place: no temporary file is ever made, a symlink is
  written through, a STORE killed half-way leaves the other copy whole, and a flipped bit spoils
  one copy only (the intact one is read; a file with both spoiled is refused);
- STORE writes only the file read at start (same device, inode, size and modification time),
  or creates it when there was none, never over a file made since then: anything else is
  refused (NAK STORAGE_ERROR) and the file left alone.

Runs on the emulator core's thread.
"""

from __future__ import annotations

import logging
import os
import stat
import zlib
from pathlib import Path

logger = logging.getLogger(__name__)

MAGIC = b"EOF-PF\x00\x01"
"""The file's first bytes: an Eyes OF parameter flash, layout 1."""
COPY_BYTES = 256
"""One copy: u32 sequence, u32 record length, the record and zero padding, u32 CRC-32."""
RECORD_CAPACITY = COPY_BYTES - 12
FILE_BYTES = len(MAGIC) + 2 * COPY_BYTES

_Identity = tuple[int, int, int, int]


class StorageError(ValueError):
    """The flash could not be read or written (NAK STORAGE_ERROR); the message says why."""


class ParameterFlash:
    """One stored record, or none (a blank flash), in memory or in a file of ours."""

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self._path = Path(path) if path is not None else None
        self._stored: bytes | None = None
        self._seq = 0
        self._identity: _Identity | None = None
        if self._path is not None:
            self._target = Path(os.path.realpath(self._path))
            self._read_at_start()

    @property
    def stored(self) -> bytes | None:
        """The record last stored, or None for a blank flash."""
        return self._stored

    def store(self, record: bytes) -> None:
        """Keep ``record`` (and write the file, if there is one); ``StorageError`` if not."""
        if len(record) > RECORD_CAPACITY:
            raise StorageError(f"a record of {len(record)} bytes does not fit the flash's "
                               f"{RECORD_CAPACITY}")
        if self._path is not None:
            copy = _copy(self._seq + 1, record)
            try:
                self._write(copy)
            except OSError as exc:
                raise StorageError(self._says(exc.strerror or str(exc))) from None
        self._seq += 1
        self._stored = bytes(record)

    # ------------------------------------------------------------------ the file

    def _says(self, what: str) -> str:
        return f"flash file {self._path}: {what}"

    def _read_at_start(self) -> None:
        try:
            before = self._target.stat()
        except FileNotFoundError:
            return
        except OSError as exc:
            raise StorageError(self._says(exc.strerror or str(exc))) from None
        if not stat.S_ISREG(before.st_mode):
            raise StorageError(self._says("not a regular file (a device, a FIFO or a folder); "
                                          "give the name of a file"))
        if before.st_size != FILE_BYTES:
            raise StorageError(self._says(
                f"{before.st_size} bytes, not a flash file of the emulator ({FILE_BYTES} "
                "bytes); give a new file name or one the emulator wrote"))
        try:
            with self._target.open("rb") as file:
                data = file.read(FILE_BYTES + 1)
                self._identity = _identity(os.fstat(file.fileno()))
        except OSError as exc:
            raise StorageError(self._says(exc.strerror or str(exc))) from None
        if len(data) != FILE_BYTES or not data.startswith(MAGIC):
            raise StorageError(self._says("not a flash file of the emulator; give a new file "
                                          "name or one the emulator wrote"))
        copies = [_read_copy(data[len(MAGIC) + i * COPY_BYTES:][:COPY_BYTES]) for i in (0, 1)]
        intact = [c for c in copies if c is not None]
        if not intact:
            raise StorageError(self._says("damaged (both copies fail their checksum); give a "
                                          "new file name or remove it"))
        if len(intact) == 1:
            logger.warning("%s", self._says("one copy fails its checksum; the other is read "
                                            "and the next STORE rewrites both"))
        self._seq, self._stored = max(intact)

    def _write(self, copy: bytes) -> None:
        try:
            now = self._target.stat()
        except FileNotFoundError:
            now = None
        if now is None:
            self._identity = self._create(MAGIC + copy + copy)
            return
        if self._identity is None or _identity(now) != self._identity:
            raise StorageError(self._says(
                "made or changed by another program since the emulator started: not "
                "overwritten"))
        fd = os.open(self._target, os.O_RDWR | getattr(os, "O_NOFOLLOW", 0))
        try:
            if _identity(os.fstat(fd)) != self._identity:
                raise StorageError(self._says("replaced while being opened: not overwritten"))
            for index in (0, 1):
                os.pwrite(fd, copy, len(MAGIC) + index * COPY_BYTES)
                os.fsync(fd)
            self._identity = _identity(os.fstat(fd))
        finally:
            os.close(fd)

    def _create(self, data: bytes) -> _Identity:
        """A new file holding ``data``, never over a file that exists: an unnamed file linked
        into place once whole where the system has them (Linux), else created exclusively."""
        made = self._create_unnamed(data)
        if made is not None:
            return made
        fd = os.open(self._target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            os.write(fd, data)
            os.fsync(fd)
            return _identity(os.fstat(fd))
        finally:
            os.close(fd)

    def _create_unnamed(self, data: bytes) -> _Identity | None:
        flag = getattr(os, "O_TMPFILE", None)
        if flag is None:
            return None
        try:
            fd = os.open(self._target.parent, flag | os.O_WRONLY, 0o644)
        except OSError:
            return None
        try:
            os.write(fd, data)
            os.fsync(fd)
            try:
                os.link(f"/proc/self/fd/{fd}", self._target)
            except FileExistsError:
                raise StorageError(self._says("made by another program since the emulator "
                                              "started: not overwritten")) from None
            except OSError:
                return None
            return _identity(os.fstat(fd))
        finally:
            os.close(fd)


def _identity(st: os.stat_result) -> _Identity:
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns


def _copy(seq: int, record: bytes) -> bytes:
    body = seq.to_bytes(4, "little") + len(record).to_bytes(4, "little") + record
    body = body.ljust(COPY_BYTES - 4, b"\x00")
    return body + zlib.crc32(body).to_bytes(4, "little")


def _read_copy(copy: bytes) -> tuple[int, bytes] | None:
    """(sequence, record) of an intact copy, None for a spoiled one."""
    body, crc = copy[:-4], int.from_bytes(copy[-4:], "little")
    length = int.from_bytes(body[4:8], "little")
    if zlib.crc32(body) != crc or length > RECORD_CAPACITY:
        return None
    return int.from_bytes(body[:4], "little"), body[8:8 + length]
