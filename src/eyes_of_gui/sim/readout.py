"""The sensors' readout: both image sensors read pixel by pixel along the state machine (Fig. 5).

A frame is TRIGGER FRAME (t3), then REQ READ FRAME / READING FRAME for every pixel; pixel *k*
is latched at its own instant (``SensorTiming.pixel_read_offset_ns``), so it is rendered with
the gimbal's orientation and the scene at that time: a platform moving during a frame skews
the image, as on the hardware. ``read_until`` catches the readout up to a device time and
hands each run of new pixel values to a sink (the C core's flow sums, through the host port);
``finish`` reads the last pixels and returns both sensors' frames with their registers. Runs on
the emulator core's thread.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.camera import CameraRig
from eyes_of_gui.sim.gimbal import Gimbal
from eyes_of_gui.sim.scene import Scene
from eyes_of_gui.sim.sensor import Adns2610
from eyes_of_gui.sim.timing import FsmState, SensorTiming

PixelSink = Callable[[int, np.ndarray], None]
"""Takes ``(side, values)``: the next pixel values of sensor ``side`` in readout order."""


class Readout:
    """The frame being read: when it started, how many pixels are in, their values."""

    def __init__(self, timing: SensorTiming, scene: Scene, gimbal: Gimbal, rig: CameraRig,
                 sensors: tuple[Adns2610, Adns2610]) -> None:
        self.timing = timing
        self._scene = scene
        self._gimbal = gimbal
        self._rig = rig
        self._sensors = sensors
        count = timing.pixel_count
        self._read_offsets_ns = np.array(
            [timing.pixel_read_offset_ns(i) for i in range(count)], dtype=np.int64)
        self.frame_start_ns = 0
        self._pending_pixel = 0
        self._pixels = np.zeros((2, count), dtype=np.uint8)

    @property
    def frame_end_ns(self) -> int:
        """When the frame being read ends (its PROCESSING)."""
        return self.frame_start_ns + self.timing.frame_ns

    @property
    def mid_readout_ns(self) -> int:
        """When the middle pixel of the frame being read is latched."""
        return self.frame_start_ns + int(self._read_offsets_ns[len(self._read_offsets_ns) // 2])

    def state_at(self, t_ns: int) -> FsmState:
        return self.timing.state_at(t_ns - self.frame_start_ns)

    def pixels_read_by(self, t_ns: int) -> int:
        return self.timing.pixels_read_by(t_ns - self.frame_start_ns)

    def begin(self, t_ns: int) -> None:
        """Start a frame at ``t_ns`` (TRIGGER FRAME)."""
        self.frame_start_ns = t_ns
        self._gimbal.forget_before(t_ns)
        self._pending_pixel = 0
        for sensor in self._sensors:
            sensor.begin_frame()

    def read_until(self, t_ns: int, sink: PixelSink | None) -> None:
        """Read every pixel latched by ``t_ns``, each rendered at its own instant."""
        done = self.pixels_read_by(t_ns)
        first = self._pending_pixel
        if done <= first:
            return
        indices = np.arange(first, done)
        times_ns = self.frame_start_ns + self._read_offsets_ns[first:done]
        orientation = self._gimbal.orientation_at(times_ns)
        radiance = self._rig.render(self._scene, first, done, orientation, times_ns * 1e-9)
        for side in (0, 1):
            values = self._sensors[side].convert(indices, radiance[side])
            self._pixels[side, first:done] = values
            if sink is not None:
                sink(side, values)
        self._pending_pixel = done

    def finish(self, sink: PixelSink | None) -> tuple[m.SensorFrame, m.SensorFrame]:
        """Read the frame's last pixels; both sensors' frames with SQUAL, Pixel_Sum, flags."""
        self.read_until(self.frame_end_ns, sink)
        shape = (self.timing.height, self.timing.width)
        frames = []
        for side in (0, 1):
            pixels = self._pixels[side].reshape(shape).copy()
            squal, pixel_sum = self._sensors[side].end_frame(pixels)
            flags = m.SensorFlags.SOF_SEEN | m.SensorFlags.ALL_VALID
            if self._sensors[side].failed:
                flags = m.SensorFlags.TIMEOUT
            frames.append(m.SensorFrame(pixels, squal, pixel_sum, int(flags)))
        return frames[0], frames[1]
