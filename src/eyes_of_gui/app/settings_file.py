"""Whether a file named by ``--settings`` may be used: Qt rewrites the whole file it is given.

A settings file is ours when it is new, empty, or an INI file that this app wrote: it carries
``MARKER_KEY`` (written by every save since it was added), or it holds only the groups the app
writes (files saved before the marker). Anything else - a recording, a script, someone else's
INI file - is refused before Qt opens it, so it can't be overwritten. No Qt here; called once
on the main thread while the command line is parsed.
"""

from __future__ import annotations

import configparser
from pathlib import Path

MARKER_GROUP = "eyes_of_gui"
MARKER_KEY = f"{MARKER_GROUP}/settings_format"
"""Written into every settings file the app saves (its value: ``window_settings``' version)."""
APP_GROUPS = frozenset({"General", "window", "view", "plots", "connection", "recording",
                        MARKER_GROUP})
"""Every INI group the app writes (Qt puts keys without a group under ``General``)."""
MAX_SETTINGS_BYTES = 1 << 20
"""Far more than the app ever writes; a bigger file is not one of ours."""


def settings_file_problem(path: Path) -> str | None:
    """Why ``path`` must not be used as the app's settings file, or None when it may."""
    if not path.exists():
        if not path.parent.is_dir():
            return f"the folder {path.parent} does not exist"
        return None
    if path.is_dir():
        return f"{path} is a folder"
    try:
        size = path.stat().st_size
        if size == 0:
            return None
        if size > MAX_SETTINGS_BYTES:
            return _not_ours(path)
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        return _not_ours(path)
    except OSError as exc:
        return f"cannot read {path}: {exc.strerror or exc}"
    parser = configparser.RawConfigParser(strict=False, interpolation=None)
    try:
        parser.read_string(text)
    except configparser.Error:
        return _not_ours(path)
    groups = set(parser.sections())
    if not groups:
        return _not_ours(path)
    if parser.has_option(MARKER_GROUP, MARKER_KEY.split("/", 1)[1]) or groups <= APP_GROUPS:
        return None
    return _not_ours(path)


def _not_ours(path: Path) -> str:
    return (f"{path} is not a settings file of this app and would be overwritten; "
            "name a new file or one the app wrote")
