"""What a benchmark reads off its own process: CPU, memory, a thread's CPU clock, percentiles.

All of it is read on the calling thread (Linux: ``/proc`` and POSIX thread CPU clocks). Also
how much the machine stalls a busy thread by itself, the floor of any "worst delay" figure.
"""

from __future__ import annotations

import os
import resource
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np


def percentile(values: Sequence[float], q: float) -> float:
    """The ``q`` quantile (0..1) of ``values`` (the nearest of them), NaN if there are none."""
    if len(values) == 0:
        return float("nan")
    return float(np.percentile(values, 100.0 * q, method="nearest"))


def rss_mb() -> float:
    """This process's resident memory, MB."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def process_cpu_s() -> float:
    """CPU seconds used by this process so far, all threads, user and system."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def thread_cpu_s() -> dict[int, float]:
    """CPU seconds of each thread of this process, by native thread id (Linux /proc; in clock
    ticks, 10 ms)."""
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


def thread_cpu_clock(name: str) -> Callable[[], float]:
    """The CPU clock (s, to the nanosecond) of this process's running thread named ``name``,
    as a function to call while that thread lives."""
    for thread in threading.enumerate():
        if thread.name == name and thread.ident is not None:
            clock_id = time.pthread_getcpuclockid(thread.ident)
            return lambda: time.clock_gettime(clock_id)
    raise LookupError(f"no running thread named {name!r}")


def machine_stalls(seconds: float = 5.0) -> tuple[float, float, float, float]:
    """How much this machine stalls a busy thread by itself: a fixed piece of Python, repeated.

    Returns its median, p99 and worst duration (ms) and the number of runs per second slower
    than 20 ms. On a shared virtual machine the worst case is the floor of any "worst delay"
    figure, whatever the app does.
    """
    durations = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        start = time.perf_counter()
        total = 0
        for i in range(12_000):
            total += i
        durations.append(time.perf_counter() - start)
    slow_per_s = sum(d > 0.020 for d in durations) / seconds
    return (1e3 * float(np.median(durations)), 1e3 * percentile(durations, 0.99),
            1e3 * max(durations), slow_per_s)
