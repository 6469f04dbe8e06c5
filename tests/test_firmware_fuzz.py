"""Hostile input for the C core, under AddressSanitizer and UBSan: the decoder takes millions
of random and mutated bytes without a fault and never delivers a corrupted command, and the
whole core answers every intact command frame exactly once (firmware/tests/selftest.c).
``benchmarks/bench_firmware.py --fuzz-bytes N`` runs a bigger one."""

from __future__ import annotations

import importlib.util
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SELFTEST = ROOT / "firmware" / "build" / "san" / "eyes_selftest"
FUZZ_BYTES = 2_000_000


def _dev():
    spec = importlib.util.spec_from_file_location("dev_entry_point", ROOT / "dev.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_selftest(fuzz_bytes: int, timeout_s: float = 300) -> subprocess.CompletedProcess:
    """Build the sanitized self-test if needed (``make -C firmware san``, with gcc or clang:
    the skip says so without them) and run it on ``fuzz_bytes`` of input."""
    dev = _dev()
    compiler = dev.sanitizing_compiler()
    if compiler is None:
        pytest.skip(f"no gcc or clang with make, so no sanitizers ({dev.FIRMWARE_HINT})")
    assert dev.make_firmware(("san",), compiler) == 0
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0",
           "UBSAN_OPTIONS": "print_stacktrace=1"}
    return subprocess.run([str(SELFTEST), str(fuzz_bytes)], capture_output=True, text=True,
                          timeout=timeout_s, env=env, check=False)


def test_millions_of_hostile_bytes_under_the_sanitizers():
    result = run_selftest(FUZZ_BYTES)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "selftest: passed" in result.stdout
    decoder, core_1_1, core_1_0 = result.stdout.splitlines()[:3]
    assert "none corrupted" in decoder and "intact frames all delivered" in decoder
    assert int(decoder.split()[1]) >= FUZZ_BYTES
    assert "intact and answered" in core_1_1 and "intact and answered" in core_1_0
