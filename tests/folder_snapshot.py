"""What a folder holds, recursively: to compare before and after what must not touch it."""

from __future__ import annotations

import os
from pathlib import Path


def snapshot(folder: Path) -> dict[str, object]:
    """Each entry under ``folder`` by relative path: its bytes, ``<folder>``, a link's target."""
    found: dict[str, object] = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = Path(root, name)
            key = str(path.relative_to(folder))
            if path.is_symlink():
                found[key] = f"-> {path.readlink()}"
            elif path.is_dir():
                found[key] = "<folder>"
            else:
                found[key] = path.read_bytes()
    return found
