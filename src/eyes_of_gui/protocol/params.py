"""The device's documented parameters (GET_PARAM / SET_PARAM, ``docs/protocol.md`` section 12).

``PARAMS`` maps each id to its name, unit, accepted range and default; the emulator enforces
them and the spec's parameter table is rendered from them. Immutable values, any thread.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class ParamId(enum.IntEnum):
    """Ids of the documented parameters (GET_PARAM / SET_PARAM)."""

    FLOW_DREF = 1
    TRACK_GAIN_PERMILLE = 2
    SPEED_LIMIT_DPS = 3
    PITCH_LIMIT_DEG = 4
    ROLL_LIMIT_DEG = 5
    YAW_LIMIT_DEG = 6
    FRAME_STREAM_DIVIDER = 7
    FLOW_METHOD = 8
    ATTITUDE_PERIOD_MS = 9
    STATUS_PERIOD_MS = 10


@dataclass(frozen=True, slots=True)
class Param:
    """One documented device parameter: its id, unit and the values the device accepts."""

    param_id: int
    name: str
    unit: str
    minimum: int
    maximum: int
    default: int
    description: str

    def contains(self, value: int) -> bool:
        """Whether ``value`` is accepted by SET_PARAM (otherwise NAK OUT_OF_RANGE)."""
        return self.minimum <= value <= self.maximum


PARAMS: dict[int, Param] = {
    p.param_id: p
    for p in (
        Param(ParamId.FLOW_DREF, "FLOW_DREF", "px", 1, 4, 1,
              "reference displacement dx_ref = dy_ref of the interpolation algorithm"),
        Param(ParamId.TRACK_GAIN_PERMILLE, "TRACK_GAIN_PERMILLE", "1/1000", 0, 2000, 500,
              "fraction of the fused flow turned into a gimbal correction per frame"),
        Param(ParamId.SPEED_LIMIT_DPS, "SPEED_LIMIT_DPS", "deg/s", 0, 100, 40,
              "largest gimbal setpoint speed (STorM32 RC speed limit)"),
        Param(ParamId.PITCH_LIMIT_DEG, "PITCH_LIMIT_DEG", "deg", 0, 120, 120,
              "pitch setpoint is clamped to +-this"),
        Param(ParamId.ROLL_LIMIT_DEG, "ROLL_LIMIT_DEG", "deg", 0, 45, 45,
              "roll setpoint is clamped to +-this"),
        Param(ParamId.YAW_LIMIT_DEG, "YAW_LIMIT_DEG", "deg", 0, 180, 180,
              "yaw setpoint is clamped to +-this"),
        Param(ParamId.FRAME_STREAM_DIVIDER, "FRAME_STREAM_DIVIDER", "frames", 0, 100, 1,
              "send every n-th STEREO_FRAME (0: none); flow is computed on every frame"),
        Param(ParamId.FLOW_METHOD, "FLOW_METHOD", "enum", 0, 1, 0,
              "0: the paper's one-step interpolation; 1: refined (accurate up to 2 px)"),
        Param(ParamId.ATTITUDE_PERIOD_MS, "ATTITUDE_PERIOD_MS", "ms", 0, 1000, 10,
              "ATTITUDE stream period (0: off)"),
        Param(ParamId.STATUS_PERIOD_MS, "STATUS_PERIOD_MS", "ms", 0, 10000, 200,
              "STATUS stream period (0: only on change)"),
    )
}
PARAMS_BY_NAME: dict[str, Param] = {p.name: p for p in PARAMS.values()}
