"""Counts, times and durations in the words a message shows (no Qt; any thread)."""

from __future__ import annotations

from datetime import datetime


def counted(count: int, noun: str, plural: str | None = None) -> str:
    """``"1 value"``, ``"3 values"`` (``plural`` for a noun that does not take an s)."""
    return f"{count} {noun if count == 1 else plural or noun + 's'}"


def local_time(iso: str) -> str:
    """An ISO 8601 timestamp as the local date and time to the second
    (``2026-12-25 14:02:31``); text that is no timestamp comes back as it is."""
    try:
        moment = datetime.fromisoformat(iso)
    except ValueError:
        return iso
    if moment.tzinfo is not None:
        moment = moment.astimezone()
    return f"{moment:%Y-%m-%d %H:%M:%S}"


def duration(seconds: float) -> str:
    """``"8.4 s"``, ``"2 min 05 s"``, ``"1 h 02 min"``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    whole = round(seconds)
    if whole < 3600:
        return f"{whole // 60} min {whole % 60:02d} s"
    return f"{whole // 3600} h {whole % 3600 // 60:02d} min"
