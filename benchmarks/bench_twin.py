"""How fast the board twin runs the real NUCLEO image, against real time.

The twin boots the image and streams (both sensors read bit by bit, the STorM32 asked for its
attitude every 10 ms, ATTITUDE and STATUS to the host), the host draining USART2 every 10 ms
of device time. Printed: device seconds per CPU second and per wall second (above 1: faster
than the board), the instructions run, peripheral accesses and interrupts per device second,
and the sensor models' violation count. Best of ``--repeat`` runs.

    python3 dev.py bench bench_twin [--seconds 10] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

from eyes_of_gui.protocol import framing
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.twin.platform import NucleoTwin
from machine import describe_machine

DRAIN_NS = 10_000_000


def run(seconds: float) -> dict[str, float]:
    twin = NucleoTwin(EmulatorConfig())
    decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
    twin.advance_to(500_000_000)  # boot, outside the measurement
    decoder.feed(twin.read())
    machine = twin.board.machine
    start_instructions, start_interrupts = machine.instructions, machine.nvic.taken
    end_ns = twin.t_ns + round(seconds * 1e9)
    wall, cpu = time.perf_counter(), time.process_time()
    messages = 0
    while twin.t_ns < end_ns:
        twin.advance_to(min(end_ns, twin.t_ns + DRAIN_NS))
        messages += len(decoder.feed(twin.read()))
    cpu = time.process_time() - cpu
    wall = time.perf_counter() - wall
    return {
        "per_cpu_s": seconds / cpu, "per_wall_s": seconds / wall,
        "instructions": (machine.instructions - start_instructions) / seconds,
        "interrupts": (machine.nvic.taken - start_interrupts) / seconds,
        "messages": messages / seconds,
        "violations": sum(twin.sensor_violations().values()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(describe_machine())
    best = max((run(args.seconds) for _ in range(args.repeat)), key=lambda r: r["per_cpu_s"])
    print(f"board twin, {args.seconds:g} device s streaming: "
          f"{best['per_cpu_s']:.2f} device s per CPU s, {best['per_wall_s']:.2f} per wall s; "
          f"{best['instructions'] / 1e6:.1f} M instructions, {best['interrupts']:.0f} "
          f"interrupts, {best['messages']:.0f} messages per device s; "
          f"sensor violations {best['violations']}")


if __name__ == "__main__":
    main()
