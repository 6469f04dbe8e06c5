"""What the cameras look at: a panorama and at most one moving target, selectable by name.

``lab``: a textured room and nothing moving (the platform's own motion makes the flow: the
step and rhombus experiments). ``walker``: a person walking in front of a plain wall, at 1.5 m
by default (the paper tracks walking people from 1.5 m). ``room``: the same person in front of
the textured room, whose texture moves through the view as the gimbal turns. ``crossing``: two
people crossing, the tracked one at ``distance`` and a second one 1 m farther away walking the
other way, passing behind the first at the middle of the view. ``sun``: a bright light source
moving over a dark sky (sun tracking). The targets follow scripted ``Trajectory`` s; the first
person is the tracked target.

Directions are world azimuth (deg, positive to the right, 0 straight ahead at power-on) and
elevation (deg, positive up). Positions are metres in world axes x forward, y right, z down.
Built once per emulator; evaluated on the emulator core's thread.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from eyes_of_gui.sim.panorama import Panorama, load_image, procedural
from eyes_of_gui.sim.photos import photo_panorama
from eyes_of_gui.sim.targets import LINEAR_PATHS, LightSource, Trajectory, Walker

SCENES = ("lab", "walker", "sun", "room", "crossing")
PERSON_SCENES = ("walker", "room", "crossing")
SECOND_PERSON_BEHIND_M = 1.0
"""The ``crossing`` scene's second person walks this much farther away than the first."""
DEFAULT_SCENE = "lab"
SUN_DISTANCE_M = 1.0e9
PIXEL_MARGIN_DEG = 12.0
"""A pixel's rays reach this far from its middle one (1.2 px of a 100 deg, 18 px camera)."""
_DEG = 180.0 / np.pi
_RAD = np.pi / 180.0


@dataclass(frozen=True)
class SceneOptions:
    """Everything that selects and shapes a scene (the ``scene``/``path``/... URL options)."""

    name: str = DEFAULT_SCENE
    path: str | None = None
    """Target trajectory; None takes the scene's own (walker: walk, sun: sinusoid)."""
    distance_m: float = 1.5
    target_speed_dps: float = 10.0
    amplitude_deg: float = 30.0
    period_s: float = 20.0
    start_s: float = 3.0
    walk_mps: float = 1.4
    """Walking speed of the straight walks (``cross``, ``turn``)."""
    panorama_file: str | None = None
    photo: str | None = None
    """A photograph's panorama (``photos.PHOTOS``) instead of the procedural one."""

    def __post_init__(self) -> None:
        if self.name not in SCENES:
            raise ValueError(f"unknown scene {self.name!r} (known: {', '.join(SCENES)})")
        if self.name == "lab" and self.path not in (None, "still"):
            raise ValueError("scene 'lab' has no moving target; use scene=walker or scene=sun")


