"""The results of a run: one ``Result`` per rule checked, the table, the summary and the JSON.

A result has its rule's id, level and line, an outcome (pass, fail or skip), a one-line
explanation and the evidence: a few frames sent (``>``) and received (``<``), each described
and shown as shortened hex. ``table`` prints them in the spec's order of rules; ``exit_status``
is 1 when a MUST failed, else 0. Pure functions over plain values.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from eyes_of_gui.conformance.frames import printable
from eyes_of_gui.conformance.rules import HOST_ONLY, MUST, RULES

PASS = "pass"
FAIL = "fail"
SKIP = "skip"


@dataclass
class Result:
    """The outcome of one rule (one level of it) on the device."""

    rule_id: str
    level: str
    rule: str
    outcome: str
    explanation: str
    evidence: list[str] = field(default_factory=list)


@dataclass
class Report:
    """Everything a run found, and about what."""

    port: str
    device: dict[str, Any]
    results: list[Result]
    seconds: float
    notes: list[str] = field(default_factory=list)
    port_lost: bool = False
    """The port failed during the run (the CLI exits 2)."""
    other_major: str | None = None
    """The one line saying the device speaks another major version (nothing else checked)."""

    def counts(self) -> dict[str, int]:
        out = {PASS: 0, FAIL: 0, SKIP: 0}
        for result in self.results:
            out[result.outcome] += 1
        out["must_failed"] = sum(1 for r in self.results if r.outcome == FAIL and r.level == MUST)
        return out

    def unchecked(self) -> str | None:
        """Why the run proves nothing though no MUST failed: most MUST rules were skipped
        (a skip is never a pass). None when at least half of them were checked."""
        musts = [r for r in self.results if r.level == MUST and r.rule_id not in HOST_ONLY]
        skipped = [r for r in musts if r.outcome == SKIP]
        if not musts or 2 * len(skipped) <= len(musts):
            return None
        return (f"{len(skipped)} of {len(musts)} MUST rules skipped: too little was checked "
                "to call the device conforming")

    def exit_status(self) -> int:
        """1 when a MUST failed or most MUST rules were skipped, else 0."""
        return 1 if self.counts()["must_failed"] or self.unchecked() else 0

    def ordered(self) -> list[Result]:
        order = {(rule.rule_id, rule.level): n for n, rule in enumerate(RULES)}
        return sorted(self.results, key=lambda r: order.get((r.rule_id, r.level), len(order)))

    def summary(self) -> str:
        c = self.counts()
        failed = sorted({r.rule_id for r in self.results if r.outcome == FAIL})
        tail = f"; failed: {', '.join(failed)}" if failed else ""
        unchecked = self.unchecked()
        tail += f"; not conforming by default: {unchecked}" if unchecked else ""
        return (f"{len(self.results)} checks: {c[PASS]} pass, {c[FAIL]} fail "
                f"({c['must_failed']} MUST), {c[SKIP]} skip in {self.seconds:.1f} s{tail}")

    def table(self) -> str:
        """One row per result (id, level, outcome, rule), its evidence indented under it: the
        explanation, then the frames sent (``>``) and received (``<``)."""
        indent = " " * 21
        lines = [f"{'id':<5} {'level':<6} {'outcome':<7} rule",
                 f"{indent}evidence: what was seen, and the frames that show it"]
        for r in self.ordered():
            lines.append(f"{r.rule_id:<5} {r.level:<6} {r.outcome:<7} {r.rule}")
            lines.extend(f"{indent}{line}" for line in (r.explanation, *r.evidence))
        return printable_lines(lines)

    def as_json(self) -> dict[str, Any]:
        return {
            "port": self.port,
            "device": self.device,
            "seconds": round(self.seconds, 3),
            "summary": self.counts(),
            "exit_status": self.exit_status(),
            "unchecked": self.unchecked(),
            "other_major": self.other_major,
            "notes": self.notes,
            "results": [asdict(r) for r in self.ordered()],
        }

    def write_json(self, path: Path) -> None:
        path.write_text(json.dumps(self.as_json(), indent=1) + "\n", encoding="utf-8")


def printable_lines(lines: list[str]) -> str:
    """The lines joined for a terminal, whatever a device put in the texts they quote."""
    return "\n".join(printable(line) for line in lines)
