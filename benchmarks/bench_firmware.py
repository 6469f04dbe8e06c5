"""The C firmware core: its flow and CRC against eyes_of_gui.flow's, and the emulator it runs.

1. Per-frame flow work, the readout's 324 pixel pushes and the integer solve: the C core
   (``eyes_flow_push`` x 324 + ``eyes_flow_solve``, timed over many frames inside one call)
   against ``StreamingFlow`` in Python (``push`` per pixel, as the firmware receives them, and
   ``push_many`` in one burst, numpy) + ``fixed_result``; and the
   refined method (C against ``refine_pair``). Target: C >= 20x faster than StreamingFlow.
2. CRC-32 of a STEREO_FRAME body: bitwise, one 256-word table, slice-by-4 (4 tables).
3. The clock-driven emulator at the paper's timing, tracking a walker (``bench_emulator``'s
   scenario): device seconds per wall second and per CPU second, best of N, each run in a
   process of its own. ``--baseline DIR`` runs the same scenario, alternating, with the sources
   of another checkout (``git worktree add /tmp/base COMMIT``): with its default emulator, and
   once more per ``--baseline-query`` (emulator options that tree takes, such as the
   ``firmware=c`` of a tree that also had a Python model). Target: >= 150x real time.
4. ``--fuzz-bytes N``: the sanitized self-test on N bytes per part (the big run of the fuzz the
   test suite runs on 2 MB).

    python3 dev.py bench bench_firmware [--frames 20000] [--seconds 60] [--repeat 3]
        [--baseline /tmp/base [--baseline-query firmware=c]]
        [--fuzz-bytes 50000000]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from eyes_of_gui.flow import StreamingFlow
from eyes_of_gui.flow.refined import refine_pair
from eyes_of_gui.flow.synthetic import make_pairs
from eyes_of_gui.sim.device import library
from machine import describe_machine

FLOW_TARGET_X = 20.0
EMULATOR_TARGET_X = 150.0
SOURCES = Path(__file__).resolve().parents[1] / "src"
SCENARIO = "scene=walker&path=walk&target_speed=8&amplitude=40&start=2&mode=tracking"
DRAIN_S = 0.05


def best_of(repeat: int, run) -> float:
    return min(run() for _ in range(repeat))


def flow_figures(frames: int, repeat: int) -> dict[str, float]:
    """Seconds per frame of each implementation."""
    lib = library.load()
    pairs = make_pairs(64, seed=3)
    ref, cur = pairs.references[0], pairs.currents[0]
    width, height = ref.shape[1], ref.shape[0]
    ref_c = np.ascontiguousarray(ref)
    cur_c = np.ascontiguousarray(cur)

    def c_flow() -> float:
        start = time.perf_counter()
        lib.host_bench_flow(ref_c.ctypes.data, cur_c.ctypes.data, width, height, 1, 10, frames)
        return (time.perf_counter() - start) / frames

    stream = StreamingFlow(ref)
    values = cur.ravel().tolist()
    python_frames = max(frames // 100, 50)

    def python_push() -> float:
        start = time.perf_counter()
        for _ in range(python_frames):
            stream.reset()
            for value in values:
                stream.push(value)
            stream.fixed_result()
        return (time.perf_counter() - start) / python_frames

    flat = cur.ravel()

    def python_push_many() -> float:
        start = time.perf_counter()
        for _ in range(python_frames):
            stream.reset()
            stream.push_many(flat)
            stream.fixed_result()
        return (time.perf_counter() - start) / python_frames

    refined_frames = max(frames // 20, 100)

    def c_refined() -> float:
        start = time.perf_counter()
        lib.host_bench_refined(ref_c.ctypes.data, cur_c.ctypes.data, width, height,
                               refined_frames)
        return (time.perf_counter() - start) / refined_frames

    def python_refined() -> float:
        start = time.perf_counter()
        for _ in range(python_frames):
            refine_pair(ref, cur, 1)
        return (time.perf_counter() - start) / python_frames

    return {
        "c": best_of(repeat, c_flow),
        "push": best_of(repeat, python_push),
        "push_many": best_of(repeat, python_push_many),
        "c_refined": best_of(repeat, c_refined),
        "python_refined": best_of(repeat, python_refined),
    }


def crc_figures(repeat: int) -> dict[str, float]:
    """MB/s of each CRC-32 implementation on a 686-byte STEREO_FRAME body."""
    lib = library.load()
    body = np.random.default_rng(1).integers(0, 64, 686, dtype=np.uint8)
    passes = 20000
    out = {}
    for impl, name in ((0, "bitwise"), (1, "table"), (2, "slice-by-4")):
        def run(impl: int = impl) -> float:
            start = time.perf_counter()
            lib.host_bench_crc(impl, body.ctypes.data, body.size, passes)
            return time.perf_counter() - start
        out[name] = body.size * passes / best_of(repeat, run) / 1e6
    return out


EMULATOR_RUN = """
import json, sys, time
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
query, seconds, drain = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
emu = Emulator(EmulatorConfig.from_query(query))
emu.step(1.0)
emu.write(framing.encode(m.SetParam(m.ParamId.TRACK_CONTROL, 1), 1))
emu.read()
produced = 0
wall, cpu = time.perf_counter(), time.process_time()
for _ in range(round(seconds / drain)):
    emu.step(drain)
    produced += len(emu.read())
