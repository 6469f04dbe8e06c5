"""The device's documented parameters (GET_PARAM / SET_PARAM, ``docs/protocol.md`` section 12).

``PARAMS`` maps each id to its name, kind, unit, accepted range and default; the emulator
enforces them, describes them in PARAM_INFO, and the spec's parameter table is rendered from
them. Immutable values, any thread.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from eyes_of_gui.protocol.codes import ParamKind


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
    FLOW_REFERENCE = 11
    FLOW_APERTURE_K = 12
    MOTOR_PITCH_ON = 13
    MOTOR_ROLL_ON = 14
    MOTOR_YAW_ON = 15
    TRACK_CONTROL = 16
    TRACK_ALPHA_PERMILLE = 17
    TRACK_BETA_PERMILLE = 18
    TRACK_LEAD_MS = 19
    TRACK_RENEW_PERMILLE = 20
    TRACK_ROLL_PERMILLE = 21
    TRACK_SLEW_DPS = 22
    LENS_FOV_CDEG = 23
    TRACK_TARGET = 24
    TRACK_REGION_LEAD_MS = 25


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
    """One line, at most 64 bytes: it travels in PARAM_INFO."""
    kind: ParamKind = ParamKind.INT

    def contains(self, value: int) -> bool:
        """Whether ``value`` is accepted by SET_PARAM (otherwise NAK OUT_OF_RANGE)."""
        return self.minimum <= value <= self.maximum


PARAMS: dict[int, Param] = {
    p.param_id: p
    for p in (
        Param(ParamId.FLOW_DREF, "FLOW_DREF", "px", 1, 4, 1,
              "reference shift dx_ref = dy_ref of the interpolation"),
        Param(ParamId.TRACK_GAIN_PERMILLE, "TRACK_GAIN_PERMILLE", "1/1000", 0, 2000, 500,
              "share of the fused flow corrected per frame"),
        Param(ParamId.SPEED_LIMIT_DPS, "SPEED_LIMIT_DPS", "deg/s", 0, 100, 40,
              "largest gimbal setpoint speed (STorM32 RC speed limit; 0: none)"),
        Param(ParamId.PITCH_LIMIT_DEG, "PITCH_LIMIT_DEG", "deg", 0, 120, 120,
              "pitch setpoint is clamped to +-this"),
        Param(ParamId.ROLL_LIMIT_DEG, "ROLL_LIMIT_DEG", "deg", 0, 45, 45,
              "roll setpoint is clamped to +-this"),
        Param(ParamId.YAW_LIMIT_DEG, "YAW_LIMIT_DEG", "deg", 0, 180, 180,
              "yaw setpoint is clamped to +-this"),
        Param(ParamId.FRAME_STREAM_DIVIDER, "FRAME_STREAM_DIVIDER", "frames", 0, 100, 1,
              "send the frames whose frame_id is a multiple of n (0: none)"),
        Param(ParamId.FLOW_METHOD, "FLOW_METHOD", "enum", 0, 1, 0,
              "0: the paper's one-step interpolation; 1: refined (to 2 px)",
              ParamKind.ENUM),
        Param(ParamId.ATTITUDE_PERIOD_MS, "ATTITUDE_PERIOD_MS", "ms", 0, 1000, 10,
              "ATTITUDE stream period (0: off)"),
        Param(ParamId.STATUS_PERIOD_MS, "STATUS_PERIOD_MS", "ms", 0, 10000, 200,
              "STATUS stream period (0: only on change)"),
        Param(ParamId.FLOW_REFERENCE, "FLOW_REFERENCE", "enum", 0, 1, 0,
              "0: fixed, from SET_REFERENCE; 1: frame to frame",
              ParamKind.ENUM),
        Param(ParamId.FLOW_APERTURE_K, "FLOW_APERTURE_K", "1", 0, 1000, 10,
              "invalid if eigenvalue ratio < 1/k; 0: only if det = 0 (paper)"),
        Param(ParamId.MOTOR_PITCH_ON, "MOTOR_PITCH_ON", "bool", 0, 1, 1,
              "pitch motor on (0: limp, to tune the other axes)", ParamKind.BOOL),
        Param(ParamId.MOTOR_ROLL_ON, "MOTOR_ROLL_ON", "bool", 0, 1, 1,
              "roll motor on (0: limp)", ParamKind.BOOL),
        Param(ParamId.MOTOR_YAW_ON, "MOTOR_YAW_ON", "bool", 0, 1, 1,
              "yaw motor on (0: limp)", ParamKind.BOOL),
        # The tracking law (docs/tracking.md): which law, the predictive law's filter gains,
        # lead, reference renewal, roll share and slew limit, and the lens model's scale.
        Param(ParamId.TRACK_CONTROL, "TRACK_CONTROL", "enum", 0, 1, 1,
              "0: paper (attitude + gain x flow); 1: predictive (alpha-beta)",
              ParamKind.ENUM),
        Param(ParamId.TRACK_ALPHA_PERMILLE, "TRACK_ALPHA_PERMILLE", "1/1000", 0, 1000, 1000,
              "predictive: share of the bearing residual taken per frame"),
        Param(ParamId.TRACK_BETA_PERMILLE, "TRACK_BETA_PERMILLE", "1/1000", 0, 1000, 950,
              "predictive: rate gain (residual / frame interval)"),
        Param(ParamId.TRACK_LEAD_MS, "TRACK_LEAD_MS", "ms", 0, 1000, 75,
              "predictive: set-point lead beyond the frame's age (gimbal lag)"),
        Param(ParamId.TRACK_RENEW_PERMILLE, "TRACK_RENEW_PERMILLE", "1/1000", 0, 1000, 750,
              "new reference past this share of the flow's range (0: never)"),
        Param(ParamId.TRACK_ROLL_PERMILLE, "TRACK_ROLL_PERMILLE", "1/1000", 0, 1000, 100,
              "predictive: share of the measured rotation corrected (roll)"),
        Param(ParamId.TRACK_SLEW_DPS, "TRACK_SLEW_DPS", "deg/s", 0, 1000, 100,
              "predictive: gimbal setpoint speed limit while tracking (0: none)"),
        Param(ParamId.LENS_FOV_CDEG, "LENS_FOV_CDEG", "0.01 deg", 1000, 18000, 10000,
              "lens field of view across the width (equidistant lens)"),
        Param(ParamId.TRACK_TARGET, "TRACK_TARGET", "enum", 0, 1, 1,
              "predictive: 0 the window's flow; 1 the moving region",
              ParamKind.ENUM),
        Param(ParamId.TRACK_REGION_LEAD_MS, "TRACK_REGION_LEAD_MS", "ms", 0, 1000, 25,
              "predictive, moving region: set-point lead (gimbal lag)"),
    )
}
PARAMS_BY_NAME: dict[str, Param] = {p.name: p for p in PARAMS.values()}
