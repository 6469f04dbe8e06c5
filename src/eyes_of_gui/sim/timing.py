"""Sensor readout timing: how long a frame takes and when each pixel is read (paper eq. 15).

The ADNS-2610 gives one pixel per read of its Pixel_Data register, so the microcontroller's
state machine spends ``t3`` preparing the sensor (TRIGGER FRAME), then for each pixel ``t1``
waiting and requesting it (REQ READ FRAME) and ``t2`` reading it (READING FRAME); PROCESSING
takes no extra time because the flow sums are built during the readout. One frame therefore
takes ``t_acq = (t1 + t2) * M * N + t3``: 211.3 ms, 4.732 fps with the paper's Table I.

Times are integer nanoseconds so that fast profiles (hundreds of frames per second, where a
pixel takes a few microseconds) stay exact. Pure values; used by the emulator core's thread.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import cached_property

from eyes_of_gui.protocol.framing import ABSOLUTE_MAX_PAYLOAD
from eyes_of_gui.protocol.messages import stereo_frame_payload_bytes

PAPER_T1_NS = 50_000
"""Table I: wait between two consecutive pixel reads."""
PAPER_T2_NS = 600_000
"""Table I: send the pixel request and read the pixel value."""
PAPER_T3_NS = 700_000
"""Table I: prepare the sensor to acquire pixel data and start the readout."""
ADNS2610_SIZE = 18
MAX_SENSOR_SIDE = 255
"""A STEREO_FRAME gives each side in one byte."""

FAST_DEFAULT_FPS = 500.0
FAST_MIN_T3_NS = 20_000
"""Shortest frame preparation a fast profile keeps (the remainder of the frame goes there)."""
FAST_T1_FRACTION = 0.1
"""Share of a fast profile's pixel slot spent waiting (t1); the rest is the read (t2)."""


class FsmState(enum.IntEnum):
    """The firmware's acquisition state machine (paper Fig. 5)."""

    SENSOR_RESET = 0
    TRIGGER_FRAME = 1
    REQ_READ_FRAME = 2
    READING_FRAME = 3
    PROCESSING = 4


def check_sensor_size(width: int, height: int) -> None:
    """Refuse a sensor the flow can't use (under 3x3) or a STEREO_FRAME can't carry."""
    if width < 3 or height < 3:
        raise ValueError(f"sensor must be at least 3x3 pixels, got {width}x{height}")
    if (width > MAX_SENSOR_SIDE or height > MAX_SENSOR_SIDE
            or stereo_frame_payload_bytes(width, height) > ABSOLUTE_MAX_PAYLOAD):
        raise ValueError(f"a {width}x{height} stereo frame does not fit one protocol frame "
                         f"({ABSOLUTE_MAX_PAYLOAD} bytes at most: up to about 180x180)")


@dataclass(frozen=True)
class SensorTiming:
    """Readout timing of one frame, and the sensor geometry it applies to."""

    name: str
    width: int
    height: int
    t1_ns: int
    t2_ns: int
    t3_ns: int

    def __post_init__(self) -> None:
        check_sensor_size(self.width, self.height)
        if min(self.t1_ns, self.t2_ns, self.t3_ns) < 0 or self.t1_ns + self.t2_ns <= 0:
            raise ValueError("timing intervals must be non-negative and a pixel must take time")

    @property
    def pixel_count(self) -> int:
        return self.width * self.height

    @cached_property
    def pixel_period_ns(self) -> int:
        """t1 + t2: one REQ READ FRAME plus one READING FRAME."""
        return self.t1_ns + self.t2_ns

    @cached_property
    def frame_ns(self) -> int:
        """Eq. 15: t_acq = (t1 + t2) * M * N + t3."""
        return self.pixel_period_ns * self.pixel_count + self.t3_ns

    @property
    def frame_s(self) -> float:
        return self.frame_ns * 1e-9

    @property
    def fps(self) -> float:
        """Eq. 16: 1 / t_acq."""
        return 1e9 / self.frame_ns

    def pixel_read_offset_ns(self, index: int) -> int:
        """When pixel ``index`` (0-based, row-major) is latched, from the frame's start.

        The value is taken at the start of its READING FRAME phase; the ADNS-2610 answers each
        read from its latest internal frame, so every pixel sees the scene at its own instant.
        """
        return self.t3_ns + index * self.pixel_period_ns + self.t1_ns

    def pixels_read_by(self, offset_ns: int) -> int:
        """How many pixels have been latched ``offset_ns`` after the frame started."""
        if offset_ns < self.t3_ns + self.t1_ns:
            return 0
        done = (offset_ns - self.t3_ns - self.t1_ns) // self.pixel_period_ns + 1
        return min(int(done), self.pixel_count)

    def state_at(self, offset_ns: int) -> FsmState:
        """The state machine's state ``offset_ns`` into a frame (PROCESSING at its very end)."""
        if offset_ns < self.t3_ns:
            return FsmState.TRIGGER_FRAME
        if offset_ns >= self.frame_ns:
            return FsmState.PROCESSING
        within = (offset_ns - self.t3_ns) % self.pixel_period_ns
        return FsmState.REQ_READ_FRAME if within < self.t1_ns else FsmState.READING_FRAME


def paper_timing() -> SensorTiming:
    """The paper's ADNS-2610 readout (Table I): 18x18 pixels, 211.3 ms per frame."""
    return SensorTiming("paper", ADNS2610_SIZE, ADNS2610_SIZE, PAPER_T1_NS, PAPER_T2_NS,
                        PAPER_T3_NS)


def fast_timing(fps: float = FAST_DEFAULT_FPS, width: int = ADNS2610_SIZE,
                height: int | None = None) -> SensorTiming:
    """A faster sensor with the same state machine: ``fps`` frames per second of WxH pixels.

    The pixel slot is the largest whole number of nanoseconds that fits; what is left of the
    frame goes to t3, so the frame period is exactly ``round(1e9 / fps)`` ns.
    """
    height = width if height is None else height
    check_sensor_size(width, height)
    if not 0.0 < fps <= 20_000.0:
        raise ValueError(f"fps must be in (0, 20000], got {fps}")
    frame_ns = round(1e9 / fps)
    pixels = width * height
    slot_ns = (frame_ns - FAST_MIN_T3_NS) // pixels
    if slot_ns < 2:
        raise ValueError(f"{width}x{height} pixels cannot be read at {fps} fps")
    t1_ns = max(1, round(slot_ns * FAST_T1_FRACTION))
    t3_ns = frame_ns - slot_ns * pixels
    return SensorTiming("fast", width, height, t1_ns, slot_ns - t1_ns, t3_ns)
