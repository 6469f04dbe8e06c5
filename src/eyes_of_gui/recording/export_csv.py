"""Export a recording as CSV: a folder with one file per table and ``recording.json``.

Each ``<table>.csv`` has one header line of column names carrying their units (``tables.py``)
and one line per row, written as the rows come (constant memory); floats are written so they
read back bit for bit. The frames' pixels are not in CSV: export to NPZ for them.
``recording.json`` holds the recording's header and the export's counts, and says that
eyes-of-export wrote it: ``--force`` replaces only a folder holding nothing but these files
(``csv_export_not_ours``).

Runs on the exporting thread.
"""

from __future__ import annotations

import csv
import json
import logging
import os
from pathlib import Path
from typing import IO, Any

from eyes_of_gui.recording.container import RecordingReader
from eyes_of_gui.recording.decode import Progress
from eyes_of_gui.recording.exporting import (
    ExportSummary,
    OutputKind,
    default_out,
    listed,
    metadata_not_ours,
    open_recording,
    run_export,
)
from eyes_of_gui.recording.tables import TABLES

logger = logging.getLogger(__name__)

METADATA_NAME = "recording.json"
EXPORT_FILES = frozenset({*(f"{name}.csv" for name in TABLES), METADATA_NAME})
"""Every file a CSV export writes."""
MAX_METADATA_BYTES = 1 << 20


class CsvSink:
    """Writes rows into ``<directory>/<table>.csv``, every table's file with its header."""

    def __init__(self, directory: Path) -> None:
        directory.mkdir()
        self.directory = directory
        self._files: dict[str, IO[str]] = {}
        self._writers: dict[str, Any] = {}
        self._widths: dict[str, int] = {}
        try:
            for table in TABLES.values():
                self._open_table(table.name, [c.name for c in table.scalar_columns])
        except BaseException:
            self.abort()
            raise

    def _open_table(self, name: str, columns: list[str]) -> None:
        file = (self.directory / f"{name}.csv").open("w", newline="", encoding="utf-8")
        self._files[name] = file
        writer = csv.writer(file)
        writer.writerow(columns)
        self._writers[name] = writer.writerow
        self._widths[name] = len(columns)

    def add(self, table: str, row: tuple[Any, ...]) -> None:
        width = self._widths[table]
        self._writers[table](row if len(row) == width else row[:width])

    def finish(self, metadata: dict[str, Any]) -> None:
        """Close the tables (their last rows reach the disk here) and write the metadata."""
        for file in self._files.values():
            file.close()
        (self.directory / METADATA_NAME).write_text(
            json.dumps(metadata, indent=2, sort_keys=True) + "\n", encoding="utf-8"
        )

    def abort(self) -> None:
        """Close the files, ignoring errors (the caller deletes the folder)."""
        for file in self._files.values():
            try:
                file.close()
            except OSError as exc:
                logger.debug("closing %s after a failed export: %s", file.name, exc)


def csv_export_not_ours(path: Path) -> str | None:
    """Why ``path`` is not a CSV export folder written by us; None when it is one."""
    if path.is_symlink() or not path.is_dir():
        return "it is not a folder"
    try:
        entries = list(os.scandir(path))
    except OSError as exc:
        return f"it cannot be listed: {exc.strerror}"
    foreign = sorted(entry.name for entry in entries
                     if entry.name not in EXPORT_FILES or not entry.is_file(follow_symlinks=False))
    if foreign:
        return f"it holds {listed(foreign)}, which an export does not write"
    if METADATA_NAME not in {entry.name for entry in entries}:
        return f"it has no {METADATA_NAME}"
    return metadata_not_ours(_read_metadata(path / METADATA_NAME), "csv")


def _read_metadata(path: Path) -> object:
    """The parsed ``recording.json``; None when it is too big or not JSON."""
    try:
        if path.stat().st_size > MAX_METADATA_BYTES:
            return None
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


CSV_EXPORT = OutputKind("csv", "CSV export", csv_export_not_ours)


def export_csv(
    recording: str | os.PathLike[str] | RecordingReader,
    out: str | os.PathLike[str] | None = None,
    *,
    overwrite: bool = False,
    progress: Progress | None = None,
) -> ExportSummary:
    """Write the CSV folder (default: ``<recording stem>_csv`` beside it); see the module doc.

    ``overwrite`` replaces an earlier CSV export of ours, nothing else (``ExportError``).

    ``progress`` gets the fraction read (for a progress bar) and may raise to cancel.
    """
    reader = open_recording(recording)
    target = Path(out) if out is not None else default_out(reader.path, "_csv")
    return run_export(reader, target, CSV_EXPORT, CsvSink, overwrite=overwrite,
                      progress=progress)


def read_csv_table(path: str | os.PathLike[str]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of an exported table (for tests and quick looks)."""
    with Path(path).open(newline="", encoding="utf-8") as file:
        rows = list(csv.reader(file))
    return rows[0], rows[1:]
