"""The device's parameter list as the parameter panel edits it (no Qt; GUI thread).

``ParamEntry`` is one parameter: id, kind, range, default, name, unit and description, from the
device's PARAM_INFO (protocol 1.1) or, for a device that can't list them (1.0), from the
documented table ``PARAMS``. ``DeviceParams`` holds the entries in the device's order with the
values and PID gains last read from it, and whether the list is the device's own.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from eyes_of_gui.protocol.messages import (
    PID_LIMITS,
    Axis,
    Param,
    ParamInfo,
    ParamKind,
    PidValues,
    SetPid,
)

MAX_ENUM_CHOICES = 64
"""An ENUM with more values than this is edited as a number."""
_ENUM_PART = re.compile(r"^\s*(-?\d+)\s*:\s*(.*\S)\s*$")

PidSteps = tuple[int, int, int]
"""One axis' gains in STorM32 steps: (kp_centi, ki, kd_tenthousandths)."""


def enum_names(description: str) -> dict[int, str]:
    """The value names a description gives as ``"0: fixed ...; 1: frame to frame"``."""
    names: dict[int, str] = {}
    for part in description.split(";"):
        match = _ENUM_PART.match(part)
        if match:
            names[int(match.group(1))] = match.group(2)
    return names


@dataclass(frozen=True)
class ParamEntry:
    """One parameter of the device's list: what it is and which values SET_PARAM accepts."""

    param_id: int
    name: str
    kind: ParamKind
    minimum: int
    maximum: int
    default: int | None
    """None when the device did not say (the documented default is shown for a 1.0 device)."""
    unit: str
    description: str

    @classmethod
    def from_info(cls, info: ParamInfo) -> ParamEntry:
        try:
            kind = ParamKind(info.kind)
        except ValueError:
            kind = ParamKind.INT  # a kind of a newer protocol: a number is always editable
        return cls(info.param_id, info.name, kind, info.minimum, info.maximum, info.default,
                   info.unit, info.description)

    @classmethod
    def from_documented(cls, param: Param) -> ParamEntry:
        return cls(param.param_id, param.name, param.kind, param.minimum, param.maximum,
                   param.default, param.unit, param.description)

    def contains(self, value: int) -> bool:
        return self.minimum <= value <= self.maximum

    @property
    def choices(self) -> dict[int, str] | None:
        """For an ENUM with a small range: every value, with the description's name for it."""
        if self.kind is not ParamKind.ENUM or self.maximum - self.minimum >= MAX_ENUM_CHOICES:
            return None
        names = enum_names(self.description)
        return {v: names.get(v, "") for v in range(self.minimum, self.maximum + 1)}

    @property
    def unit_text(self) -> str:
        """The unit worth showing beside a number ("" for enum, bool and plain counts)."""
        return self.unit if self.unit not in ("enum", "bool", "1") else ""

    @property
    def range_text(self) -> str:
        return f"{self.minimum}..{self.maximum} {self.unit_text}".strip()

    def value_text(self, value: int) -> str:
        """How a value is said: ``on``, ``1 (predictive (alpha-beta))``, ``40 deg/s``."""
        if self.kind is ParamKind.BOOL:
            return "on" if value else "off"
        choices = self.choices
        if choices is not None and choices.get(value):
            return f"{value} ({choices[value]})"
        return f"{value} {self.unit_text}".strip()

    def tooltip(self) -> str:
        default = f", default {self.value_text(self.default)}" if self.default is not None else ""
        return (f"{self.name} (id {self.param_id}): {self.description}\n"
                f"range {self.range_text}{default}")


@dataclass
class DeviceParams:
    """The parameter list and the values in force last read from the device."""

    entries: list[ParamEntry] = field(default_factory=list)
    values: dict[int, int] = field(default_factory=dict)
    """Value in force on the device, by id (as last read or answered)."""
    pids: dict[Axis, PidSteps] = field(default_factory=dict)
    """PID gains in force on the device, by axis (as last read or answered)."""
    documented: bool = False
    """The list is ``PARAMS`` (the device can't list its own), restricted to the ids it
    answered."""

    def entry(self, param_id: int) -> ParamEntry | None:
        return next((e for e in self.entries if e.param_id == param_id), None)

    def by_name(self, name: str) -> ParamEntry | None:
        return next((e for e in self.entries if e.name == name), None)

    def note_pid(self, values: PidValues) -> None:
        try:
            axis = Axis(values.axis)
        except ValueError:
            return
        self.pids[axis] = (values.kp_centi, values.ki, values.kd_tenthousandths)


def pid_steps(command: SetPid) -> PidSteps:
    return command.kp_centi, command.ki, command.kd_tenthousandths


def pid_in_range(steps: PidSteps) -> bool:
    """Whether SET_PID accepts these steps (``PID_LIMITS``)."""
    kp, ki, kd = steps
    return (0 <= kp <= PID_LIMITS.kp_centi_max and 0 <= ki <= PID_LIMITS.ki_max
            and 0 <= kd <= PID_LIMITS.kd_tenthousandths_max)


def pid_text(steps: PidSteps) -> str:
    kp, ki, kd = steps
    return f"P {kp / 100:.2f}  I {ki}  D {kd / 10000:.4f}"
