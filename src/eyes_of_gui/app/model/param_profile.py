"""Parameter profiles on the PC: a JSON file of a device's parameters and PID gains (no Qt).

A profile names the device it was saved from (name, firmware, protocol version), the values by
parameter name and the three axes' PID gains in STorM32 steps::

    {"format": "eyes-of-parameter-profile", "version": 1, "saved": "2026-01-01T12:00:00",
     "device": {"name": "Eyes OF", "firmware": "1.1.0", "protocol": "1.1"},
     "params": {"SPEED_LIMIT_DPS": 40, ...},
     "pids": {"pitch": {"kp_centi": 400, "ki": 100, "kd_tenthousandths": 500}, ...}}

``plan_profile`` matches a profile to the device connected now: by name, only parameters that
device lists; a value outside its range refuses the whole profile (nothing is clamped). GUI
thread (small files, read and written at once).
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from eyes_of_gui.app.model.param_table import (
    DeviceParams,
    PidSteps,
    pid_in_range,
    pid_text,
)
from eyes_of_gui.protocol.messages import PID_LIMITS, Axis

FORMAT = "eyes-of-parameter-profile"
VERSION = 1
SUFFIX = ".eofparams.json"
_PID_KEYS = ("kp_centi", "ki", "kd_tenthousandths")


class ProfileError(ValueError):
    """A file that is not a profile this program can read; the message says why."""


@dataclass(frozen=True)
class DeviceName:
    """Which device a profile was saved from."""

    name: str
    firmware: str
    protocol: str

    def __str__(self) -> str:
        return f"{self.name} firmware {self.firmware} (protocol {self.protocol})"

    def same_device(self, other: DeviceName) -> bool:
        return (self.name, self.firmware) == (other.name, other.firmware)


@dataclass(frozen=True)
class Profile:
    device: DeviceName
    params: dict[str, int]
    pids: dict[Axis, PidSteps]
    saved: str = ""


def write_profile(path: str | os.PathLike[str], profile: Profile) -> None:
    """Write ``profile`` whole (a temporary file, then a rename); ``OSError`` if it can't."""
    path = Path(path)
    data = {
        "format": FORMAT, "version": VERSION,
        "saved": profile.saved or datetime.now().isoformat(timespec="seconds"),
        "device": {"name": profile.device.name, "firmware": profile.device.firmware,
                   "protocol": profile.device.protocol},
        "params": dict(profile.params),
        "pids": {axis.name.lower(): dict(zip(_PID_KEYS, steps, strict=True))
                 for axis, steps in sorted(profile.pids.items())},
    }
    fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as file:
            file.write(json.dumps(data, indent=1) + "\n")
        Path(temporary).replace(path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _whole(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProfileError(f"{what} is {value!r}, not a whole number")
    return value


def read_profile(path: str | os.PathLike[str]) -> Profile:
    """The profile in ``path``; ``ProfileError`` saying why when it is not one."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ProfileError(f"{path.name}: can't be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ProfileError(f"{path.name} is not a parameter profile (not JSON: {exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ProfileError(f"{path.name} is not a parameter profile of this program")
    if data.get("version") != VERSION:
        raise ProfileError(f"{path.name} is a profile of version {data.get('version')!r}; "
                           f"this program reads version {VERSION}")
    try:
        device = data["device"]
        name = DeviceName(str(device["name"]), str(device["firmware"]),
                          str(device.get("protocol", "?")))
        params = {str(k): _whole(v, f"parameter {k}") for k, v in data["params"].items()}
        pids: dict[Axis, PidSteps] = {}
        for axis_name, gains in data.get("pids", {}).items():
            try:
                axis = Axis[str(axis_name).upper()]
            except KeyError:
                raise ProfileError(f"unknown PID axis {axis_name!r}") from None
            steps = tuple(_whole(gains[k], f"{axis_name} {k}") for k in _PID_KEYS)
            pids[axis] = (steps[0], steps[1], steps[2])
    except ProfileError as exc:
        raise ProfileError(f"{path.name}: {exc}") from None
    except (KeyError, TypeError, AttributeError) as exc:
        raise ProfileError(f"{path.name}: a profile without {exc} or of the wrong shape") from None
    return Profile(name, params, pids, str(data.get("saved", "")))


@dataclass
class ProfilePlan:
    """What loading a profile into the editors of the device connected now would do."""

    values: dict[int, int] = field(default_factory=dict)
    """Values to show in the editors, by the current device's ids."""
    pids: dict[Axis, PidSteps] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    """Parameters of the profile the current device does not list (left out)."""
    refused: list[str] = field(default_factory=list)
    """Values outside the current device's range: the profile is not loaded."""
    other_device: str = ""
    """Said when the profile was saved from another device (or firmware)."""

    @property
    def ok(self) -> bool:
        return not self.refused


def plan_profile(profile: Profile, params: DeviceParams, device: DeviceName) -> ProfilePlan:
    """Match ``profile`` to the device connected now (``params``: its list, ``device``: its
    name); see ``ProfilePlan``."""
    plan = ProfilePlan()
    if not profile.device.same_device(device):
        plan.other_device = (f"this profile was saved from {profile.device}; this device is "
                             f"{device}")
    for name, value in profile.params.items():
        entry = params.by_name(name)
        if entry is None:
            plan.skipped.append(name)
        elif not entry.contains(value):
            plan.refused.append(f"{name} = {value} is outside this device's range "
                                f"{entry.range_text}")
        else:
            plan.values[entry.param_id] = value
    limits = (f"P 0..{PID_LIMITS.kp_centi_max}, I 0..{PID_LIMITS.ki_max}, "
              f"D 0..{PID_LIMITS.kd_tenthousandths_max} steps")
    for axis, steps in profile.pids.items():
        if pid_in_range(steps):
            plan.pids[axis] = steps
        else:
            plan.refused.append(f"{axis.name.lower()} PID {pid_text(steps)} is outside "
                                f"the STorM32 ranges ({limits})")
    return plan
