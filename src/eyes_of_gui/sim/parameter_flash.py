"""The parameter flash's medium: the parameters and PID gains PARAM_STORAGE STORE keeps.

The STM32 keeps them in its last flash page; the emulator keeps them in memory, or in a JSON
file given by the ``flash`` option so that they survive the emulator too. The file is written
whole and atomically (a temporary file, then a rename); an existing file that is not one of
ours is refused at start, never overwritten. Runs on the emulator core's thread.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import NamedTuple

FORMAT = "eyes-of-emulator-flash"
FORMAT_VERSION = 1


class StorageError(ValueError):
    """The flash could not be read or written (NAK STORAGE_ERROR); the message says why."""


class StoredSettings(NamedTuple):
    """What one STORE wrote: parameter values by id, and (kp, ki, kd) steps per axis."""

    params: dict[int, int]
    pids: tuple[tuple[int, int, int], ...]


class ParameterFlash:
    """One stored set of settings, or none (a blank flash)."""

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self._path = Path(path) if path is not None else None
        self._stored: StoredSettings | None = None
        if self._path is not None and self._path.exists():
            self._stored = _read(self._path)

    @property
    def stored(self) -> StoredSettings | None:
        return self._stored

    def store(self, settings: StoredSettings) -> None:
        """Keep ``settings`` (and write the file, if there is one); ``StorageError`` if not."""
        if self._path is not None:
            _write(self._path, settings)
        self._stored = settings


def _read(path: Path) -> StoredSettings:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("format") != FORMAT or data.get("version") != FORMAT_VERSION:
            raise ValueError("not an emulator flash file")
        params = {int(k): int(v) for k, v in data["params"].items()}
        pids = tuple((int(p[0]), int(p[1]), int(p[2])) for p in data["pids"])
    except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
        raise StorageError(f"flash file {path}: {exc}; give a new file name or one the "
                           "emulator wrote") from None
    return StoredSettings(params, pids)


def _write(path: Path, settings: StoredSettings) -> None:
    text = json.dumps({"format": FORMAT, "version": FORMAT_VERSION,
                       "params": {str(k): v for k, v in sorted(settings.params.items())},
                       "pids": [list(p) for p in settings.pids]}, indent=1)
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as file:
                file.write(text + "\n")
            Path(temporary).replace(path)
        except BaseException:
            Path(temporary).unlink()
            raise
    except OSError as exc:
        raise StorageError(f"flash file {path}: {exc.strerror or exc}") from None
