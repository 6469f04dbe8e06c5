"""Recording, replay and export speed on an hour of device traffic at the paper's rates.

A synthetic session (``eyes_of_gui.recording.synthetic``: STEREO_FRAME and FLOW every 211.3 ms,
ATTITUDE every 10 ms, STATUS every 200 ms) is written as a recording, one RX record per message
(as a link reading a 921.6 kbaud port mostly sees them), then:

- write: appending a record with a flush (the recorder's cost on the link's reader thread);
- replay: ``replay://`` at speed=max through a real ``Link`` (handshake off), frames/s and
  messages/s delivered to ``on_message``, and the bare ``ReplaySource`` byte rate;
- index: building the seek/step index;
- export: CSV and NPZ, seconds per recorded hour; analyse: the flow recomputed (paper method).

Figures are per recorded hour; ``--minutes`` scales the session (results are extrapolated).

    python3 dev.py bench bench_recording [--minutes 60] [--keep DIR]
"""

from __future__ import annotations

import argparse
import platform
import resource
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from eyes_of_gui.protocol.link import Link
from eyes_of_gui.protocol.messages import StereoFrame
from eyes_of_gui.recording import (
    MAX_SPEED,
    RecordingWriter,
    RecordKind,
    ReplaySource,
    synthetic,
)
from eyes_of_gui.recording.export_csv import export_csv
from eyes_of_gui.recording.export_npz import export_npz
from eyes_of_gui.recording.flow_comparison import analyse
from eyes_of_gui.recording.index import build_index
from eyes_of_gui.recording.urlhandler.protocol_replay import Serial


def _rss_mb() -> float:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024 if sys.platform != "darwin" else peak / 2**20


def _timed(label: str, results: dict[str, float], fn):
    start = time.perf_counter()
    value = fn()
    results[label] = time.perf_counter() - start
    return value


def replay_through_link(path: Path) -> tuple[float, int, int]:
    """(seconds, frames, messages) for a speed=max replay delivered by a Link."""
    counts = {"frames": 0, "messages": 0}
    source = ReplaySource(path, speed=MAX_SPEED, paused=True)
    done = threading.Event()

    def on_message(message) -> None:
        counts["messages"] += 1
        if type(message) is StereoFrame:
            counts["frames"] += 1

    port = Serial(source=source, timeout=0.05)
    link = Link(port, on_message=on_message, handshake=False)
    link.open()
    try:
        start = time.perf_counter()
        source.resume()
        while not source.finished:
            done.wait(0.01)
        while port.in_waiting:
            done.wait(0.01)
        elapsed = time.perf_counter() - start
    finally:
        link.close()
    return elapsed, counts["frames"], counts["messages"]


def recorder_cost_us(path: Path, records: int = 100_000) -> float:
    """Microseconds per ``RecordingWriter.append`` of a 64-byte chunk (flushed each time)."""
    chunk = bytes(range(64))
    with RecordingWriter(path, overwrite=True) as writer:
        start = time.perf_counter()
        for _ in range(records):
            writer.append(RecordKind.RX, chunk)
        elapsed = time.perf_counter() - start
    return elapsed / records * 1e6


def drain(path: Path) -> tuple[float, int]:
    source = ReplaySource(path, speed=MAX_SPEED)
    total = 0
    start = time.perf_counter()
    while True:
        chunk = source.read(1 << 16, 0)
        if not chunk:
            break
        total += len(chunk)
    return time.perf_counter() - start, total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--keep", type=Path, help="write the files here and keep them")
    options = parser.parse_args()
    work = options.keep or Path(tempfile.mkdtemp(prefix="bench-recording-"))
    work.mkdir(parents=True, exist_ok=True)
    hours = options.minutes / 60.0
    path = work / "hour.eofrec"
    t: dict[str, float] = {}
    try:
        size = _timed("synthesise", t, lambda: synthetic.write_session(
            path, synthetic.session(options.minutes * 60.0), overwrite=True))
        append_us = recorder_cost_us(work / "append.eofrec")
        replay_s, replay_frames, replay_messages = replay_through_link(path)
        drain_s, drain_bytes = drain(path)
        index = _timed("index", t, lambda: build_index(ReplaySource(path).reader))
        frames = int(index.frame_rows.shape[0])
        rss_before_export = _rss_mb()
        _timed("csv", t, lambda: export_csv(path, work / "hour_csv", overwrite=True))
        _timed("npz", t, lambda: export_npz(path, work / "hour.npz", overwrite=True))
        rss_after_export = _rss_mb()
        _timed("analyse", t, lambda: analyse(path))
    finally:
        if options.keep is None:
            shutil.rmtree(work, ignore_errors=True)
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
          f"Python {platform.python_version()}, numpy {np.__version__}")
    print(f"session: {options.minutes:g} min, {frames} frames, {size / 1e6:.1f} MB recorded "
          f"({size / 1e6 / hours:.0f} MB per hour)")
    per_hour = len(index) / hours
    print(f"write:   {append_us:.1f} us per record appended and flushed (an hour at the paper's "
          f"rates is {per_hour:,.0f} messages: {append_us * per_hour / 1e6:.1f} s)")
    print(f"replay:  {replay_frames / replay_s:,.0f} frames/s, "
          f"{replay_messages / replay_s:,.0f} messages/s through a Link "
          f"({replay_frames} frames in {replay_s:.2f} s; "
          f"{replay_frames / replay_s / (1e6 / synthetic.FRAME_PERIOD_US):,.0f}x real time)")
    print(f"source:  {drain_bytes / drain_s / 1e6:.0f} MB/s bare ReplaySource reads")
    print(f"index:   {t['index'] / hours:.1f} s per recorded hour")
    print(f"export:  csv {t['csv'] / hours:.1f} s, npz {t['npz'] / hours:.1f} s per recorded hour "
          f"(peak RSS {rss_before_export:.0f} -> {rss_after_export:.0f} MB)")
    print(f"analyse: {t['analyse'] / hours:.1f} s per recorded hour (paper method)")


if __name__ == "__main__":
    main()
