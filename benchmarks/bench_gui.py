"""The app's cost and responsiveness, offscreen, against a device in another process.

    python3 dev.py bench bench_gui [--paper-s 30] [--fast-s 60] [--fps 1000]

Two runs of the real main window (1280x800), each fed through a pseudo-terminal by a separate
process so that the device's own work is not charged to the app:

1. *paper rate*: ``eyes-of-emulator --pty`` at the paper's timing (4.73 stereo frames/s,
   attitude at 100 Hz), tracking the walker. Printed: CPU used by the app's process (GUI thread
   plus link reader) as a percentage of one core, target under 8 %; then the same with View >
   Economy redraw (numbers and plots twice a second).
2. *fast profile*: the emulator's fast profile at ``--fps`` stereo frames/s (default 1000). The
   emulator can't compute that many frames in real time on a small machine, so a feeder process
   first records a few seconds of its output (``speed=max``), then plays those bytes in real time
   in a loop, re-encoded with timestamps, frame ids and sequence numbers that keep counting, and
   answers the handshake. Printed: frames displayed per second, the worst event-loop delay
   (lateness of a 1 ms timer; target under 50 ms), memory growth (RSS) and the telemetry backlog
   over the run (target: none), and the delay from a frame's last byte arriving to the frame view
   painting it (target under 20 ms).

First the link's reader alone on a pseudo-terminal (``--link-s`` seconds each): 100 ATTITUDE/s
in UART-paced pieces, not gathering small reads, gathering them ``GATHER_S``, and gathering
longer after routine telemetry (``QUIET_GATHER_S``); then the paper's mix written whole
(ATTITUDE, frames and FLOW), with frames foreseen or not, for the delay from writing a frame to
its decoding. A run of 0 seconds is skipped. ``--profile FILE`` writes a cProfile of the GUI
thread over the paper-rate run (read it with ``python -m pstats FILE``). ``--feeder`` runs the
feeder itself (used by the benchmark, not by hand).
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import os
import resource
import select
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import tty
from pathlib import Path
from unittest import mock

FEED_RECORD_S = 2.0
"""Device seconds of fast-profile output recorded once and looped by the feeder."""
WARMUP_S = 4.0


# ----------------------------------------------------------------------------- feeder process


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


# ----------------------------------------------------------------------------- link reader

LINK_PIECE_BYTES = 14
"""Bytes per write of the paced writer: what a pseudo-terminal delivers per read from the
emulator's UART model (measured: reads of 1-20 bytes, median 4)."""
LINK_BAUD = 115_200


MIX_FRAME_PERIOD_S = 1 / 4.73
"""The paper's stereo frame rate."""
MIX_WARMUP_FRAMES = 3


def _run_reader(seconds: float, write, on_message) -> float:
    """A Link's reader on a fresh pty for ``seconds``, fed by ``write(master_fd, stop_event)``
    on a thread of its own; returns the reader thread's CPU seconds (its own clock)."""
    from eyes_of_gui.protocol import link

    master, slave = os.openpty()
    tty.setraw(slave)
    reader_cpu_s: list[float] = []
    stop = threading.Event()
    original_loop = link.Link._read_loop

    def timed_loop(self, transport) -> None:
        original_loop(self, transport)
        reader_cpu_s.append(time.thread_time())

    writer = threading.Thread(target=write, args=(master, stop), name="eyes-of-bench-writer",
                              daemon=True)
    reader = link.Link(os.ttyname(slave), on_message=on_message, handshake=False)
    try:
        with mock.patch.object(link.Link, "_read_loop", timed_loop):
            reader.open()
            writer.start()
            time.sleep(seconds)
            reader.close()
    finally:
        stop.set()
        writer.join(timeout=2)
        os.close(master)
        os.close(slave)
    return reader_cpu_s[0]


def _delay_figures(delays_s: list[float], reader_cpu_s: float, seconds: float) -> dict:
    return {
        "delay_ms_median": 1e3 * statistics.median(delays_s),
        "delay_ms_p99": 1e3 * _percentile(delays_s, 0.99),
        "delay_ms_max": 1e3 * max(delays_s),
        "reader_cpu_percent": 100.0 * reader_cpu_s / seconds,
    }


