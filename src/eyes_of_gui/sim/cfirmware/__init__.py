"""The C firmware core (``firmware/``) in place of the Python model: ``emulator://?firmware=c``.

``firmware_class(name)`` is what ``sim.core.Emulator`` builds its firmware from: the Python
model (``sim.firmware.Firmware``) for ``"python"``, ``CFirmware`` (the C core through the host
port, ``binding``) for ``"c"``; the library, compiled when the project is installed, is
loaded on first use (``library``), and an install without it gets a one-line
``FirmwareUnavailableError`` (a ``ValueError``) saying what to do. Imports nothing of the C
side until asked for it.
"""

from __future__ import annotations

from eyes_of_gui.sim.config import FIRMWARES
from eyes_of_gui.sim.firmware import Firmware


def firmware_class(name: str) -> type:
    """The firmware class for ``name`` (one of ``FIRMWARES``)."""
    if name == "c":
        from eyes_of_gui.sim.cfirmware.binding import CFirmware  # noqa: PLC0415

        return CFirmware
    if name != "python":
        raise ValueError(f"firmware must be one of {', '.join(FIRMWARES)}, got {name!r}")
    return Firmware


__all__ = ["FIRMWARES", "firmware_class"]
