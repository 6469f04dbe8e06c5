"""``eyes-of-emulator``: serve the emulated platform on a pty or over TCP, or run experiments.

    eyes-of-emulator --pty [--link PATH] [options]   prints the device path, serves until Ctrl-C
    eyes-of-emulator --tcp 127.0.0.1:5555 [options]  for pyserial's socket://127.0.0.1:5555
    eyes-of-emulator experiment NAME --out DIR       step | rhombus | timing | track

The options are those of the ``emulator://`` URL (``--seed N``, ``--timing paper|fast``,
``--scene NAME``, fault options...), paper timing by default. Runs on the main thread.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

from eyes_of_gui.sim import experiments
from eyes_of_gui.sim.config import OPTIONS, EmulatorConfig
from eyes_of_gui.sim.server import serve_pty, serve_tcp

logger = logging.getLogger(__name__)


def _serve_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="eyes-of-emulator",
        description="Emulated Eyes OF platform on a pseudo-terminal or a TCP port "
                    "(or: eyes-of-emulator experiment NAME --out DIR).",
    )
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true",
                       help="serve on a pseudo-terminal and print its device path")
    where.add_argument("--tcp", metavar="HOST:PORT",
                       help="serve one TCP client at a time (pyserial socket://HOST:PORT)")
    parser.add_argument("--link", metavar="PATH",
                        help="with --pty: keep a symlink at PATH to the current device path")
    parser.add_argument("-v", "--verbose", action="store_true", help="log what happens")
    device = parser.add_argument_group("device options (same as the emulator:// URL)")
    for option in OPTIONS:
        flags = [f"--{option.name.replace('_', '-')}"]
        if "_" in option.name:
            flags.append(f"--{option.name}")
        device.add_argument(*flags, dest=option.name, metavar=option.metavar, help=option.help)
    return parser


def _experiment_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="eyes-of-emulator experiment",
        description="Reproduce one of the paper's results: CSV files, a PNG plot and a summary "
                    "next to the paper's figures.",
    )
    parser.add_argument("name", choices=experiments.NAMES)
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="directory for the CSV and PNG files (created if missing)")
    parser.add_argument("--seed", type=int, default=1, metavar="N")
    parser.add_argument("--quick", action="store_true",
                        help="shorter run (fewer frames, fewer speeds) for smoke tests")
    parser.add_argument("--board", choices=("host", "nucleo"), default="host",
                        help="nucleo: the frame timing of the real NUCLEO image on the board "
                             "twin (timing only, without the latency)")
    parser.add_argument("--no-plot", action="store_true", help="write the CSV files only")
    parser.add_argument("--check", action="store_true",
                        help="exit with status 1 if a figure is outside its tolerance")
    return parser


def _host_port(text: str, parser: argparse.ArgumentParser) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        parser.error(f"--tcp wants HOST:PORT, got {text!r}")
    return host or "127.0.0.1", int(port)


def _terminate(_signum: int, _frame: object) -> None:
    raise KeyboardInterrupt


def _announce(text: str) -> None:
    print(text, flush=True)


def serve(argv: Sequence[str]) -> int:
    parser = _serve_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    given = {o.name: getattr(args, o.name) for o in OPTIONS if getattr(args, o.name) is not None}
    try:
        config = EmulatorConfig.from_options(given)
    except ValueError as exc:
        parser.error(str(exc))
    if args.link and not args.pty:
        parser.error("--link goes with --pty")
    signal.signal(signal.SIGTERM, _terminate)
    # Started in the background by a non-interactive shell, a process inherits SIGINT ignored;
    # this server is stopped with Ctrl-C or `kill -INT` either way.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    where = "on a pseudo-terminal" if args.pty else "over TCP"

    def ready(address: str) -> None:
        print(f"serving the emulator {where}; Ctrl-C to stop", file=sys.stderr, flush=True)
        _announce(address)

    try:
        if args.pty:
            serve_pty(config, ready=ready, link=args.link)
        else:
            host, port = _host_port(args.tcp, parser)
            serve_tcp(config, host, port, ready=ready)
    except KeyboardInterrupt:
        return 0
    except (OSError, ValueError) as exc:
        print(f"eyes-of-emulator: {exc}", file=sys.stderr)
        return 1
    return 0


def run_experiment(argv: Sequence[str]) -> int:
    args = _experiment_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:  # before a run of minutes, not after it
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"eyes-of-emulator: cannot write results to {args.out}: {exc.strerror}",
              file=sys.stderr)
        return 1
    result = experiments.run(args.name, seed=args.seed, quick=args.quick, board=args.board)
    try:
        written = result.write_csv(args.out)
        if not args.no_plot:
            # matplotlib takes longer to import than the emulator to start: only when drawing.
            from eyes_of_gui.sim import experiment_plots  # noqa: PLC0415

            written.append(experiment_plots.save_png(result, args.out / f"{result.name}.png"))
    except OSError as exc:
        print(f"eyes-of-emulator: cannot write results to {args.out}: {exc}", file=sys.stderr)
        return 1
    print("wrote " + ", ".join(str(p) for p in written))
    failed = [f.quantity for f in result.figures if f.within_tolerance is False]
    for quantity in failed:
        print(f"outside tolerance: {quantity}")
    print(result.summary_table())
    return 1 if failed and args.check else 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "experiment":
        return run_experiment(argv[1:])
    return serve(argv)


if __name__ == "__main__":
    sys.exit(main())
