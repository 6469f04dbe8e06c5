"""The firmware's integer units: microseconds on the wire, centidegrees, 1/256 px.

A value is rounded half away from zero, as the microcontroller's ``lround`` does; an integer
quotient uses ``flow.fixed.round_divide``, the same rule in one integer division. Pure
functions, any thread.
"""

from __future__ import annotations

import math

NS_PER_US = 1000
"""Device time is kept in nanoseconds; the wire carries microseconds."""


def round_half_away(value: float) -> int:
    """``value`` rounded to the nearest integer, halves away from zero."""
    return math.floor(abs(value) + 0.5) * (1 if value >= 0 else -1)
