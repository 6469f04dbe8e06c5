"""The link's reader alone on a pseudo-terminal: its delay and its CPU at the paper's rates.

    python3 dev.py bench bench_link [--link-s 10]

A Link (no handshake) reads a fresh pty that a writer thread of this process feeds, ``--link-s``
seconds each run (0 skips them):

1. 100 ATTITUDE/s in UART-paced pieces (what the emulator's pty brings at 115200 baud) with
   three gathering settings: no gathering, ``GATHER_S`` after every read, and
   ``QUIET_GATHER_S`` after routine telemetry. Printed: the delay from writing a message's last
   piece to its decoding (median, p99, worst) and the reader thread's CPU.
2. The paper's mix written whole (ATTITUDE 100/s, a stereo frame and its FLOW 4.73/s): gathering
   ``GATHER_S`` after everything, then the quiet wait with frames not foreseen and foreseen.
   Printed: the delay from writing a frame to its decoding and the reader thread's CPU.

The reader thread's CPU is its own clock, found by its name (``link.READER_THREAD_NAME``); the
gathering settings are given to the Link as a ``GatherPolicy``.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
import tty
from collections.abc import Callable

import numpy as np

from process_figures import percentile, thread_cpu_clock

LINK_PIECE_BYTES = 14
"""Bytes per write of the paced writer: what a pseudo-terminal delivers per read from the
emulator's UART model (measured: reads of 1-20 bytes, median 4)."""
LINK_BAUD = 115_200
MIX_FRAME_PERIOD_S = 1 / 4.73
"""The paper's stereo frame rate."""
MIX_WARMUP_FRAMES = 3
"""Frames left out of the mix's figures: before two frame intervals are known none is foreseen."""

Writer = Callable[[int, threading.Event], None]


def _run_reader(seconds: float, write: Writer, on_message, gathering) -> float:
    """A Link's reader on a fresh pty for ``seconds``, with the ``GatherPolicy`` ``gathering``,
    fed by ``write(master_fd, stop_event)`` on a thread of its own; returns the reader thread's
    CPU seconds (its own clock, read just before the Link closes)."""
    from eyes_of_gui.protocol import link

    master, slave = os.openpty()
    tty.setraw(slave)
    stop = threading.Event()
    writer = threading.Thread(target=write, args=(master, stop), name="eyes-of-bench-writer",
                              daemon=True)
    reader = link.Link(os.ttyname(slave), on_message=on_message, handshake=False,
                       gathering=gathering)
    try:
        reader.open()
        reader_cpu_s = thread_cpu_clock(link.READER_THREAD_NAME)
        cpu0_s = reader_cpu_s()
        writer.start()
        time.sleep(seconds)
        cpu_s = reader_cpu_s() - cpu0_s
        reader.close()
    finally:
        stop.set()
        if writer.is_alive():
            writer.join(timeout=2)
        os.close(master)
        os.close(slave)
    return cpu_s


def _delay_figures(delays_s: list[float], reader_cpu_s: float, seconds: float) -> dict:
    return {
        "delay_ms_median": 1e3 * float(np.median(delays_s)),
        "delay_ms_p99": 1e3 * percentile(delays_s, 0.99),
        "delay_ms_max": 1e3 * max(delays_s),
        "reader_cpu_percent": 100.0 * reader_cpu_s / seconds,
    }


def bench_link_reader(seconds: float, gather_s: float, quiet_s: float) -> dict:
    """The reader thread on a pty fed 100 ATTITUDE/s in UART-paced pieces, gathering
    ``gather_s`` (short wait) and ``quiet_s`` (after routine telemetry).

    Returns the delay from writing a message's last piece to ``on_message`` (median, p99,
    worst, ms) and the reader thread's CPU (its own clock, % of one core).
    """
    from eyes_of_gui.protocol import framing
    from eyes_of_gui.protocol.gathering import GatherPolicy
    from eyes_of_gui.protocol.messages import Attitude

    written_s: dict[int, float] = {}
    arrived: list[tuple[int, float]] = []

    def on_message(message) -> None:
        arrived.append((message.t_us, time.monotonic()))

    def write_paced(master: int, stop: threading.Event) -> None:
        piece_s = LINK_PIECE_BYTES * 10 / LINK_BAUD
        t_us = 0
        next_s = time.monotonic()
        while not stop.is_set():
            t_us += 10_000
            data = framing.encode(
                Attitude(t_us, 1.0, 0.0, 0.0, 0.0, 100, -200, 300, (1, 2, 3), (4, 5, 16384)),
                t_us // 10_000 & 0xFFFF,
            )
            for start in range(0, len(data), LINK_PIECE_BYTES):
                if start:
                    time.sleep(piece_s)
                os.write(master, data[start:start + LINK_PIECE_BYTES])
            written_s[t_us] = time.monotonic()
            next_s += 0.010
            time.sleep(max(next_s - time.monotonic(), 0.0))

    policy = GatherPolicy(gather_s=gather_s, quiet_gather_s=quiet_s)
    cpu_s = _run_reader(seconds, write_paced, on_message, policy)
    delays_s = [t_s - written_s[t_us] for t_us, t_s in arrived if t_us in written_s]
    return _delay_figures(delays_s, cpu_s, seconds)


