"""How many times faster than real time the clock-driven emulator runs the tracking scenario.

The scenario is the ``track`` experiment's: a person walks across the field at 1.5 m and 8
deg/s while the platform tracks them (reference frame, flow per frame, control law, RC frames,
10 ms attitude, status), the host draining the UART every 50 ms of device time. It runs on
one thread with no pacing (the device is the C core, the physics Python), once with the
paper's timing (4.73 fps) and once with the fast profile at 500 frames/s, and the best of
several runs is compared with the device time it covered. ``--profile`` adds where the time
goes (cProfile, by module).

    python3 dev.py bench bench_emulator [--seconds 60] [--fast-seconds 4] [--repeat 3] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from collections import defaultdict

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from machine import describe_machine

TARGET_PAPER_X = 100.0
DRAIN_S = 0.05
SCENARIO = "scene=walker&path=walk&target_speed=8&amplitude=40&start=2"


def machine() -> str:
    return describe_machine()


def build(timing: str, seed: int) -> Emulator:
    query = f"seed={seed}&{SCENARIO}"
    if timing == "fast":
        query += "&timing=fast&fps=500"
    emu = Emulator(EmulatorConfig.from_query(query))
    emu.step(1.0)
    emu.write(framing.encode(m.SetTracking(True), 1))
    emu.read()
    return emu


def run(emu: Emulator, seconds: float) -> tuple[float, float, int]:
    """(wall s, CPU s, bytes) for ``seconds`` of device time, drained like a host does."""
    steps = round(seconds / DRAIN_S)
    produced = 0
    wall = time.perf_counter()
    cpu = time.process_time()
    for _ in range(steps):
        emu.step(DRAIN_S)
        produced += len(emu.read())
    return time.perf_counter() - wall, time.process_time() - cpu, produced


def measure(timing: str, seconds: float, repeat: int, seed: int) -> dict[str, float]:
    best_wall = best_cpu = float("inf")
    produced = 0
    frames = 0
    for _ in range(repeat):
        emu = build(timing, seed)
        first = emu.frame_id
        wall, cpu, produced = run(emu, seconds)
        frames = emu.frame_id - first
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    return {
        "seconds": seconds, "wall": best_wall, "cpu": best_cpu, "bytes": produced,
        "frames": frames, "x_wall": seconds / best_wall, "x_cpu": seconds / best_cpu,
    }


def profile(timing: str, seconds: float, seed: int) -> None:
    emu = build(timing, seed)
    profiler = cProfile.Profile()
    profiler.enable()
    run(emu, seconds)
    profiler.disable()
    stats = pstats.Stats(profiler)
    by_module: dict[str, float] = defaultdict(float)
    total = 0.0
    for (filename, _line, _name), (_cc, _nc, tottime, _ct, _callers) in stats.stats.items():
        key = filename.split("src/eyes_of_gui/")[-1] if "eyes_of_gui" in filename else (
            "numpy" if "numpy" in filename else "python builtins and stdlib")
        by_module[key] += tottime
        total += tottime
    print(f"\nwhere the time goes ({timing} timing, cProfile, own time by module):")
    for key, value in sorted(by_module.items(), key=lambda kv: -kv[1])[:12]:
        print(f"  {value / total:6.1%}  {key}")


def _x(factor: float) -> str:
    return f"{factor:.1f}x" if factor < 10 else f"{factor:.0f}x"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0,
                        help="device seconds of the paper-timing run")
    parser.add_argument("--fast-seconds", type=float, default=4.0,
                        help="device seconds of the 500 frames/s run")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test)")
    args = parser.parse_args()
    if args.quick:
        args.seconds, args.fast_seconds, args.repeat = 5.0, 0.5, 1
    print(f"machine: {machine()}")
    print(f"scenario: {SCENARIO}, tracking on, host drains every {DRAIN_S * 1000:g} ms")
    print(f"best of {args.repeat} runs\n")
    print("| timing | device s | frames | wall s | x real time (wall) | x real time (CPU) | "
          "bytes/s |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    results = {}
    for timing, seconds in (("paper", args.seconds), ("fast", args.fast_seconds)):
        r = measure(timing, seconds, args.repeat, args.seed)
        results[timing] = r
        label = "paper (4.73 fps)" if timing == "paper" else "fast (500 fps, 18x18)"
        print(f"| {label} | {seconds:g} | {r['frames']} | {r['wall']:.3f} | "
              f"**{_x(r['x_wall'])}** | {_x(r['x_cpu'])} | {r['bytes'] / seconds:,.0f} |")
    paper = results["paper"]
    verdict = "met" if paper["x_wall"] >= TARGET_PAPER_X else "NOT met"
    print(f"\ntarget: paper timing at least {TARGET_PAPER_X:g}x real time: {verdict} "
          f"({paper['x_wall']:.0f}x wall, {paper['x_cpu']:.0f}x CPU)")
    if args.profile:
        profile("paper", min(args.seconds, 20.0), args.seed)
        profile("fast", min(args.fast_seconds, 2.0), args.seed)


if __name__ == "__main__":
    main()