@dataclass
class Scene:
    """A panorama plus people (the first is the tracked target) or a light source."""

    name: str
    panorama: Panorama
    walker: Walker | None = None
    light: LightSource | None = None
    notes: dict[str, float] = field(default_factory=dict)
    others: tuple[Walker, ...] = ()
    """People who are not the target (drawn too, nearest in front)."""

    @property
    def target(self) -> Walker | LightSource | None:
        return self.walker if self.walker is not None else self.light

    @property
    def people(self) -> tuple[Walker, ...]:
        """Every person, the farthest first (the order they are drawn in)."""
        everyone = ((self.walker,) if self.walker is not None else ()) + self.others
        return tuple(sorted(everyone, key=lambda w: -w.distance_m))

    def target_direction(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Target (azimuth, elevation) from the platform centre; zeros without a target."""
        target = self.target
        if target is None:
            t = np.asarray(t_s, dtype=np.float64)
            return np.zeros(t.shape), np.zeros(t.shape)
        return target.centre(t_s)

    def radiance(self, az_deg: np.ndarray, el_deg: np.ndarray, t_s: np.ndarray, *,
                 camera_pos_m: np.ndarray, level: int, ray_deg: float) -> np.ndarray:
        """Radiance along rays (N, S) for pixels read at ``t_s`` (N,) by a camera at (3, N).

        ``ray_deg`` is the angular footprint of one ray (edge softness, minimum blur).
        """
        out = self.panorama.sample(az_deg, el_deg, level)
        if self.light is not None:
            return self._draw(self.light, out, az_deg, el_deg, t_s=t_s,
                              camera_pos_m=camera_pos_m, ray_deg=ray_deg)
        for person in self.people:
            out = self._draw(person, out, az_deg, el_deg, t_s=t_s, camera_pos_m=camera_pos_m,
                             ray_deg=ray_deg)
        return out

    @staticmethod
    def _draw(target: Walker | LightSource, background: np.ndarray, az_deg: np.ndarray,
              el_deg: np.ndarray, *, t_s: np.ndarray, camera_pos_m: np.ndarray,
              ray_deg: float) -> np.ndarray:
        """``background`` with one target drawn over it (a copy where it shows)."""
        centre_az, centre_el = target.centre(t_s)
        if isinstance(target, LightSource):
            distance: np.ndarray | float = SUN_DISTANCE_M
        else:
            distance = target.range_m(t_s)
        # The target as seen from this camera (parallax over the stereo baseline).
        el_r = centre_el * _RAD
        az_r = centre_az * _RAD
        cos_el = np.cos(el_r)
        pos = np.stack((cos_el * np.cos(az_r), cos_el * np.sin(az_r),
                        -np.sin(el_r))) * distance - camera_pos_m
        dist = np.sqrt((pos * pos).sum(axis=0))
        seen_az = np.arctan2(pos[1], pos[0]) * _DEG
        seen_el = np.arcsin(np.clip(-pos[2] / dist, -1.0, 1.0)) * _DEG
        # Only rays near the target are worth evaluating: first whole pixels (each one's middle
        # ray, with a margin of a pixel's footprint), then the rays of those pixels.
        if isinstance(target, LightSource):
            half = target.extent_deg()
            low, high = -half, half
        else:
            half, low, high = target.extent_deg
            half = half / np.cos(np.radians(high))
        middle = az_deg.shape[1] // 2
        d_az = _wrap_deg(az_deg[:, middle] - seen_az)
        dv = el_deg[:, middle] - seen_el
        margin = PIXEL_MARGIN_DEG
        pixels = np.flatnonzero((np.abs(d_az) < half + margin) & (dv > low - margin)
                                & (dv < high + margin))
        if pixels.size == 0:
            return background
        seen_el_px = seen_el[pixels, None]
        du = _wrap_deg(az_deg[pixels] - seen_az[pixels, None])
        dvs = el_deg[pixels] - seen_el_px
        rays = (np.abs(du) < half) & (dvs > low) & (dvs < high)
        if not rays.any():
            return background
        du = (du * np.cos(seen_el_px * _RAD))[rays]
        dvs = dvs[rays]
        bg = background[pixels]
        if isinstance(target, LightSource):
            bg[rays] = target.radiance(du, dvs, ray_deg, bg[rays])
        else:
            per_ray = np.broadcast_to(np.arange(pixels.size)[:, None], rays.shape)[rays]
            bg[rays] = target.radiance(
                du, dvs, np.asarray(t_s)[pixels][per_ray], distance_m=dist[pixels][per_ray],
                ramp_deg=ray_deg, background=bg[rays])
        out = background.copy()
        out[pixels] = bg
        return out


def _wrap_deg(angle_deg: np.ndarray) -> np.ndarray:
    """Angles brought into [-180, 180] (inputs within one turn of that range)."""
    angle = np.asarray(angle_deg)
    return np.where(angle > 180.0, angle - 360.0, np.where(angle < -180.0, angle + 360.0, angle))


def build_scene(options: SceneOptions, seed: int) -> Scene:
    """The named scene, its panorama seeded by ``seed``."""
    style = {"lab": "lab", "walker": "wall", "sun": "night", "room": "lab",
             "crossing": "wall"}[options.name]
    if options.panorama_file:
        panorama = load_image(options.panorama_file)
    elif options.photo:
        panorama = photo_panorama(options.photo)
    else:
        panorama = procedural(style, seed)
    if options.name == "lab":
        return Scene("lab", panorama)
    default_path = "walk" if options.name in PERSON_SCENES else "sinusoid"
    if options.name == "crossing":
        default_path = "cross"
    trajectory = Trajectory(
        kind=options.path or default_path,
        az0_deg=0.0,
        el0_deg=0.0 if options.name in PERSON_SCENES else 8.0,
        amplitude_deg=options.amplitude_deg,
        speed_dps=options.target_speed_dps,
        period_s=options.period_s,
        start_s=options.start_s,
        distance_m=options.distance_m,
        walk_mps=options.walk_mps,
    )
    if options.name not in PERSON_SCENES:
        return Scene("sun", panorama, light=LightSource(trajectory))
    walker = Walker(trajectory, distance_m=options.distance_m,
                    walking_speed_mps=_gait_speed(trajectory))
    others: tuple[Walker, ...] = ()
    if options.name == "crossing":
        others = (_second_person(trajectory),)
    return Scene(options.name, panorama, walker=walker, others=others)


def _gait_speed(trajectory: Trajectory) -> float:
    """How fast the legs swing: the walking speed, or the angular speed at the distance."""
    if trajectory.kind in LINEAR_PATHS:
        return trajectory.walk_mps
    if trajectory.kind in ("still", "step"):
        return 0.0  # standing (a step is a jump to one side, not a walk)
    return float(np.radians(trajectory.speed_dps) * trajectory.distance_m)


def _second_person(first: Trajectory) -> Walker:
    """Someone walking the other way ``SECOND_PERSON_BEHIND_M`` behind the target, both at the
    middle of the view at the same moment (dressed lighter, so the two differ)."""
    distance = first.distance_m + SECOND_PERSON_BEHIND_M
    path = replace(first, distance_m=distance, mirrored=not first.mirrored)
    if first.kind in LINEAR_PATHS:
        # The same lateral walk, farther away: it spans a smaller angle.
        half_way_m = first.distance_m * np.tan(np.radians(first.amplitude_deg))
        path = replace(path, amplitude_deg=float(np.degrees(np.arctan2(half_way_m, distance))))
    return Walker(path, distance_m=distance, clothes=0.3, walking_speed_mps=_gait_speed(path))
