"""What a user gets besides the code: the licence, and a source archive its tests can run from.

The source archive (``python -m build --sdist``) is what ``MANIFEST.in`` adds to the package:
the tests there need ``dev.py``, the benchmarks' code, their data files and helpers.
"""

from __future__ import annotations

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib", reason="Python 3.11's TOML reader")

ROOT = Path(__file__).resolve().parents[1]
NEEDED_BY_THE_TESTS = ("dev.py", "benchmarks", "tests", "LICENSE")


def test_the_licence_the_project_declares_is_shipped():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["license"] == "MIT"
    assert project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text


def test_the_source_archive_holds_what_its_tests_need():
    lines = (ROOT / "MANIFEST.in").read_text(encoding="utf-8").splitlines()
    shipped: set[str] = set()
    for line in lines:
        words = line.split()
        if words and words[0] in ("include", "graft"):
            shipped.update(words[1:])
    missing = [path for path in NEEDED_BY_THE_TESTS if path not in shipped]
    assert not missing, f"MANIFEST.in leaves out {missing}"
    for path in shipped:
        assert (ROOT / path).exists(), f"MANIFEST.in names {path}, which does not exist"
