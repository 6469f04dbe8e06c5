"""``eyes-of-conformance PORT`` (``python -m eyes_of_gui.conformance``): check a device.

    eyes-of-conformance /dev/ttyACM0 [--baud 921600] [--keep-settings] [--only A-1,M-5]
                        [--json report.json]

PORT is anything the app opens: a device path, a pty, ``socket://host:port``,
``emulator://?...``. Prints one row per rule (id, level, outcome, rule, evidence) and a summary.
Exit status: 0 no MUST failed, 1 a MUST failed or most MUST rules were skipped (the summary says
why), 2 bad arguments, or a port that can't be opened or failed during the run (one line saying
which), 130 interrupted (Ctrl-C: the device is restored first; a second Ctrl-C skips that).
Runs on the main thread of its own process.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from eyes_of_gui import __version__
from eyes_of_gui.conformance.frames import printable
from eyes_of_gui.conformance.host import READ_TIMEOUT_S
from eyes_of_gui.conformance.report import Report
from eyes_of_gui.conformance.rules import RULE_IDS
from eyes_of_gui.conformance.runner import DEFAULT_BAUD, InterruptedRunError, run
from eyes_of_gui.protocol.errors import PortOpenError
from eyes_of_gui.protocol.transports import open_transport

PROG = "eyes-of-conformance"
EXIT_OK = 0
EXIT_MUST_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Check an Eyes OF device against every rule of docs/protocol.md a host "
        "can test. The device is stopped at the end, its parameters and PIDs set back and its "
        "mode brought back; its parameter flash is never written.",
        epilog="Exit status: 0 no MUST failed, 1 a MUST failed or most MUST rules were "
        "skipped, 2 bad arguments or the port can't be used, 130 interrupted (the device is "
        "restored first; Ctrl-C again skips that).",
    )
    parser.add_argument("port", help="device path, COM port, socket://host:port, emulator://?...")
    parser.add_argument("--baud", type=int, default=None,
                        help=f"line rate (default {DEFAULT_BAUD}, or the baud= of an "
                        "emulator:// URL); also sets the answer times A-4 allows")
    parser.add_argument("--keep-settings", action="store_true",
                        help="do not set back the parameters and PIDs read at the start")
    parser.add_argument("--only", metavar="IDS",
                        help="comma-separated rule ids to check, e.g. A-1,M-5 (default: all)")
    parser.add_argument("--json", type=Path, metavar="FILE",
                        help="also write the report as JSON to FILE")
    parser.add_argument("-v", "--verbose", action="store_true", help="log what happens")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return parser


def _only(text: str | None, parser: argparse.ArgumentParser) -> list[str] | None:
    if text is None:
        return None
    ids = [part.strip().upper() for part in text.split(",") if part.strip()]
    unknown = [i for i in ids if i not in RULE_IDS]
    if not ids or unknown:
        parser.error(f"--only: no such rule id {', '.join(unknown) or repr(text)} (ids are "
                     f"{RULE_IDS[0]} .. {RULE_IDS[-1]} as in docs/protocol.md)")
    return ids


def line_baud(port: str, baud: int | None) -> int:
    """``--baud``, else the ``baud=`` an ``emulator://`` URL gives its line, else the default."""
    if baud is not None:
        return baud
    parts = urlsplit(port)
    if parts.scheme.lower() == "emulator":
        values = parse_qs(parts.query).get("baud")
        if values and values[-1].isdigit() and int(values[-1]) > 0:
            return int(values[-1])
    return DEFAULT_BAUD


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # The device's own log lines (an in-process emulator's) are not the tester's: errors only.
    logging.basicConfig(level=logging.INFO if args.verbose else logging.ERROR,
                        format="%(name)s: %(message)s")
    only = _only(args.only, parser)
    if args.baud is not None and args.baud <= 0:
        parser.error(f"--baud must be positive, got {args.baud}")
    if args.json is not None and not args.json.parent.is_dir():
        sys.stderr.write(f"{PROG}: cannot write {args.json}: no folder {args.json.parent}\n")
        return EXIT_USAGE
    baud = line_baud(args.port, args.baud)
    try:
        port = open_transport(args.port, baud, READ_TIMEOUT_S)
    except PortOpenError as exc:
        sys.stderr.write(f"{PROG}: {exc}\n")
        return EXIT_USAGE
    try:
        report = run(port, name=args.port, baud=baud, keep_settings=args.keep_settings,
                     only=only, say=_say)
    except InterruptedRunError as exc:
        sys.stderr.write(f"{PROG}: {exc.note}\n")
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: interrupted before the device was read: nothing changed\n")
        return EXIT_INTERRUPTED
    finally:
        port.close()
    _print(report, args.port, baud)
    if args.json is not None:
        try:
            report.write_json(args.json)
        except OSError as exc:
            sys.stderr.write(f"{PROG}: cannot write {args.json}: {exc.strerror or exc}\n")
            return EXIT_USAGE
    if report.port_lost:
        sys.stderr.write(f"{PROG}: {report.notes[-1]}\n")
        return EXIT_USAGE
    return report.exit_status()


def _say(line: str) -> None:
    sys.stderr.write(f"{PROG}: {line}\n")
    sys.stderr.flush()


def _print(report: Report, port: str, baud: int) -> None:
    if report.other_major is not None:
        sys.stdout.write(f"{PROG}: {port}: {report.other_major}\n")
        return
    device = report.device
    if device.get("hello_reply", True) is None:
        who = "no HELLO_REPLY"
    else:
        who = (f"{device['device_name']}, firmware {device['firmware_version']}, protocol "
               f"{device['protocol']}, {device['sensor']}, capabilities {device['capabilities']}")
    out = sys.stdout
    out.write(f"{PROG}: {port} at {baud} baud: {printable(who)}\n\n")
    out.write(report.table() + "\n\n")
    for note in report.notes:
        out.write(f"{printable(note)}\n")
    out.write(f"{PROG}: {report.summary()}\n")


if __name__ == "__main__":
    sys.exit(main())
