"""Hostile input for the C core, under AddressSanitizer and UBSan: the decoder takes millions
of random and mutated bytes without a fault and never delivers a corrupted command, and the
whole core answers every intact command frame exactly once (firmware/tests/selftest.c).
``benchmarks/bench_firmware.py --fuzz-bytes N`` runs a bigger one."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from eyes_of_gui.sim.device import library

SELFTEST = library.FIRMWARE_DIR / "build" / "san" / "eyes_selftest"
FUZZ_BYTES = 2_000_000


def run_selftest(fuzz_bytes: int, timeout_s: float = 300) -> subprocess.CompletedProcess:
    """Build the sanitized self-test if needed and run it on ``fuzz_bytes`` of input."""
    library.build("san")
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0",
           "UBSAN_OPTIONS": "print_stacktrace=1"}
    return subprocess.run([str(SELFTEST), str(fuzz_bytes)], capture_output=True, text=True,
                          timeout=timeout_s, env=env, check=False)


def test_millions_of_hostile_bytes_under_the_sanitizers():
    if shutil.which("make") is None or library._compiler() is None:
        pytest.skip(library.INSTALL_HINT)
    if not (library.FIRMWARE_DIR / "Makefile").is_file():
        pytest.skip("no firmware/ sources here")
    result = run_selftest(FUZZ_BYTES)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "selftest: passed" in result.stdout
    decoder, core_1_1, core_1_0 = result.stdout.splitlines()[:3]
    assert "none corrupted" in decoder and "intact frames all delivered" in decoder
    assert int(decoder.split()[1]) >= FUZZ_BYTES
    assert "intact and answered" in core_1_1 and "intact and answered" in core_1_0
