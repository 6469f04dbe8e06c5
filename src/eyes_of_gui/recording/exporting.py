"""What every export does: one streaming pass from a recording to a sink, and its summary.

Outputs are written so that nothing of the user's is lost, whatever goes wrong:

- ``check_out`` says whether ``out`` may be written: a new name in an existing folder, or (with
  ``overwrite``) an earlier output of ours of the same kind, recognised by what we wrote into it
  (``OutputKind.not_ours``); never the recording being read, a folder holding it, or anything
  else. A refusal is an ``ExportError`` with a one-line reason.
- ``write_output`` builds the output in a workspace folder it creates itself beside ``out``
  (``.eyes-of-export-*.partial``), then publishes it: an earlier output is renamed aside into
  the workspace, the new one is renamed into place, and only then is the workspace deleted with
  the old output in it. A failure at any point (a full disk, a cancel) deletes the workspace
  and nothing else, and an earlier output is back in its place.

A sink receives ``(table name, row)`` pairs (``tables.TableRouter``) and builds one export at
the path it is given. ``ExportSummary`` says what was written and what the recording was like
(cut off, damaged records, dropped frames).

Runs on the exporting thread (the CLI, or a GUI worker thread).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, TypeVar

from eyes_of_gui import __version__
from eyes_of_gui.recording.container import RecordingReader
from eyes_of_gui.recording.decode import MessageStream, Progress
from eyes_of_gui.recording.tables import TableRouter

logger = logging.getLogger(__name__)

WORKSPACE_PREFIX = ".eyes-of-export-"
WORKSPACE_SUFFIX = ".partial"
BUILT_NAME = "output"
"""The new output's name inside the workspace."""
DISPLACED_NAME = "replaced"
"""Where an earlier output waits inside the workspace while the new one moves in."""
WRITTEN_BY = f"eyes-of-export {__version__}"
"""The ``written_by`` field of an export's metadata: how a later export recognises it."""
LEGACY_METADATA_KEYS = frozenset({
    "recording", "format_version", "header", "rows", "truncated", "corrupt_records",
    "rx_decoder", "tx_decoder",
})
"""The metadata of exports written before ``written_by`` existed: exactly these keys."""

T = TypeVar("T")


class ExportError(RuntimeError):
    """An export that could not be written (the message says why and what to do)."""


@dataclasses.dataclass(frozen=True)
class OutputKind:
    """One kind of output of ours: its format name, its name in messages, how to recognise it."""

    name: str
    """``csv``, ``npz``, ``analysis``: the ``export_format`` written into the metadata."""
    noun: str
    """As in "is not an earlier <noun>"."""
    not_ours: Callable[[Path], str | None]
    """Why an existing path is not an output of this kind written by us; None when it is one."""


class Sink(Protocol):
    """Builds one export at the path it was made with: rows in, ``finish`` or ``abort`` once."""

    def add(self, table: str, row: tuple[Any, ...]) -> None: ...

    def finish(self, metadata: dict[str, Any]) -> None: ...

    def abort(self) -> None:
        """Close what is open; never raises (the export is already failing)."""


@dataclasses.dataclass(frozen=True)
class ExportSummary:
    """What an export wrote (``rows`` per table) and what the recording was like."""

    out: Path
    rows: dict[str, int]
    truncated: bool
    corrupt_records: int
    rx_decoder: dict[str, int]
    tx_decoder: dict[str, int]

    def describe(self) -> str:
        """A few lines for a terminal or a status bar."""
        counts = ", ".join(f"{n} {name}" for name, n in self.rows.items() if n)
        lines = [f"wrote {self.out}: {counts or 'no rows'}"]
        if self.truncated:
            lines.append("note: the recording was cut off; everything up to the cut was exported")
        if self.corrupt_records:
            lines.append(f"note: {self.corrupt_records} damaged region(s) in the recording were "
                         "skipped")
        dropped = sum(self.rx_decoder.get(k, 0) for k in (
            "crc_errors", "framing_errors", "oversize", "unknown_types", "bad_payloads"))
        if dropped:
            lines.append(f"note: {dropped} device frame(s) did not decode (as live)")
        return "\n".join(lines)


