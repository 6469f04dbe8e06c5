"""The NUCLEO image the twin runs: ``firmware/build/nucleo/eyes-of-nucleo.bin``, built when needed.

``nucleo_image()`` runs ``make -C firmware -f cross.mk`` for the image (quick when nothing
changed) and returns its bytes; ``EYES_OF_NUCLEO_IMAGE`` names another ``.bin`` instead (an
older build, a board's own). Without the ARM tools it raises ``TwinUnavailableError``, a
``ValueError`` whose one line says what to install. Thread-safe.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import threading
from pathlib import Path

FIRMWARE_DIR = Path(__file__).resolve().parents[4] / "firmware"
IMAGE_PATH = FIRMWARE_DIR / "build" / "nucleo" / "eyes-of-nucleo.bin"
IMAGE_ENV = "EYES_OF_NUCLEO_IMAGE"
INSTALL_HINT = ("install the ARM tools (Debian/Ubuntu: sudo apt-get install gcc-arm-none-eabi "
                "libnewlib-arm-none-eabi make)")
BUILD_TIMEOUT_S = 300
_lock = threading.Lock()


class TwinUnavailableError(ValueError):
    """The board twin can't run here; the message says why and what to do, in one line."""


def nucleo_image() -> bytes:
    """The image's bytes, built first from ``firmware/`` when that is a source checkout."""
    override = os.environ.get(IMAGE_ENV)
    if override:
        try:
            return Path(override).read_bytes()
        except OSError as error:
            raise TwinUnavailableError(f"{IMAGE_ENV}={override}: {error.strerror}") from None
    with _lock:
        if not (FIRMWARE_DIR / "cross.mk").exists():
            raise TwinUnavailableError("the board twin needs the firmware/ sources of a source "
                                       "checkout, or " + IMAGE_ENV + " naming an image")
        if shutil.which("arm-none-eabi-gcc") is None or shutil.which("make") is None:
            raise TwinUnavailableError("the board twin builds the NUCLEO image: " + INSTALL_HINT)
        target = IMAGE_PATH.relative_to(FIRMWARE_DIR).with_suffix(".elf")
        result = subprocess.run(["make", "-s", "-C", str(FIRMWARE_DIR), "-f", "cross.mk",
                                 str(target)], capture_output=True, text=True,
                                timeout=BUILD_TIMEOUT_S, check=False)
        if result.returncode != 0:
            last = (result.stderr.strip().splitlines() or ["make failed"])[-1]
            raise TwinUnavailableError(f"building the NUCLEO image failed: {last}")
        return IMAGE_PATH.read_bytes()