def bench_link_reader(seconds: float, gather_s: float, quiet_s: float) -> dict:
    """The reader thread on a pty fed 100 ATTITUDE/s in UART-paced pieces, with ``GATHER_S``
    and ``QUIET_GATHER_S`` set to ``gather_s`` and ``quiet_s``.

    Returns the delay from writing a message's last piece to ``on_message`` (median, p99,
    worst, ms) and the reader thread's CPU (its own clock, % of one core).
    """
    from eyes_of_gui.protocol import framing, gathering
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

    with mock.patch.multiple(gathering, GATHER_S=gather_s, QUIET_GATHER_S=quiet_s):
        cpu_s = _run_reader(seconds, write_paced, on_message)
    delays_s = [t_s - written_s[t_us] for t_us, t_s in arrived if t_us in written_s]
    return _delay_figures(delays_s, cpu_s, seconds)


def bench_link_mix(seconds: float, predict: bool, quiet_s: float | None = None) -> dict:
    """The reader thread on a pty fed the paper's mix, each message written whole (as a USB
    packet or the emulator's pty brings it): ATTITUDE every 10 ms, a stereo frame every
    1/4.73 s with its FLOW 2 ms later. ``predict`` False makes the reader ignore when the next
    frame is due; ``quiet_s`` overrides ``QUIET_GATHER_S``.

    Returns the delay from writing a frame to ``on_message`` (median, p99, worst, ms; the first
    ``MIX_WARMUP_FRAMES`` left out: before two frame intervals are known no frame can be foreseen)
    and the reader thread's CPU (its own clock, % of one core).
    """
    import numpy as np

    from eyes_of_gui.protocol import framing, gathering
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

    quiet_s = gathering.QUIET_GATHER_S if quiet_s is None else quiet_s
    next_frame_s = gathering.GatherPolicy.next_frame_s if predict else lambda self: None
    with (mock.patch.object(gathering, "QUIET_GATHER_S", quiet_s),
          mock.patch.object(gathering.GatherPolicy, "next_frame_s", next_frame_s)):
        cpu_s = _run_reader(seconds, write_mix, on_message)
    delays_s = [t_s - written_s[i] for i, t_s in arrived
                if i in written_s and i > MIX_WARMUP_FRAMES]
    return _delay_figures(delays_s, cpu_s, seconds)


# ----------------------------------------------------------------------------- app side


