"""``eyes-of-export`` (``python -m eyes_of_gui.recording``): a recording to CSV or NPZ, or its
flow recomputed and compared.

    eyes-of-export run.eofrec --to csv [--out DIR] [--force]
    eyes-of-export run.eofrec --to npz [--out FILE.npz] [--compress] [--force]
    eyes-of-export run.eofrec --info
    eyes-of-export run.eofrec --analyse [--method refined|fixed] [--dref 2] [--reference previous]
                              [--rows 40] [--out comparison.csv]

Exit status: 0 done (notes about a cut-off or damaged recording go to stderr), 1 the file is
not a readable recording, 2 bad arguments, 3 the output could not be written.

``--force`` replaces only an earlier output of ours of the same kind (``recording.exporting``);
anything else at ``--out``, and the recording itself, is refused in one line (exit 3).

Runs on the main thread of its own process; the work is in the modules of this package.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from eyes_of_gui import __version__
from eyes_of_gui.recording.container import RecordingFormatError, RecordingReader
from eyes_of_gui.recording.decode import MessageStream
from eyes_of_gui.recording.export_csv import export_csv
from eyes_of_gui.recording.export_npz import export_npz
from eyes_of_gui.recording.exporting import ExportError, check_out, default_out, write_output
from eyes_of_gui.recording.flow_comparison import (
    ANALYSIS_CSV,
    ANALYSIS_METHODS,
    REFERENCES,
    analyse,
)

EXIT_OK = 0
EXIT_BAD_RECORDING = 1
EXIT_USAGE = 2
EXIT_OUTPUT = 3


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="eyes-of-export",
        description="Export an Eyes OF recording to CSV or NPZ, or compare its flow with the "
        "flow recomputed on the PC.",
        epilog="Exit status: 0 done, 1 not a readable recording, 2 bad arguments, "
        "3 output not written.",
    )
    parser.add_argument("recording", type=Path, help="a file written by File > Record or --record")
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--to", choices=("csv", "npz"), help="export format")
    action.add_argument("--analyse", "--analyze", action="store_true",
                        help="recompute the flow from the recorded frames and compare")
    action.add_argument("--info", action="store_true",
                        help="print the header and a count of what the recording holds")
    parser.add_argument("--out",
                        help="output: a folder for csv (default <name>_csv), a file for npz "
                        "(default <name>.npz), a CSV of every row for --analyse")
    parser.add_argument("--force", action="store_true",
                        help="replace an earlier export (or --analyse CSV) of ours at --out; "
                        "anything else there, and the recording itself, is never replaced")
    parser.add_argument("--compress", action="store_true", help="deflate the NPZ arrays")
    parser.add_argument("--method", default="paper", choices=ANALYSIS_METHODS,
                        help="flow algorithm for --analyse: paper or refined (float), fixed "
                        "(the paper's method in the device's integer arithmetic); default paper")
    parser.add_argument("--dref", type=int, default=1,
                        help="reference displacement in px for --analyse (default 1)")
    parser.add_argument("--reference", default="fixed", choices=REFERENCES,
                        help="the frame each report's flow is measured from: fixed (the frame "
                        "taken as reference, like the firmware; default) or previous")
    parser.add_argument("--rows", type=int, default=20,
                        help="rows of the --analyse table to print (0: all)")
    parser.add_argument("-q", "--quiet", action="store_true", help="only errors")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return parser


def main(argv: list[str] | None = None) -> int:
    options = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.ERROR if options.quiet else logging.WARNING,
        format="eyes-of-export: %(message)s",
    )
    if options.out == "":
        sys.stderr.write("eyes-of-export: --out is empty; name a file or folder\n")
        return EXIT_USAGE
    options.out = Path(options.out) if options.out is not None else None
    try:
        reader = RecordingReader(options.recording)
    except RecordingFormatError as exc:
        sys.stderr.write(f"eyes-of-export: {exc}\n")
        return EXIT_BAD_RECORDING
    except OSError as exc:
        sys.stderr.write(f"eyes-of-export: cannot read {options.recording}: {exc.strerror}\n")
        return EXIT_BAD_RECORDING
    if options.info:
        return _info(reader)
    if options.analyse:
        return _analyse(reader, options)
    return _export(reader, options)


def _export(reader: RecordingReader, options: argparse.Namespace) -> int:
    try:
        if options.to == "csv":
            summary = export_csv(reader, options.out, overwrite=options.force)
        else:
            summary = export_npz(reader, options.out, overwrite=options.force,
                                 compress=options.compress)
    except (ExportError, OSError) as exc:
        target = options.out or default_out(reader.path, "_csv" if options.to == "csv" else ".npz")
        return _output_failed(exc, target)
    first, *notes = summary.describe().splitlines()
    if not options.quiet:
        sys.stdout.write(first + "\n")
    for note in notes:
        sys.stderr.write(f"eyes-of-export: {note}\n")
    return EXIT_OK


def _analyse(reader: RecordingReader, options: argparse.Namespace) -> int:
    if options.dref < 1:
        sys.stderr.write("eyes-of-export: --dref must be at least 1\n")
        return EXIT_USAGE
    if options.out is not None:
        try:  # before the analysis, which takes a while
            check_out(options.out, reader.path, ANALYSIS_CSV, overwrite=options.force)
        except ExportError as exc:
            return _output_failed(exc, options.out)
    try:
        result = analyse(reader, method=options.method, dref=options.dref,
                         reference=options.reference)
    except ValueError as exc:
        sys.stderr.write(f"eyes-of-export: {exc}\n")
        return EXIT_USAGE
    rows = None if options.rows == 0 else options.rows
    sys.stdout.write(result.table_text(rows) + "\n\n" + result.summary_text() + "\n")
    if reader.truncated:
        sys.stderr.write("eyes-of-export: note: the recording was cut off; analysed up to the "
                         "cut\n")
    if options.out is not None:
        try:
            write_output(options.out, reader.path, ANALYSIS_CSV, result.write_csv,
                         overwrite=options.force)
        except (ExportError, OSError) as exc:
            return _output_failed(exc, options.out)
    return EXIT_OK


def _output_failed(exc: ExportError | OSError, target: object) -> int:
    """Say in one line why ``target`` was not written (a refusal says it all; a write error is
    named with the output, not the workspace it was built in) and return ``EXIT_OUTPUT``."""
    if isinstance(exc, OSError):
        sys.stderr.write(f"eyes-of-export: cannot write {target}: {exc.strerror or exc}\n")
    else:
        sys.stderr.write(f"eyes-of-export: {exc}\n")
    return EXIT_OUTPUT


def _info(reader: RecordingReader) -> int:
    header = reader.header
    stream = MessageStream(reader)
    counts: dict[str, int] = {}
    last_ns = 0
    for item in stream:
        name = type(item.message).__name__
        counts[name] = counts.get(name, 0) + 1
        last_ns = item.t_ns
    lines = [
        f"{reader.path}: recording format {reader.format_version[0]}."
        f"{reader.format_version[1]}, {reader.size_bytes} bytes",
        f"  started {header.start_time or 'unknown'} on {header.port or 'unknown port'} "
        f"(eyes-of-gui {header.app_version or '?'}, protocol {header.protocol_version or '?'})",
        f"  {last_ns / 1e9:.1f} s of traffic: "
        + (", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "no messages"),
    ]
    if header.handshake:
        lines.append(f"  device: {header.handshake.get('device_name')} firmware "
                     f"{header.handshake.get('firmware_version')}")
    sys.stdout.write("\n".join(lines) + "\n")
    if stream.report.truncated:
        sys.stderr.write("eyes-of-export: note: the recording was cut off (the last "
                         f"{stream.report.truncated_bytes} bytes are an incomplete record)\n")
    if stream.report.corrupt_records:
        sys.stderr.write(f"eyes-of-export: note: {stream.report.corrupt_records} damaged "
                         "region(s) skipped\n")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
