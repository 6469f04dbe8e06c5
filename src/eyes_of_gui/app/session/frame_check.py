"""Whether the frames a device sends keep protocol.md section 4 (S-5), said once (no Qt).

The app draws a STEREO_FRAME in the size it carries and a pixel above the sensor's range at full
white; section 4 also promises it reports such a device as non-conforming. ``FrameCheck`` holds
the geometry the device's HELLO_REPLY gave and turns the first frame that breaks it into one
line for the console and the status bar; after that it stays quiet until the next connection.
Runs on the GUI thread.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eyes_of_gui.protocol.messages import StereoFrame


def frame_problem(frame: StereoFrame, width: int, height: int, bits: int) -> str | None:
    """What in ``frame`` breaks S-5 for a device of that geometry, or None."""
    shape = frame.left.pixels.shape
    if shape != (height, width) or frame.right.pixels.shape != (height, width):
        return f"its size is {shape[1]}x{shape[0]}, HELLO_REPLY said {width}x{height}"
    top = (1 << bits) - 1
    highest = int(max(np.max(frame.left.pixels, initial=0), np.max(frame.right.pixels, initial=0)))
    if highest > top:
        return f"a pixel of {highest}, above {top} ({bits} bits: drawn white)"
    return None


@dataclass
class FrameCheck:
    """The first non-conforming frame of a connection, as a line to show."""

    geometry: tuple[int, int, int] | None = None
    """Width, height and sensor bits from HELLO_REPLY (None: not known, nothing checked)."""
    reported: bool = False

    def expect(self, width: int, height: int, bits: int) -> None:
        """A new device (or the same one again): check its frames afresh."""
        self.geometry = (width, height, bits)
        self.reported = False

    def check(self, frame: StereoFrame | None) -> str | None:
        """The line to show for ``frame``, once per connection; None when there is nothing."""
        if frame is None or self.geometry is None or self.reported:
            return None
        problem = frame_problem(frame, *self.geometry)
        if problem is None:
            return None
        self.reported = True
        return (f"the device is not conforming (protocol.md section 4, S-5): STEREO_FRAME "
                f"{frame.frame_id}: {problem}")
