"""What the two sensors see: the project's scene through the cameras on the gimbal.

Both sensors' images are rendered together (``CameraRig``) at the gimbal's orientation of the
moment and converted by each sensor's electronics (``sim/sensor.py``: exposure, fixed pattern,
noise, 6 bits), at most once per ``RENDER_PERIOD_NS`` of virtual time and only when a pixel is
asked for: a pixel captured in a sensor frame takes its value from the image rendered for
that moment (to within the period). The registers (SQUAL, maximum, minimum, Pixel_Sum) are
those of the latest image. One thread.
"""

from __future__ import annotations

import numpy as np

from eyes_of_gui.sim.camera import LEFT_MOUNT, RIGHT_MOUNT, Camera, CameraRig
from eyes_of_gui.sim.gimbal import Gimbal
from eyes_of_gui.sim.scene import Scene
from eyes_of_gui.sim.sensor import Adns2610 as SensorElectronics

RENDER_PERIOD_NS = 10_000_000
HISTORY_KEEP_NS = 50_000_000


class SceneFeed:
    """Pixels and registers of both sensors at a given virtual time."""

    def __init__(self, scene: Scene, gimbal: Gimbal, rngs: tuple[np.random.Generator, ...],
                 width: int = 18, height: int = 18) -> None:
        self.scene = scene
        self.gimbal = gimbal
        self.width, self.height = width, height
        self.pixel_count = width * height
        self.rig = CameraRig((Camera(width, height, LEFT_MOUNT),
                              Camera(width, height, RIGHT_MOUNT)))
        self.electronics = tuple(SensorElectronics(width, height, rng) for rng in rngs)
        self._rendered_at: int | None = None
        self._images = np.zeros((2, self.pixel_count), dtype=np.uint8)
        self._registers = [(0, 0, 0, 0), (0, 0, 0, 0)]
        self.renders = 0

    def _render(self, t_ns: int) -> None:
        gimbal = self.gimbal
        gimbal.advance_to(max(t_ns, gimbal.t_ns))
        n = self.pixel_count
        times = np.full(n, float(t_ns))
        orientation = gimbal.orientation_at(times)
        radiance = self.rig.render(self.scene, 0, n, orientation, times / 1e9)
        indices = np.arange(n)
        for side, electronics in enumerate(self.electronics):
            electronics.begin_frame()
            image = electronics.convert(indices, radiance[side])
            squal, pixel_sum = electronics.end_frame(image)
            self._images[side] = image
            self._registers[side] = (squal, int(image.max()), int(image.min()), pixel_sum)
        gimbal.forget_before(t_ns - HISTORY_KEEP_NS)
        self._rendered_at = t_ns
        self.renders += 1

    def _fresh(self, t_ns: int) -> None:
        if self._rendered_at is None or abs(t_ns - self._rendered_at) >= RENDER_PERIOD_NS:
            self._render(t_ns)

    def pixel(self, side: int, index: int, t_ns: int) -> int:
        self._fresh(t_ns)
        return int(self._images[side, index])

    def registers(self, side: int, t_ns: int) -> tuple[int, int, int, int]:
        self._fresh(t_ns)
        return self._registers[side]