def bench_link_mix(seconds: float, foresee: bool, quiet_s: float) -> dict:
    """The reader thread on a pty fed the paper's mix, each message written whole (as a USB
    packet or the emulator's pty brings it): ATTITUDE every 10 ms, a stereo frame every
    1/4.73 s with its FLOW 2 ms later. ``foresee`` False makes the reader ignore when the next
    frame is due; ``quiet_s`` is the wait after routine telemetry.

    Returns the delay from writing a frame to ``on_message`` (median, p99, worst, ms; the first
    ``MIX_WARMUP_FRAMES`` left out) and the reader thread's CPU (its own clock, % of one core).
    """
    from eyes_of_gui.protocol import framing
    from eyes_of_gui.protocol.gathering import GatherPolicy
    from eyes_of_gui.protocol.messages import Attitude, FlowReport, SensorFrame, StereoFrame

    written_s: dict[int, float] = {}
    arrived: list[tuple[int, float]] = []
    sensor = SensorFrame(np.full((18, 18), 20, np.uint8), 30, 20 * 324, 3)

    def on_message(message) -> None:
        if isinstance(message, StereoFrame):
            arrived.append((message.frame_id, time.monotonic()))

    def write_mix(master: int, stop: threading.Event) -> None:
        start_s = time.monotonic()
        seq = tick = frame_id = 0
        next_frame_s = start_s + MIX_FRAME_PERIOD_S / 2
        while not stop.is_set():
            tick += 1
            due_s = start_s + tick * 0.010
            while True:
                now_s = time.monotonic()
                if next_frame_s <= min(now_s, due_s):
                    frame_id += 1
                    frame = StereoFrame(frame_id, 0, 0, sensor, sensor)
                    os.write(master, framing.encode(frame, seq := (seq + 1) & 0xFFFF))
                    written_s[frame_id] = time.monotonic()
                    time.sleep(0.002)
                    flow = FlowReport(frame_id, 0, 1, 2, 3, 4, 5, 6, 7, 15, 8, 9, 10, 11)
                    os.write(master, framing.encode(flow, seq := (seq + 1) & 0xFFFF))
                    next_frame_s += MIX_FRAME_PERIOD_S
                    continue
                if now_s >= due_s:
                    break
                time.sleep(min(due_s, next_frame_s) - now_s)
            attitude = Attitude(tick * 10_000, 1.0, 0.0, 0.0, 0.0, 100, -200, 300, (1, 2, 3),
                                (4, 5, 16384))
            os.write(master, framing.encode(attitude, seq := (seq + 1) & 0xFFFF))

    policy = GatherPolicy(quiet_gather_s=quiet_s, foresee_frames=foresee)
    cpu_s = _run_reader(seconds, write_mix, on_message, policy)
    delays_s = [t_s - written_s[i] for i, t_s in arrived
                if i in written_s and i > MIX_WARMUP_FRAMES]
    return _delay_figures(delays_s, cpu_s, seconds)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--link-s", type=float, default=10.0,
                        help="each link reader run, seconds (0: none)")
    args = parser.parse_args(argv)
    if args.link_s <= 0:
        return 0
    from eyes_of_gui.protocol.gathering import GATHER_S, QUIET_GATHER_S

    print(f"bench_link: link reader, 100 ATTITUDE/s in {LINK_PIECE_BYTES}-byte pieces at "
          f"{LINK_BAUD} baud, {args.link_s:g} s each", flush=True)
    for gather_s, quiet_s in ((0.0, 0.0), (GATHER_S, GATHER_S), (GATHER_S, QUIET_GATHER_S)):
        r = bench_link_reader(args.link_s, gather_s, quiet_s)
        print(f"  gather {1e3 * gather_s:2.0f} ms, quiet {1e3 * quiet_s:2.0f} ms: last byte "
              "written -> decoded median "
              f"{r['delay_ms_median']:.2f} ms, p99 {r['delay_ms_p99']:.2f} ms, max "
              f"{r['delay_ms_max']:.1f} ms; reader thread {r['reader_cpu_percent']:.2f} %",
              flush=True)
    print("bench_link: link reader, the paper's mix written whole (ATTITUDE 100/s, frame and "
          f"FLOW 4.73/s), {args.link_s:g} s each", flush=True)
    quiet = f"quiet {1e3 * QUIET_GATHER_S:.0f} ms"
    for label, foresee, quiet_s in ((f"gather {1e3 * GATHER_S:.0f} ms after everything", False,
                                     GATHER_S),
                                    (f"{quiet}, frames not foreseen", False,
                                     QUIET_GATHER_S),
                                    (f"{quiet}, frames foreseen", True, QUIET_GATHER_S)):
        r = bench_link_mix(args.link_s, foresee, quiet_s)
        print(f"  {label:33s}: frame written -> decoded median {r['delay_ms_median']:.2f} "
              f"ms, p99 {r['delay_ms_p99']:.2f} ms, max {r['delay_ms_max']:.1f} ms; reader "
              f"thread {r['reader_cpu_percent']:.2f} %", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