print(json.dumps([time.perf_counter() - wall, time.process_time() - cpu, produced]))
"""
"""``seconds`` of device time drained like a host does, in the process of a source tree."""


def emulator_run(sources: Path, extra: str, seconds: float) -> tuple[float, float, int]:
    """(wall s, CPU s, bytes) of one run of the scenario with the emulator of ``sources``."""
    query = "&".join(part for part in (f"seed=1&{SCENARIO}", extra) if part)
    env = {**os.environ, "PYTHONPATH": str(sources)}
    result = subprocess.run([sys.executable, "-c", EMULATOR_RUN, query, str(seconds),
                             str(DRAIN_S)], capture_output=True, text=True, env=env, check=False)
    if result.returncode != 0:
        raise SystemExit(f"bench_firmware: the emulator of {sources} failed: "
                         f"{result.stderr.strip().splitlines()[-1:]}")
    wall, cpu, produced = json.loads(result.stdout)
    return wall, cpu, produced


def emulator_figures(seconds: float, repeat: int, runs: dict[str, tuple[Path, str]]
                     ) -> dict[str, tuple[float, float, int]]:
    """Best (wall, CPU, bytes) of each named run, the runs alternating (in reverse order every
    other round, so that no tree always runs first)."""
    best: dict[str, tuple[float, float, int]] = {}
    for round_ in range(repeat):
        order = list(runs.items())
        if round_ % 2:
            order.reverse()
        for name, (sources, extra) in order:
            wall, cpu, produced = emulator_run(sources, extra, seconds)
            previous = best.get(name)
            best[name] = (min(wall, previous[0]) if previous else wall,
                          min(cpu, previous[1]) if previous else cpu, produced)
    return best


def fuzz(fuzz_bytes: int) -> tuple[float, str]:
    firmware = Path(__file__).resolve().parents[1] / "firmware"
    built = subprocess.run(["make", "-s", "-C", str(firmware), "san"], check=False)
    if built.returncode != 0:
        raise SystemExit("bench_firmware: --fuzz-bytes needs make and gcc or clang "
                         "(sudo apt-get install gcc make)")
    binary = firmware / "build" / "san" / "eyes_selftest"
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=0"}
    start = time.perf_counter()
    result = subprocess.run([str(binary), str(fuzz_bytes)], capture_output=True, text=True,
                            env=env, check=False)
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        print(result.stdout + result.stderr, file=sys.stderr)
        raise SystemExit("the sanitized self-test failed")
    return elapsed, result.stdout


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20000, help="C frames per timing")
    parser.add_argument("--seconds", type=float, default=60.0, help="device s per emulator run")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", type=Path,
                        help="a checkout of another commit to run side by side")
    parser.add_argument("--baseline-query", action="append", default=[],
                        help="emulator options of a baseline run (repeat for several)")
    parser.add_argument("--fuzz-bytes", type=int, default=0,
                        help="also run the sanitized self-test on this many bytes per part")
    options = parser.parse_args(argv)
    try:
        library.load()
    except library.FirmwareUnavailableError as exc:
        print(f"bench_firmware: {exc}", file=sys.stderr)
        return 2
    print(f"machine: {describe_machine()}")
    max_w, max_h, core_bytes, dup = library.build_info(library.load())
    print(f"host library: EYES_MAX {max_w}x{max_h}, eyes_core {core_bytes} bytes, "
          f"{dup}-deep duplicate memory, {ctypes.sizeof(ctypes.c_void_p) * 8}-bit, -O2")
    print()
    flow = flow_figures(options.frames, options.repeat)
    print("| per-frame flow work (18x18, 324 pushes + solve) | us per frame | C is faster by |")
    print("| --- | --- | --- |")
    print(f"| C core (eyes_flow_push x 324 + eyes_flow_solve) | {flow['c'] * 1e6:.2f} | - |")
    for key, name in (("push", "StreamingFlow.push x 324 + fixed_result (Python)"),
                      ("push_many", "StreamingFlow.push_many + fixed_result (numpy)")):
        print(f"| {name} | {flow[key] * 1e6:.1f} | {flow[key] / flow['c']:.0f}x |")
    print(f"| refined: C core | {flow['c_refined'] * 1e6:.1f} | - |")
    print(f"| refined: refine_pair (numpy) | {flow['python_refined'] * 1e6:.1f} | "
          f"{flow['python_refined'] / flow['c_refined']:.0f}x |")
    ratio = flow["push"] / flow["c"]
    print(f"target: C >= {FLOW_TARGET_X:.0f}x StreamingFlow: "
          f"{'met' if ratio >= FLOW_TARGET_X else 'NOT met'} ({ratio:.0f}x pixel by pixel, "
          f"{flow['push_many'] / flow['c']:.0f}x against push_many)")
    print()
    crc = crc_figures(options.repeat)
    print("| CRC-32 of a 686-byte body | MB/s |")
    print("| --- | --- |")
    for name, rate in crc.items():
        print(f"| {name} | {rate:.0f} |")
    print()
    runs = {"this tree": (SOURCES, "")}
    if options.baseline is not None:
        for query in ["", *options.baseline_query]:
            runs[f"{options.baseline.name} {query or '(default)'}"] = (options.baseline / "src",
                                                                       query)
    figures = emulator_figures(options.seconds, options.repeat, runs)
    print(f"| emulator, paper timing, tracking a walker, {options.seconds:.0f} device s, best of "
          f"{options.repeat} | wall s | x real time (wall) | x real time (CPU) | bytes/s |")
    print("| --- | --- | --- | --- | --- |")
    for name, (wall, cpu, produced) in figures.items():
        print(f"| {name} | {wall:.2f} | **{options.seconds / wall:.0f}x** | "
              f"{options.seconds / cpu:.0f}x | {produced / options.seconds:,.0f} |")
    c_wall, c_cpu, _ = figures["this tree"]
    x_wall, x_cpu = options.seconds / c_wall, options.seconds / c_cpu
    print(f"target: the emulator >= {EMULATOR_TARGET_X:.0f}x real time: "
          f"{'met' if x_wall >= EMULATOR_TARGET_X else 'NOT met'} ({x_wall:.0f}x wall, "
          f"{x_cpu:.0f}x CPU; load average {os.getloadavg()[0]:.1f})")
    if options.fuzz_bytes:
        elapsed, output = fuzz(options.fuzz_bytes)
        print()
        print(f"sanitized self-test on {options.fuzz_bytes:,} bytes per part: {elapsed:.1f} s")
        print(output.rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
