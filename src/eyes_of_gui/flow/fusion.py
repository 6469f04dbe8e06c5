"""Fusion of the two cameras' flow vectors (paper section IV-C, Fig. 7).

The two sensors are coplanar and aligned along x, so a translation of the scene moves both
images alike while a rotation about the platform's x axis moves them vertically in opposite
senses. Hence:

- fused flow = mean of the two vectors, ``(v_left + v_right) / 2``;
- rotation = ``dy_left - dy_right`` (pixels of differential vertical flow; the sign follows the
  paper: positive when the left image moves toward increasing row faster than the right one).

When one side is invalid, the fused translation is the valid side's vector (``source`` says
which) and the rotation cannot be measured: it is 0.0 with ``rotation_valid`` False. When both
are invalid, everything is 0.0 and ``valid`` is False. Runs on the caller's thread; pure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

__all__ = ["FlowVector", "StereoFlow", "fuse_stereo"]


class FlowVector(Protocol):
    """Anything with a flow vector and its validity: ``FlowEstimate`` and ``FixedFlow`` are."""

    @property
    def dx(self) -> float: ...

    @property
    def dy(self) -> float: ...

    @property
    def valid(self) -> bool: ...


@dataclass(frozen=True)
class StereoFlow:
    """Fused flow (pixels, same sign convention as ``FlowEstimate``) and rotation about the x
    axis (pixels); ``source`` is "both", "left", "right" or "none"."""

    dx: float
    dy: float
    rotation: float
    valid: bool
    left_valid: bool
    right_valid: bool
    source: str
    rotation_valid: bool = False


def fuse_stereo(left: FlowVector, right: FlowVector) -> StereoFlow:
    """Combine the left and right cameras' flow as the firmware does (see module docstring)."""
    left_ok = bool(left.valid)
    right_ok = bool(right.valid)
    if left_ok and right_ok:
        return StereoFlow(
            dx=0.5 * (left.dx + right.dx),
            dy=0.5 * (left.dy + right.dy),
            rotation=left.dy - right.dy,
            valid=True,
            left_valid=True,
            right_valid=True,
            source="both",
            rotation_valid=True,
        )
    if left_ok or right_ok:
        side = left if left_ok else right
        return StereoFlow(
            dx=float(side.dx),
            dy=float(side.dy),
            rotation=0.0,
            valid=True,
            left_valid=left_ok,
            right_valid=right_ok,
            source="left" if left_ok else "right",
        )
    return StereoFlow(0.0, 0.0, 0.0, False, False, False, "none")
