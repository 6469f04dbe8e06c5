"""Panoramas made from real photographs that installed packages ship.

A photograph covers about 60 by 90 degrees of a real scene; the panorama repeats it around the
platform, every other copy mirrored so that the seams do not jump, and mirrors it above and
below (floor and ceiling), as a room whose walls all look like the photograph. Luminance is
mapped to radiance 0.15-0.9 (1.0 is a white wall). matplotlib (a dependency) ships
``grace_hopper.jpg``; scikit-image (the ``bench`` extra) ships more, which are offered when it
is installed; any other photograph is named by its file. Built once per name (cached,
read-only); pure computation on the caller's thread.
"""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

import numpy as np
from PIL import Image

from eyes_of_gui.sim.panorama import BASE_TEXEL_DEG, Panorama

PHOTOS: dict[str, tuple[str, str]] = {
    "hopper": ("matplotlib", "mpl-data/sample_data/grace_hopper.jpg"),
    "motorcycle": ("skimage", "data/motorcycle_left.png"),
    "coffee": ("skimage", "data/coffee.png"),
    "astronaut": ("skimage", "data/astronaut.png"),
    "camera": ("skimage", "data/camera.png"),
}
"""Name -> (package, file inside it): a person's portrait, a workshop, a table, a person in
front of a flag, a man on a lawn with buildings behind."""
PHOTO_HEIGHT_DEG = 90.0
"""The vertical angle one copy of the photograph covers."""
RADIANCE_RANGE = (0.15, 0.9)


def photo_name(text: str) -> str:
    """``text`` if it names a photograph of ``PHOTOS`` or an existing file, else a ValueError."""
    if text in PHOTOS or Path(text).is_file():
        return text
    raise ValueError(f"must be one of {', '.join(PHOTOS)} or an image file, got {text!r}")


def photo_path(name: str) -> Path | None:
    """Where photograph ``name`` (of ``PHOTOS``, or a file) is on this machine; None when its
    package is not installed."""
    if name not in PHOTOS:
        return Path(photo_name(name))
    package, relative = PHOTOS[name]
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        return None
    path = Path(spec.origin).parent / relative
    return path if path.is_file() else None


def available_photos() -> tuple[str, ...]:
    """The photographs whose package is installed, in the order of ``PHOTOS``."""
    return tuple(name for name in PHOTOS if photo_path(name) is not None)


@functools.lru_cache(maxsize=8)
def photo_panorama(name: str, texel_deg: float = BASE_TEXEL_DEG) -> Panorama:
    """The equirectangular panorama of photograph ``name`` (a ValueError when its package is
    missing or its file is not an image)."""
    path = photo_path(name)
    if path is None:
        package = PHOTOS[name][0]
        raise ValueError(f"photograph {name!r} needs the package {package}, not installed")
    rows = round(180.0 / texel_deg)
    tile_rows = round(PHOTO_HEIGHT_DEG / texel_deg)
    try:
        with Image.open(path) as image:
            grey = image.convert("L")
    except (OSError, Image.DecompressionBombError) as exc:
        raise ValueError(f"photograph {path}: not an image this emulator can read ({exc})") \
            from None
    tile_cols = max(1, round(grey.width * tile_rows / grey.height))
    tile = np.asarray(grey.resize((tile_cols, tile_rows), Image.Resampling.LANCZOS),
                      dtype=np.float32) / 255.0
    # Around: copies side by side, every other one mirrored, cut to the full turn.
    copies = -(-2 * rows // tile_cols)
    band = np.concatenate([tile if i % 2 == 0 else tile[:, ::-1] for i in range(copies)],
                          axis=1)[:, :2 * rows]
    # Above and below: the band mirrored, as far as the poles.
    above = (rows - tile_rows) // 2
    below = rows - tile_rows - above
    flipped = np.flipud(band)
    column = np.concatenate((band, flipped, band, flipped, band), axis=0)
    start = 2 * tile_rows - above
    image = column[start:start + rows]
    assert image.shape == (rows, 2 * rows) and below >= 0
    low, high = RADIANCE_RANGE
    return Panorama(low + (high - low) * image)