def open_recording(recording: str | os.PathLike[str] | RecordingReader) -> RecordingReader:
    return recording if isinstance(recording, RecordingReader) else RecordingReader(recording)


def default_out(recording_path: Path, suffix: str) -> Path:
    """``run.eofrec`` -> ``run.npz`` or ``run_csv`` beside it."""
    return recording_path.with_name(recording_path.stem + suffix)


def check_out(
    out: Path, recording: str | os.PathLike[str], kind: OutputKind, *, overwrite: bool
) -> Path:
    """The real path to write ``out`` at, once writing there loses nothing; else ExportError."""
    real = _real_path(out)
    _refuse_the_recording(out, real, Path(recording))
    if not real.name:
        raise ExportError(f"{out} is the root folder; choose another output")
    if os.path.lexists(real):
        _refuse_unless_replaceable(out, real, kind, overwrite=overwrite)
    elif not real.parent.is_dir():
        raise ExportError(f"cannot write {out}: the folder {out.parent} does not exist")
    return real


def _real_path(out: Path) -> Path:
    """``out`` with every link followed; refuses a link to nothing and a loop of links."""
    try:
        real = out.resolve()
    except (OSError, RuntimeError) as exc:
        raise ExportError(f"cannot follow the links in {out}: {exc}") from exc
    if out.is_symlink() and not real.exists():
        raise ExportError(f"{out} is a link to {real}, which does not exist; choose another "
                          "output")
    return real


def _refuse_the_recording(out: Path, real: Path, recording: Path) -> None:
    """Refuse an output that is the recording being read, or a folder holding it."""
    source = recording.resolve()
    if _same_file(real, source):
        raise ExportError(f"{out} is the recording being exported; choose another output")
    if real.is_dir() and any(_same_file(real, folder) for folder in source.parents):
        raise ExportError(f"{out} holds the recording being exported; choose another output")