def _rss_mb() -> float:
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def _cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _thread_cpu_s() -> dict[int, float]:
    """CPU seconds of each thread of this process, by native thread id (Linux /proc)."""
    ticks = os.sysconf("SC_CLK_TCK")
    out = {}
    for task in Path("/proc/self/task").iterdir():
        try:
            stat = (task / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        out[int(task.name)] = (int(fields[11]) + int(fields[12])) / ticks
    return out


class Samples:
    """Measurements in a buffer allocated (and touched) up front, so that recording them does
    not show up as the app's memory growth (a list of floats grows about 32 kB/s at 1 ms)."""

    def __init__(self, capacity: int) -> None:
        import numpy as np

        self._data = np.full(capacity, 0.0)
        self._count = 0

    def append(self, value: float) -> None:
        self._data[self._count % self._data.shape[0]] = value
        self._count += 1

    def clear(self) -> None:
        self._count = 0

    def __len__(self) -> int:
        return self._count

    def values(self) -> list[float]:
        """What was recorded (the latest ``capacity`` values if more came)."""
        return self._data[: min(self._count, self._data.shape[0])].tolist()


STALL_S = 0.030
"""An event-loop delay this long is a stall worth explaining."""
LONG_STEP_S = 0.010
"""A step (display tick, window repaint, one read's decoding, full garbage collection) this
long is a suspect for a stall it overlaps."""


class StallWitness:
    """What went on around each stall: long display ticks and window repaints (GUI thread),
    long decodes of one read (the link's reader, which holds the interpreter meanwhile) and full
    (generation 2) garbage collections, each with when it ended."""

    def __init__(self, window) -> None:
        import gc

        from PySide6.QtCore import QEvent

        from eyes_of_gui.protocol import framing

        self.steps: list[tuple[str, float, float]] = []
        """(what, end, duration) of each long step."""
        self._gc_start_s: float | None = None
        self._recording = False
        display = window.display
        original_tick = display.tick
        original_event = window.event
        update_request = QEvent.Type.UpdateRequest

        def tick(*args, **kwargs):
            start = time.monotonic()
            original_tick(*args, **kwargs)
            self._note("display tick", start)

        def event(ev):
            if ev.type() != update_request:
                return original_event(ev)
            start = time.monotonic()
            handled = original_event(ev)
            self._note("window repaint", start)
            return handled

        def on_gc(phase: str, info: dict) -> None:
            if info.get("generation") != 2:
                return
            if phase == "start":
                self._gc_start_s = time.monotonic()
            elif self._gc_start_s is not None:
                self._note("full garbage collection", self._gc_start_s)

        original_feed = framing.StreamDecoder.feed

        def feed(decoder, data):
            start = time.monotonic()
            decoded = original_feed(decoder, data)
            self._note("reader decode", start)
            return decoded

        display.tick = tick
        window.event = event
        gc.callbacks.append(on_gc)
        self._on_gc = on_gc
        self._feed_patch = mock.patch.object(framing.StreamDecoder, "feed", feed)
        self._feed_patch.start()

    def _note(self, what: str, start_s: float) -> None:
        end_s = time.monotonic()
        if self._recording and end_s - start_s >= LONG_STEP_S:
            self.steps.append((what, end_s, end_s - start_s))

    def start(self) -> None:
        self.steps.clear()
        self._recording = True

    def stop(self) -> None:
        import gc

        self._recording = False
        if self._on_gc in gc.callbacks:
            gc.callbacks.remove(self._on_gc)
        self._feed_patch.stop()

    def explain(self, stalls: list[tuple[float, float, float]]) -> list[str]:
        """For each (end, lateness, GUI CPU) stall, the long steps that overlap it."""
        out = []
        for end_s, late_s, cpu_s in stalls:
            begin_s = end_s - late_s - 0.001
            causes = [f"{what} {1e3 * duration:.0f} ms" for what, step_end_s, duration in self.steps
                      if step_end_s >= begin_s and step_end_s - duration <= end_s]
            out.append(f"{1e3 * late_s:.0f} ms, GUI thread ran {1e3 * cpu_s:.0f} ms of it: "
                       f"{', '.join(causes) or 'no long step'}")
        return out


class Probe:
    """Event-loop lateness (1 ms timer), paint delay of frames, backlog and memory samples."""

    def __init__(self, window, seconds: float) -> None:
        from PySide6.QtCore import Qt, QTimer

        self.window = window
        self.max_late_s = 0.0
        self.lateness_s = Samples(round(seconds * 1100) + 1000)
        self.paint_delays_s = Samples(round(seconds * 200) + 1000)
        self.backlog = Samples(round(seconds * 30) + 100)
        self.stalls: list[tuple[float, float, float]] = []
        """(when it ended, lateness, GUI thread CPU during it) of each event-loop delay over
        ``STALL_S``: a thread that was kept from running has used little CPU."""
        self._last_cpu_s = 0.0
        self._last_s: float | None = None
        self._current: tuple[int, float] | None = None
        self._painted: int | None = None
        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.setInterval(1)
        self.timer.timeout.connect(self._on_tick)
        display = window.display
        original_show = display._show_frame

        def show_frame(drained):
            self._current = (drained.frame.frame.frame_id, drained.frame.t_rx_s)
            original_show(drained)

        display._show_frame = show_frame
        image = window.left_view.image_item
        original_paint = image.paint

        def paint(painter, *args):
            original_paint(painter, *args)
            current = self._current
            if current is not None and current[0] != self._painted:
                self._painted = current[0]
                self.paint_delays_s.append(time.monotonic() - current[1])

        image.paint = paint

    def start(self) -> None:
        self.reset()
        self.timer.start()

    def reset(self) -> None:
        self.max_late_s = 0.0
        self.lateness_s.clear()
        self.paint_delays_s.clear()
        self.backlog.clear()
        self.stalls.clear()
        self._last_s = None

    def stop(self) -> None:
        self.timer.stop()

    def _on_tick(self) -> None:
        now, cpu_s = time.monotonic(), time.thread_time()
        if self._last_s is not None:
            late = max(now - self._last_s - 0.001, 0.0)
            self.lateness_s.append(late)
            self.max_late_s = max(self.max_late_s, late)
            if late >= STALL_S:
                self.stalls.append((now, late, cpu_s - self._last_cpu_s))
        self._last_s, self._last_cpu_s = now, cpu_s
        if len(self.lateness_s) % 50 == 0:
            self.backlog.append(self.window.bridge.store.backlog())


def machine_stalls(seconds: float = 5.0) -> tuple[float, float, float, float]:
    """How much this machine stalls a busy thread by itself: a fixed piece of Python, repeated.

    Returns its median, p99 and worst duration (ms) and the number of runs per second slower
    than 20 ms. On a shared virtual machine the worst case is the floor of any "worst delay"
    figure below, whatever the app does.
    """
    durations = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        start = time.perf_counter()
        total = 0
        for i in range(12_000):
            total += i
        durations.append(time.perf_counter() - start)
    durations.sort()
    slow_per_s = sum(d > 0.020 for d in durations) / seconds
    return (1e3 * durations[len(durations) // 2], 1e3 * _percentile(durations, 0.99),
            1e3 * durations[-1], slow_per_s)


def _run_for(seconds: float) -> None:
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    QTimer.singleShot(round(seconds * 1000), loop.quit)
    loop.exec()


def _percentile(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def _spawn(args: list[str]) -> tuple[subprocess.Popen, str]:
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert process.stdout is not None
    path = process.stdout.readline().strip()
    if not path.startswith("/dev/"):
        process.kill()
        raise SystemExit(f"bench_gui: the device process did not start ({path!r})")
    return process, path


def _open_window(settings_dir: str, url: str):
    from PySide6.QtCore import QSettings

    from eyes_of_gui.app.startup import StartTarget
    from eyes_of_gui.app.window.main_window import MainWindow, WindowOptions

    settings = QSettings(str(Path(settings_dir) / "bench.ini"), QSettings.Format.IniFormat)
    window = MainWindow(WindowOptions(demo=False), settings=settings)
    window.resize(1280, 800)
    window.show()
    window.open_target(StartTarget(url, "benchmark", False))
    deadline = time.monotonic() + 15
    while not window.bridge.is_connected and time.monotonic() < deadline:
        _run_for(0.1)
    if not window.bridge.is_connected:
        raise SystemExit(f"bench_gui: could not connect to {url}")
    return window


def bench_paper(settings_dir: str, seconds: float, profile_path: str | None = None) -> dict:
    process, path = _spawn([sys.executable, "-m", "eyes_of_gui.sim", "--pty", "--timing",
                            "paper", "--scene", "walker", "--mode", "tracking", "--seed", "1"])
    try:
        window = _open_window(settings_dir, path)
        probe = Probe(window, min(seconds, 10.0))
        _run_for(WARMUP_S)
        # CPU first, without the 1 ms probe timer (its own wake-ups would be counted).
        frames0 = window.display.metrics.frames_shown
        threads0 = _thread_cpu_s()
        profiler = cProfile.Profile() if profile_path else None
        cpu0, wall0 = _cpu_s(), time.monotonic()
        if profiler is not None:
            profiler.enable()
        _run_for(seconds)
        if profiler is not None:
            profiler.disable()
        cpu_s, wall_s = _cpu_s() - cpu0, time.monotonic() - wall0
        if profiler is not None:
            profiler.dump_stats(profile_path)
        threads = {k: v - threads0.get(k, 0.0) for k, v in _thread_cpu_s().items()}
        frames = window.display.metrics.frames_shown - frames0
        probe.start()
        _run_for(min(seconds, 10.0))
        probe.stop()
        gui_s = threads.get(threading.get_native_id(), 0.0)
        # The same window with View > Economy redraw, right after: side by side on this machine.
        window.set_economy_redraw(True)
        _run_for(1.0)
        eco_cpu0, eco_wall0 = _cpu_s(), time.monotonic()
        _run_for(seconds)
        eco_percent = 100.0 * (_cpu_s() - eco_cpu0) / (time.monotonic() - eco_wall0)
        window.set_economy_redraw(False)
        result = {
            "economy_cpu_percent": eco_percent,
            "cpu_percent": 100.0 * cpu_s / wall_s,
            "gui_cpu_percent": 100.0 * gui_s / wall_s,
            "display_fps": frames / wall_s,
            "paint_delay_ms_median": 1e3 * statistics.median(
                probe.paint_delays_s.values() or [0.0]),
            "max_loop_delay_ms": 1e3 * probe.max_late_s,
            "seconds": wall_s,
        }
        window.close()
    finally:
        process.terminate()
        process.wait(timeout=10)
    return result


def bench_fast(settings_dir: str, seconds: float, fps: float) -> dict:
    process, path = _spawn([sys.executable, __file__, "--feeder", "--fps", str(fps)])
    try:
        window = _open_window(settings_dir, path)
        probe = Probe(window, seconds)
        witness = StallWitness(window)
        _run_for(WARMUP_S)
        probe.start()
        witness.start()
        store = window.bridge.store
        frames_rx0 = store.total_frames
        frames0 = window.display.metrics.frames_shown
        rss0 = _rss_mb()
        rss_samples = [rss0]
        wall0 = time.monotonic()
        cpu0 = _cpu_s()
        gui0 = _thread_cpu_s().get(threading.get_native_id(), 0.0)
        step_s = 5.0
        elapsed = 0.0
        while elapsed < seconds:
            _run_for(min(step_s, seconds - elapsed))
            elapsed = time.monotonic() - wall0
            rss_samples.append(_rss_mb())
        wall_s = time.monotonic() - wall0
        cpu_s = _cpu_s() - cpu0
        probe.stop()
        witness.stop()
        half = len(rss_samples) // 2
        result = {
            "rx_fps": (store.total_frames - frames_rx0) / wall_s,
            "display_fps": (window.display.metrics.frames_shown - frames0) / wall_s,
            "max_loop_delay_ms": 1e3 * probe.max_late_s,
            "p99_loop_delay_ms": 1e3 * _percentile(probe.lateness_s.values(), 0.99),
            "p999_loop_delay_ms": 1e3 * _percentile(probe.lateness_s.values(), 0.999),
            "rss_start_mb": rss0,
            "rss_end_mb": rss_samples[-1],
            "rss_growth_second_half_mb": rss_samples[-1] - rss_samples[half],
            "backlog_max": int(max(probe.backlog.values() or [0])),
            "backlog_end": store.backlog(),
            "paint_delay_ms_median": 1e3 * statistics.median(
                probe.paint_delays_s.values() or [0.0]),
            "paint_delay_ms_p90": 1e3 * _percentile(probe.paint_delays_s.values(), 0.90),
            "paint_delay_ms_p99": 1e3 * _percentile(probe.paint_delays_s.values(), 0.99),
            "paint_delay_ms_max": 1e3 * max(probe.paint_delays_s.values() or [0.0]),
            "cpu_percent": 100.0 * cpu_s / wall_s,
            "gui_cpu_percent": 100.0 * (
                _thread_cpu_s().get(threading.get_native_id(), 0.0) - gui0) / wall_s,
            "stalls": witness.explain(probe.stalls),
            "seconds": wall_s,
        }
        window.close()
    finally:
        process.terminate()
        process.wait(timeout=10)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paper-s", type=float, default=30.0, help="paper-rate run, seconds")
    parser.add_argument("--fast-s", type=float, default=60.0, help="fast-profile run, seconds")
    parser.add_argument("--fps", type=float, default=1000.0, help="fast profile frame rate")
    parser.add_argument("--link-s", type=float, default=10.0,
                        help="link reader run (with and without gathering), seconds each")
    parser.add_argument("--profile", metavar="FILE",
                        help="write a cProfile of the GUI thread over the paper-rate run")
    parser.add_argument("--feeder", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.feeder:
        return run_feeder(args.fps)

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtWidgets import QApplication

    import eyes_of_gui.sim  # noqa: F401

    app = QApplication.instance() or QApplication([])
    assert app is not None
    median_ms, p99_ms, max_ms, slow_per_s = machine_stalls()
    print(f"bench_gui: the machine alone: a fixed piece of Python takes {median_ms:.2f} ms "
          f"median, {p99_ms:.2f} ms p99, {max_ms:.1f} ms worst; {slow_per_s:.1f} runs/s "
          "over 20 ms")
    if args.link_s > 0:
        from eyes_of_gui.protocol.gathering import GATHER_S, QUIET_GATHER_S

        print(f"bench_gui: link reader, 100 ATTITUDE/s in {LINK_PIECE_BYTES}-byte pieces at "
              f"{LINK_BAUD} baud, {args.link_s:g} s each", flush=True)
        for gather_s, quiet_s in ((0.0, 0.0), (GATHER_S, GATHER_S), (GATHER_S, QUIET_GATHER_S)):
            r = bench_link_reader(args.link_s, gather_s, quiet_s)
            print(f"  gather {1e3 * gather_s:2.0f} ms, quiet {1e3 * quiet_s:2.0f} ms: last byte "
                  "written -> decoded median "
                  f"{r['delay_ms_median']:.2f} ms, p99 {r['delay_ms_p99']:.2f} ms, max "
                  f"{r['delay_ms_max']:.1f} ms; reader thread {r['reader_cpu_percent']:.2f} %")
        print("bench_gui: link reader, the paper's mix written whole (ATTITUDE 100/s, frame and "
              f"FLOW 4.73/s), {args.link_s:g} s each", flush=True)
        quiet = f"quiet {1e3 * QUIET_GATHER_S:.0f} ms"
        for label, predict, quiet_s in (("gather 10 ms after everything", False, GATHER_S),
                                        (f"{quiet}, frames not foreseen", False, None),
                                        (f"{quiet}, frames foreseen", True, None)):
            r = bench_link_mix(args.link_s, predict, quiet_s)
            print(f"  {label:33s}: frame written -> decoded median {r['delay_ms_median']:.2f} "
                  f"ms, p99 {r['delay_ms_p99']:.2f} ms, max {r['delay_ms_max']:.1f} ms; reader "
                  f"thread {r['reader_cpu_percent']:.2f} %")
    if args.paper_s <= 0 and args.fast_s <= 0:
        return 0
    with tempfile.TemporaryDirectory() as settings_dir:
        if args.paper_s > 0:
            print(f"bench_gui: paper rate, {args.paper_s:g} s (after {WARMUP_S:g} s warm-up)",
                  flush=True)
            paper = bench_paper(settings_dir, args.paper_s, args.profile)
            print(f"  CPU used by the app          {paper['cpu_percent']:6.2f} % of one core "
                  f"(target < 8 %); GUI thread {paper['gui_cpu_percent']:.2f} %, the rest is the "
                  "link's reader")
            print(f"  ... with View > Economy redraw {paper['economy_cpu_percent']:4.2f} % of one "
                  "core (numbers and plots twice a second)")
            print(f"  frames displayed             {paper['display_fps']:6.2f} /s")
            print(f"  last byte -> painted, median {paper['paint_delay_ms_median']:6.1f} ms")
            print(f"  worst event-loop delay       {paper['max_loop_delay_ms']:6.1f} ms")
        if args.fast_s <= 0:
            return 0
        print(f"bench_gui: fast profile at {args.fps:g} stereo frames/s, {args.fast_s:g} s",
              flush=True)
        fast = bench_fast(settings_dir, args.fast_s, args.fps)
        print(f"  frames received              {fast['rx_fps']:7.1f} /s")
        print(f"  frames displayed             {fast['display_fps']:7.1f} /s")
        print(f"  worst event-loop delay       {fast['max_loop_delay_ms']:7.1f} ms "
              f"(p99 {fast['p99_loop_delay_ms']:.1f} ms, p99.9 {fast['p999_loop_delay_ms']:.1f} ms;"
              " target < 50 ms)")
        print(f"  memory (RSS)                 {fast['rss_start_mb']:7.1f} -> "
              f"{fast['rss_end_mb']:.1f} MB, second half {fast['rss_growth_second_half_mb']:+.1f}"
              " MB (target: no growth)")
        print(f"  telemetry backlog            max {fast['backlog_max']}, end "
              f"{fast['backlog_end']} items (target: no growth)")
        print(f"  last byte -> painted         median {fast['paint_delay_ms_median']:.1f} ms, "
              f"p90 {fast['paint_delay_ms_p90']:.1f} ms, p99 {fast['paint_delay_ms_p99']:.1f} ms, "
              f"max {fast['paint_delay_ms_max']:.1f} ms (target < 20 ms)")
        print(f"  CPU used by the app          {fast['cpu_percent']:7.1f} % of one core "
              f"(GUI thread {fast['gui_cpu_percent']:.1f} %)")
        print(f"  stalls over {1e3 * STALL_S:.0f} ms            {len(fast['stalls'])}"
              + "".join(f"\n    {line}" for line in fast["stalls"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
