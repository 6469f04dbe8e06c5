"""docs/reliability.md names a test for every fault it lists: each must exist."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST_REFERENCE = re.compile(r"`(tests/[\w/]+\.py)::(\w+)`")


def test_every_test_the_fault_matrix_names_exists():
    text = (ROOT / "docs" / "reliability.md").read_text(encoding="utf-8")
    references = TEST_REFERENCE.findall(text)
    assert len(references) >= 30
    missing = [f"{path}::{name}" for path, name in references
               if not (ROOT / path).is_file()
               or not re.search(rf"^def {name}\(", (ROOT / path).read_text(encoding="utf-8"),
                                re.MULTILINE)]
    assert not missing, f"docs/reliability.md names tests that do not exist: {missing}"