def _same_file(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return a.samefile(b)
    except OSError:
        return False


def _refuse_unless_replaceable(out: Path, real: Path, kind: OutputKind, *,
                               overwrite: bool) -> None:
    """Refuse an existing ``real`` unless it is an earlier output of ours and ``overwrite``."""
    reason = kind.not_ours(real)
    if reason is not None:
        raise ExportError(f"{out} is not an earlier {kind.noun} ({reason}); it was left as it "
                          "is: choose another output")
    if not overwrite:
        raise ExportError(f"{out} already exists (an earlier {kind.noun}); choose another "
                          "--out or pass --force to replace it")


def write_output(
    out: Path,
    recording: str | os.PathLike[str],
    kind: OutputKind,
    write: Callable[[Path], T],
    *,
    overwrite: bool,
) -> T:
    """Check ``out``, build it with ``write(path)`` in a fresh workspace, publish it; see above.

    Returns what ``write`` returned. ``write`` may raise (a full disk, a cancel): then the
    folder is left as it was.
    """
    real = check_out(out, recording, kind, overwrite=overwrite)
    workspace = Path(tempfile.mkdtemp(prefix=WORKSPACE_PREFIX, suffix=WORKSPACE_SUFFIX,
                                      dir=real.parent))
    published = False
    try:
        result = write(workspace / BUILT_NAME)
        _publish(workspace, out, real, kind, overwrite=overwrite)
        published = True
    finally:
        _discard(workspace, keep_displaced=not published)
    return result


def _publish(workspace: Path, out: Path, real: Path, kind: OutputKind, *,
             overwrite: bool) -> None:
    """Move the built output to ``real``; an earlier one is moved aside, and back on failure."""
    built = workspace / BUILT_NAME
    if not os.path.lexists(real):
        built.rename(real)
        return
    # Checked again: the export took a while, and the user may have put something there.
    _refuse_unless_replaceable(out, real, kind, overwrite=overwrite)
    displaced = workspace / DISPLACED_NAME
    real.rename(displaced)
    try:
        built.rename(real)
    except BaseException:
        _put_back(displaced, real)
        raise


def _put_back(displaced: Path, real: Path) -> None:
    """Return the earlier output to its place after the new one failed to move in."""
    try:
        displaced.rename(real)
    except OSError as exc:
        raise ExportError(f"the earlier output could not be put back in {real} "
                          f"({exc.strerror}); it is kept in {displaced}") from exc


def _discard(workspace: Path, *, keep_displaced: bool) -> None:
    """Delete the workspace, unless it holds an earlier output that must be kept."""
    if keep_displaced and os.path.lexists(workspace / DISPLACED_NAME):
        logger.error("the earlier output is kept in %s", workspace / DISPLACED_NAME)
        return
    try:
        shutil.rmtree(workspace)
    except OSError as exc:
        logger.warning("could not remove the export's workspace %s: %s", workspace, exc)


def run_export(
    reader: RecordingReader,
    out: Path,
    kind: OutputKind,
    make_sink: Callable[[Path], Sink],
    *,
    overwrite: bool,
    progress: Progress | None = None,
) -> ExportSummary:
    """Stream every row of ``reader`` into a sink and publish it at ``out`` (``write_output``).

    ``progress`` (fraction read, 0..1) may raise to cancel: the folder is left as it was.
    """
    summary = write_output(
        out, reader.path, kind,
        lambda path: _stream_rows(reader, out, kind, make_sink(path), progress),
        overwrite=overwrite,
    )
    logger.info("%s", summary.describe())
    return summary


def _stream_rows(reader: RecordingReader, out: Path, kind: OutputKind, sink: Sink,
                 progress: Progress | None) -> ExportSummary:
    """Every row of ``reader`` into ``sink``, then its metadata; the sink is aborted on failure."""
    stream = MessageStream(reader, progress=progress)
    router = TableRouter(stream)
    try:
        add = sink.add
        for table, row in router.rows():
            add(table, row)
        summary = ExportSummary(
            out=out,
            rows=dict(router.counts),
            truncated=stream.report.truncated,
            corrupt_records=stream.report.corrupt_records,
            rx_decoder=stream.rx_stats.as_dict(),
            tx_decoder=stream.tx_stats.as_dict(),
        )
        sink.finish(metadata(reader, summary, kind.name))
    except BaseException:
        sink.abort()
        raise
    return summary


def metadata(reader: RecordingReader, summary: ExportSummary,
             export_format: str) -> dict[str, Any]:
    """The recording's header and the export's counts, as written beside the tables."""
    return {
        "written_by": WRITTEN_BY,
        "export_format": export_format,
        "recording": str(reader.path),
        "format_version": list(reader.format_version),
        "header": reader.header.to_json_dict(),
        "rows": summary.rows,
        "truncated": summary.truncated,
        "corrupt_records": summary.corrupt_records,
        "rx_decoder": summary.rx_decoder,
        "tx_decoder": summary.tx_decoder,
    }


def metadata_not_ours(value: object, export_format: str) -> str | None:
    """Why ``value`` (an export's parsed metadata) is not ours for that format; None if it is."""
    if not isinstance(value, dict):
        return "its metadata is not ours"
    written_by = value.get("written_by")
    if written_by is None:
        if value.keys() == LEGACY_METADATA_KEYS:
            return None
        return "its metadata was not written by eyes-of-export"
    if not str(written_by).startswith("eyes-of-export "):
        return f"its metadata was written by {written_by}"
    if value.get("export_format") != export_format:
        return f"its metadata is of a {value.get('export_format')} export"
    return None


def listed(names: list[str]) -> str:
    """``a.txt`` or ``a.txt and 3 more``: a few names for a one-line message."""
    return names[0] if len(names) == 1 else f"{names[0]} and {len(names) - 1} more"
