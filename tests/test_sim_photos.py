"""Photographs around the platform: the named ones packages ship, or any image file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.experiments import track_run
from eyes_of_gui.sim.photos import photo_panorama, photo_path

PIXEL_DEG = 100.0 / 18
"""One pixel of the 18x18 sensor behind its 100 deg lens: the tracking target (RMS under it)."""

pytestmark = pytest.mark.usefixtures("c_core")


def _another_photograph(tmp_path: Path) -> Path:
    """matplotlib's photograph turned upside down and mirrored: a scene none of the figures
    were chosen on."""
    with Image.open(photo_path("hopper")) as image:
        turned = image.transpose(Image.Transpose.ROTATE_180)
    path = tmp_path / "another.png"
    turned.save(path)
    return path


def test_an_image_file_is_a_photograph_of_its_own(tmp_path):
    path = _another_photograph(tmp_path)
    config = EmulatorConfig.from_query(f"photo={path}")
    assert config.scene.photo == str(path)
    panorama = photo_panorama(str(path))
    named = photo_panorama("hopper")
    assert panorama.levels[0].shape == named.levels[0].shape
    assert not np.array_equal(panorama.levels[0], named.levels[0])


def test_the_walker_in_front_of_another_photograph_is_tracked(tmp_path):
    run = track_run(2, scene="walker", path="cross", control="predictive", method="region",
                    photo=str(_another_photograph(tmp_path)))
    assert run.tracked
    assert run.rms_error_deg < PIXEL_DEG


def test_a_name_that_is_neither_a_photograph_nor_a_file_is_refused_in_one_line(tmp_path):
    with pytest.raises(ValueError, match="hopper") as raised:
        EmulatorConfig.from_query(f"photo={tmp_path / 'missing.jpg'}")
    assert "\n" not in str(raised.value)


def test_a_file_that_is_not_an_image_is_refused_in_one_line(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("not a photograph")
    with pytest.raises(ValueError, match="not an image") as raised:
        photo_panorama(str(path))
    assert "\n" not in str(raised.value)
    assert path.read_text() == "not a photograph"
