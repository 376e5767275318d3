"""Labels and the falsecolour legend draw non-ASCII characters as glyphs, not as boxes.

Pillow's default font covers ASCII only: every other character came out as its .notdef box
(the glyph of a character no font has, here U+FFFF).  The label and the legend now use
DejaVu Sans from matplotlib's package data (:mod:`povsky.compose.fonts`).
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import ImageFont

from povsky.compose.falsecolor import Legend
from povsky.compose.fonts import dejavu_path, text_font
from povsky.compose.label import ClockLabel

TEXT = "Zürich — 12:00 ü é ß"
NOTDEF = "\uffff"  # a noncharacter: no font has it, so it is drawn as .notdef


def _mask(font, ch: str) -> tuple[tuple, bytes]:
    m = font.getmask(ch)
    return m.getbbox(), bytes(m)


def test_dejavu_sans_is_found_in_matplotlib():
    path = dejavu_path()
    assert path is not None and path.name == "DejaVuSans.ttf"
    font, scalable = text_font(20)
    assert scalable and isinstance(font, ImageFont.FreeTypeFont)
    assert font.getname()[0] == "DejaVu Sans"


@pytest.mark.parametrize("size", [10, 15, 30])
def test_every_character_of_a_place_name_is_a_glyph(size):
    font, _ = text_font(size)
    box = _mask(font, NOTDEF)
    for ch in sorted(set(TEXT) - {" "}):
        assert _mask(font, ch) != box, f"{ch!r} is drawn as the .notdef box"
    # ü is u with its dots: wider ink above the x-height than u
    assert _mask(font, "ü")[1] != _mask(font, "u")[1]


def test_clock_label_draws_the_umlaut_not_a_box():
    label = ClockLabel(240, 320)
    font, _ = label._font(label.size)
    assert font.getname()[0] == "DejaVu Sans"
    glyph_u = label._glyph(label.size, "ü")[0]
    glyph_box = label._glyph(label.size, NOTDEF)[0]
    assert glyph_u.shape != glyph_box.shape or not np.array_equal(glyph_u, glyph_box)
    frame = np.full((240, 320, 3), 100, np.uint8)
    label.draw(frame, TEXT)
    changed = np.any(frame != 100, axis=2)
    ys, xs = np.nonzero(changed)
    assert ys.min() > 120 and xs.min() < 80 and xs.max() < 320  # bottom-left, fits
    assert frame.max() >= 240  # white text


def test_legend_uses_the_same_font():
    legend = Legend(120, 1.0, 1e4)
    assert isinstance(legend.font, ImageFont.FreeTypeFont)
    assert legend.font.getname()[0] == "DejaVu Sans"
