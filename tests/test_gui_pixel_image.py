"""The frame views' image item: colour tables, nearest-neighbour scaling, painting by blit."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
import pytest
from PySide6.QtGui import QImage, QPainter, QTransform

from eyes_of_gui.app.views.pixel_image import PixelImageItem, colour_table, repeat_counts


@pytest.mark.parametrize(("source", "target"), [(18, 280), (18, 18), (30, 64), (18, 7)])
def test_repeat_counts_cover_the_target_evenly(source, target):
    counts = repeat_counts(source, target)
    assert counts.sum() == target
    assert counts.max() - counts.min() <= 1


def test_grey_table_spreads_the_levels_and_clips_outside():
    table = colour_table((0, 63), None)
    assert table[0] == 0xFF000000
    assert table[63] == 0xFFFFFFFF
    assert table[200] == 0xFFFFFFFF
    grey = table[21] & 0xFF
    assert grey == round(21 * 255 / 63)
    assert table[21] == 0xFF000000 | grey * 0x010101
    assert colour_table((0, 15), None)[15] == 0xFFFFFFFF


def test_false_colour_table_is_not_grey():
    table = colour_table((0, 63), pg.colormap.get("cividis"))
    red, green, blue = (table[40] >> 16) & 0xFF, (table[40] >> 8) & 0xFF, table[40] & 0xFF
    assert not red == green == blue


def _paint(item: PixelImageItem, transform: QTransform, size: tuple[int, int]) -> np.ndarray:
    target = QImage(size[0], size[1], QImage.Format.Format_RGB32)
    target.fill(0xFF123456)
    painter = QPainter(target)
    painter.setTransform(transform)
    item.paint(painter, None, None)
    painter.end()
    ptr = target.constBits()
    return np.frombuffer(ptr, np.uint32).reshape(size[1], -1)[:, :size[0]].copy()


@pytest.mark.parametrize("flip", [False, True])
def test_painting_scales_each_pixel_to_a_block(qapp, flip):
    rng = np.random.default_rng(2)
    pixels = rng.integers(0, 64, (6, 5), dtype=np.uint8)
    item = PixelImageItem()
    item.set_image(pixels, levels=(0, 63))
    scale = 10
    transform = QTransform.fromScale(scale, -scale if flip else scale)
    transform *= QTransform.fromTranslate(3, 60 + 3 if flip else 3)
    painted = _paint(item, transform, (60, 70))
    table = colour_table((0, 63), None)
    expected = np.repeat(np.repeat(table[pixels], scale, axis=0), scale, axis=1)
    if flip:
        expected = expected[::-1]
    assert np.array_equal(painted[3:63, 3:53] | 0xFF000000, expected)
    assert (painted[:3] == 0xFF123456).all() and (painted[:, 53:] == 0xFF123456).all()


def test_new_levels_and_colour_map_recolour_the_same_frame(qapp):
    item = PixelImageItem()
    item.set_image(np.full((2, 2), 15, np.uint8), levels=(0, 63))
    grey = _paint(item, QTransform.fromScale(4, 4), (8, 8))[0, 0]
    item.set_levels((0, 15))
    assert _paint(item, QTransform.fromScale(4, 4), (8, 8))[0, 0] | 0xFF000000 == 0xFFFFFFFF
    assert grey != 0xFFFFFFFF
    item.set_colour_map(pg.colormap.get("cividis"))
    colour = int(_paint(item, QTransform.fromScale(4, 4), (8, 8))[0, 0])
    assert not ((colour >> 16) & 0xFF) == ((colour >> 8) & 0xFF) == (colour & 0xFF)
    item.clear()
    assert item.boundingRect().isEmpty()
