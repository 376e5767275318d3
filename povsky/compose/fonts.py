"""The font of the clock label and the falsecolour legend: DejaVu Sans, as matplotlib ships it.

Pillow's own default font covers ASCII only: "ü", "é", "ß", "—" came out as boxes (the
.notdef glyph) in a place name.  DejaVu Sans covers Latin, Greek, Cyrillic and the usual
punctuation; it is found in matplotlib's package data without importing matplotlib (whose
import builds a font cache).  Without it: Pillow's scalable default, then its bitmap font.
"""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

from PIL import ImageFont

__all__ = ["dejavu_path", "text_font"]


@functools.cache
def dejavu_path() -> Path | None:
    """matplotlib's bundled ``DejaVuSans.ttf``, or None when matplotlib or the file is
    missing."""
    try:
        spec = importlib.util.find_spec("matplotlib")
    except (ImportError, ValueError):
        return None
    for root in (spec.submodule_search_locations or []) if spec is not None else []:
        path = Path(root) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        if path.is_file():
            return path
    return None


@functools.cache
def text_font(size: int) -> tuple[ImageFont.ImageFont | ImageFont.FreeTypeFont, bool]:
    """``(font, scalable)`` of ``size`` pixels: DejaVu Sans (:func:`dejavu_path`), else
    Pillow's scalable default, else its fixed bitmap font (``scalable`` False)."""
    path = dejavu_path()
    if path is not None:
        try:
            return ImageFont.truetype(str(path), size), True
        except (OSError, ImportError):  # no FreeType in this Pillow
            pass
    try:
        return ImageFont.load_default(size=size), True
    except (TypeError, ValueError, OSError, ImportError):  # no FreeType: fixed bitmap font
        return ImageFont.load_default(), False
