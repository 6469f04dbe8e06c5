"""Devices on a pseudo-terminal, in a process of their own, for the benchmarks of the app.

``spawn`` starts a device process and returns the pty path it printed on its first line. One
such device is this module itself run as a script (``python benchmarks/pty_device.py --fps
1000``, started by ``spawn_fast_feeder``): the emulator's fast profile can't compute 1000
frames/s in real time on a small machine, so the feeder first records a few seconds of its
output (``speed=max``), then plays those bytes in real time in a loop, re-encoded with
timestamps, frame ids and sequence numbers that keep counting, and answers the handshake. The
feeder is one thread; the benchmark's process only reads the pty.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import select
import subprocess
import sys
import time
import tty
from pathlib import Path

FEED_RECORD_S = 2.0
"""Device seconds of fast-profile output recorded once and looped by the feeder."""


def spawn(args: list[str]) -> tuple[subprocess.Popen, str]:
    """Start ``args``, a process that prints its pty's path on its first line; returns the
    process (the caller terminates it) and that path."""
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert process.stdout is not None
    path = process.stdout.readline().strip()
    if not path.startswith("/dev/"):
        process.kill()
        raise SystemExit(f"pty_device: the device process did not start ({path!r})")
    return process, path


def spawn_paper_emulator() -> tuple[subprocess.Popen, str]:
    """``eyes-of-emulator --pty`` at the paper's timing, tracking the walker."""
    return spawn([sys.executable, "-m", "eyes_of_gui.sim", "--pty", "--timing", "paper",
                  "--scene", "walker", "--mode", "tracking", "--seed", "1"])


def spawn_fast_feeder(fps: float) -> tuple[subprocess.Popen, str]:
    """The fast-profile feeder (this module as a script) at ``fps`` stereo frames/s."""
    return spawn([sys.executable, str(Path(__file__)), "--fps", str(fps)])


def _record_fast_profile(fps: float, seconds: float) -> list:
    """Decoded device -> host messages of ``seconds`` of the emulator at ``fps``, tracking."""
    import serial

    import eyes_of_gui.sim  # noqa: F401  (registers emulator://)
    from eyes_of_gui.protocol import framing
    from eyes_of_gui.protocol.messages import Hello, StereoFrame

    url = (f"emulator://?seed=1&timing=fast&fps={fps:g}&baud=50000000&mode=tracking"
           "&scene=walker&speed=max")
    port = serial.serial_for_url(url, timeout=0.1)
    port.write(framing.encode(Hello(host_name="bench_gui"), 0))
    decoder = framing.StreamDecoder()
    messages = []
    first_us = None
    try:
        while True:
            for decoded in decoder.feed(port.read(65536)):
                message = decoded.message
                messages.append(message)
                if isinstance(message, StereoFrame):
                    first_us = message.t_end_us if first_us is None else first_us
                    if message.t_end_us - first_us >= seconds * 1e6:
                        return messages
    finally:
        port.close()


def _device_time_us(message) -> int | None:
    for name in ("t_end_us", "t_us"):
        value = getattr(message, name, None)
        if value is not None:
            return int(value)
    return None


def _shifted(message, dt_us: int, frames: int):
    """``message`` moved ``dt_us`` later in device time, frame ids ``frames`` further."""
    from eyes_of_gui.protocol.messages import FlowReport, StereoFrame

    changes = {}
    for name in ("t_us", "t_start_us", "t_end_us"):
        if hasattr(message, name):
            changes[name] = getattr(message, name) + dt_us
    if isinstance(message, StereoFrame | FlowReport):
        changes["frame_id"] = (message.frame_id + frames) & 0xFFFFFFFF
    return dataclasses.replace(message, **changes) if changes else message


def run_feeder(fps: float) -> int:
    """Record, announce the pty path on stdout, then play the recording forever."""
    from eyes_of_gui.protocol import framing
    from eyes_of_gui.protocol.messages import (
        Ack,
        Hello,
        HelloReply,
        Nak,
        NakCode,
        Ping,
        StereoFrame,
    )

    recorded = _record_fast_profile(fps, FEED_RECORD_S)
    hello = next(m for m in recorded if isinstance(m, HelloReply))
    timed = [
        (t, m) for m in recorded
        if not isinstance(m, Ack | HelloReply) and (t := _device_time_us(m)) is not None
    ]
    t_first = timed[0][0]
    period_us = timed[-1][0] - t_first + round(1e6 / fps)
    frames_per_loop = sum(isinstance(m, StereoFrame) for _, m in timed)
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    print(os.ttyname(slave), flush=True)
    decoder = framing.StreamDecoder()
    seq = 0
    start_s = time.monotonic()
    loop = 0
    pending = b""
    while True:
        for t_us, message in timed:
            due_s = start_s + (loop * period_us + t_us - t_first) / 1e6
            while True:
                now = time.monotonic()
                wait = due_s - now
                readable, _, _ = select.select([master], [], [], max(wait, 0.0))
                if readable:
                    try:
                        data = os.read(master, 4096)
                    except (BlockingIOError, OSError):
                        data = b""
                    for decoded in decoder.feed(data):
                        command = decoded.message
                        if isinstance(command, Hello):
                            pending += framing.encode(hello, seq)
                            answer = Ack(decoded.seq, command.TYPE_ID)
                        elif isinstance(command, Ping):
                            answer = Ack(decoded.seq, command.TYPE_ID)
                        else:
                            answer = Nak(decoded.seq, command.TYPE_ID, NakCode.NOT_SUPPORTED)
                        seq += 1
                        pending += framing.encode(answer, seq)
                if wait <= 0:
                    break
            pending += framing.encode(_shifted(message, loop * period_us, loop * frames_per_loop),
                                      seq)
            seq = (seq + 1) & 0xFFFF
            if len(pending) > 2048 or message is timed[-1][1]:
                try:
                    written = os.write(master, pending)
                    pending = pending[written:]
                except BlockingIOError:
                    pass
        loop += 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="The fast-profile feeder on a pty (prints "
                                     "its path, then plays until terminated).")
    parser.add_argument("--fps", type=float, default=1000.0, help="stereo frames/s")
    return run_feeder(parser.parse_args(argv).fps)


if __name__ == "__main__":
    sys.exit(main())
