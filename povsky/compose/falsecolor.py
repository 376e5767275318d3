"""Falsecolour images of luminance (cd/m^2) on a log scale, with a legend, as Radiance's
``falsecolor -log N`` draws them.

A pixel of luminance ``L`` (cd/m^2, :mod:`povsky.compose.units`) gets the colour of
``t = log10(L / lo) / log10(hi / lo)`` clipped to [0, 1] in a :data:`LEVELS`-entry table of
matplotlib's perceptually ordered ``turbo`` map (blue = dark, red = bright).  The legend is a
strip left of the image (as Radiance puts it): a bar whose row ``r`` (from the bottom) shows
the colour of the luminance :meth:`Legend.row_luminance` ``(r)`` and labels at each decade
(and at 2 and 5 times it when few decades are shown), in cd/m^2.  A pixel of luminance ``L``
therefore has exactly the colour of the bar's row at ``L`` (``tests/compose/test_falsecolor.py``
checks it on a synthetic image of known luminances).

The range: ``lo, hi`` in cd/m^2 (``--falsecolor-range LO,HI``), or by default
:data:`DECADES` decades below a top that is the 99.9th percentile of the luminances (of the
image; of a whole video's frames, so one legend holds for every frame), rounded up to a
1-2-5 step.  Values outside the range take the end colours.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from povsky.compose.fonts import text_font
from povsky.errors import ParameterError

__all__ = ["DECADES", "LEVELS", "Legend", "auto_range", "band_index", "falsecolor_lut",
           "map_luminance", "parse_range"]

#: Decades of the default scale (Radiance's ``-log`` takes a count; 3 shows 1000:1).
DECADES = 3
#: The widest range ``--falsecolor-range`` takes (HI / LO at most 10**MAX_DECADES).
MAX_DECADES = 20
#: Entries of the colour table.
LEVELS = 256
#: The legend's bar is this share of the image height / 5 wide; the strip fits the labels.
_LEGEND_SHARE = 0.42
_LEGEND_MIN = 32


def falsecolor_lut(levels: int = LEVELS) -> np.ndarray:
    """(levels, 3) uint8: matplotlib's ``turbo`` map, dark (index 0) to bright."""
    from matplotlib import colormaps

    rgba = colormaps["turbo"](np.linspace(0.0, 1.0, levels))
    return np.round(rgba[:, :3] * 255.0).astype(np.uint8)


def parse_range(value) -> tuple[float, float] | None:
    """``"LO,HI"`` (cd/m^2, 0 < LO < HI) or a pair -> (lo, hi); None stays None."""
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in (value.split(",") if isinstance(value, str) else value))
    except (TypeError, ValueError):
        raise ParameterError("falsecolor_range", f"expected LO,HI in cd/m^2, e.g. 1,10000; "
                             f"got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ParameterError("falsecolor_range", f"expected 0 < LO < HI (finite, cd/m^2); got "
                             f"{lo:g},{hi:g}")
    if not math.log10(hi) - math.log10(lo) <= MAX_DECADES:
        raise ParameterError("falsecolor_range", f"expected at most {MAX_DECADES} decades "
                             f"between LO and HI (a legend of more shows no detail); got "
                             f"{lo:g},{hi:g}")
    return lo, hi


def _nice_up(x: float) -> float:
    """The next value of 1, 2, 5 times a power of ten at or above ``x`` (> 0)."""
    e = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**e >= x * (1 - 1e-12):
            return m * 10.0**e
    return 10.0 ** (e + 1)  # pragma: no cover


def auto_range(luminance: np.ndarray, decades: int = DECADES) -> tuple[float, float]:
    """``(hi / 10**decades, hi)``: ``hi`` the 99.9th percentile of the positive luminances,
    rounded up to 1-2-5 (1 cd/m^2 when nothing is lit)."""
    y = np.asarray(luminance, dtype=np.float64).ravel()
    y = y[np.isfinite(y) & (y > 0)]
    top = float(np.percentile(y, 99.9)) if y.size else 1.0
    hi = _nice_up(max(top, 1e-30))
    return hi / 10.0**decades, hi


def map_luminance(luminance: np.ndarray, lo: float, hi: float,
                  lut: np.ndarray | None = None) -> np.ndarray:
    """uint8 (..., 3): each luminance's colour on the log scale from ``lo`` to ``hi``."""
    table = falsecolor_lut() if lut is None else lut
    return table[band_index(luminance, lo, hi, table.shape[0])]


def band_index(luminance, lo: float, hi: float, n: int) -> np.ndarray:
    """intp (...): the band (0 = darkest) of each luminance among ``n`` equal log steps from
    ``lo`` to ``hi``; NaN, zero and negative values take band 0.

    The image (:func:`map_luminance`) and the legend's bar (:meth:`Legend.row_of`) both take
    their bands from here, so a value on a band boundary (``t * n`` an integer, where a
    scalar and a vectorised ``log10`` can differ by one ulp) lands in the same band in both.
    """
    y = np.asarray(luminance, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = np.log10(np.maximum(y, 1e-300) / lo) / np.log10(hi / lo)
        t = np.where(np.isfinite(t), t, np.where(y > lo, 1.0, 0.0))
        return np.clip(np.floor(t * n), 0, n - 1).astype(np.intp)


def _label(v: float) -> str:
    if v >= 1e5 or v < 1e-2:
        return f"{v:.0e}".replace("e+0", "e").replace("e-0", "e-")
    return f"{v:g}"


class Legend:
    """The legend strip for images of ``height`` rows: a colour bar and cd/m^2 labels.

    Built once per range (a video's frames share it); :meth:`attach` puts it left of an
    ``(H, W, 3)`` uint8 image.
    """

    def __init__(self, height: int, lo: float, hi: float, width: int | None = None) -> None:
        self.height, self.lo, self.hi = int(height), float(lo), float(hi)
        self.margin = max(4, self.height // 16)  # room for the top and bottom labels
        self.font_size = max(8, min(self.margin * 2, self.height // 12))
        self.font, _ = text_font(self.font_size)  # DejaVu Sans (povsky.compose.fonts)
        bar = max(6, round(_LEGEND_SHARE * height) // 5)
        ticks = self.ticks()
        text = max(self.font.getlength(self._tick_text(v, ticks)) for v in ticks)
        fit = max(_LEGEND_MIN, 3 + bar + 5 + int(text) + 4)
        # even, so an even image stays even with it (H.264 yuv420p pads odd sizes)
        self.width = int(width) if width else fit + (fit & 1)
        if self.bar_rows < 4:
            raise ValueError(f"an image {height} rows high has no room for a legend")
        #: one colour per row of the bar: the image takes the same bands, so a pixel has
        #: exactly the colour of the bar's row at its luminance
        self.lut = falsecolor_lut(min(LEVELS, self.bar_rows))
        self.bar_x0, self.bar_x1 = 3, 3 + bar
        self.strip = self._draw()

    @property
    def bar_rows(self) -> int:
        return self.height - 2 * self.margin

    def row_luminance(self, r: int | np.ndarray) -> np.ndarray:
        """The luminance (cd/m^2) at the middle of the bar's band ``r`` (0 = bottom) on the
        log scale."""
        t = (np.asarray(r, dtype=float) + 0.5) / self.lut.shape[0]
        return self.lo * (self.hi / self.lo) ** t

    def _band(self, luminance: float) -> int:
        return int(band_index(luminance, self.lo, self.hi, self.lut.shape[0]))

    def row_of(self, luminance: float) -> int:
        """The image row (from the top) of the bar where ``luminance`` is shown."""
        n, rows, band = self.lut.shape[0], self.bar_rows, self._band(luminance)
        first = -(-band * rows // n)  # the rows r with r * n // rows == band: the middle one
        last = -(-(band + 1) * rows // n) - 1
        return self.height - self.margin - 1 - (first + last) // 2

    @staticmethod
    def _tick_text(v: float, ticks: list[float]) -> str:
        return _label(v) + (" cd/m2" if v == ticks[-1] else "")

    def ticks(self) -> list[float]:
        """The labelled luminances: each decade in range, with 2x and 5x for <= 2 decades."""
        span = math.log10(self.hi / self.lo)
        mults = (1.0, 2.0, 5.0) if span <= 2.0 + 1e-9 else (1.0,)
        out = []
        for e in range(math.floor(math.log10(self.lo)) - 1, math.ceil(math.log10(self.hi)) + 1):
            for m in mults:
                v = m * 10.0**e
                if self.lo * (1 - 1e-9) <= v <= self.hi * (1 + 1e-9):
                    out.append(v)
        return out

    def _draw(self) -> np.ndarray:
        h, w = self.height, self.width
        strip = np.zeros((h, w, 3), dtype=np.uint8)
        n = self.lut.shape[0]
        bands = (np.arange(self.bar_rows) * n) // self.bar_rows  # bottom row first
        colours = map_luminance(self.row_luminance(bands), self.lo, self.hi, self.lut)
        top = self.height - self.margin - 1
        for r in range(self.bar_rows):
            strip[top - r, self.bar_x0:self.bar_x1] = colours[r]
        img = Image.fromarray(strip)
        draw = ImageDraw.Draw(img)
        ticks = self.ticks()
        for v in ticks:  # labels right of the bar, the unit with the top one
            y = self.row_of(v)
            draw.line([(self.bar_x1, y), (self.bar_x1 + 3, y)], fill=(255, 255, 255))
            draw.text((self.bar_x1 + 5, y), self._tick_text(v, ticks), fill=(255, 255, 255),
                      font=self.font, anchor="lm")
        out = np.asarray(img, dtype=np.uint8).copy()
        out[:, self.bar_x0:self.bar_x1] = strip[:, self.bar_x0:self.bar_x1]  # the bar intact
        return out

    def attach(self, image: np.ndarray) -> np.ndarray:
        """``[legend | image]`` (H, legend width + W, 3) uint8."""
        img = np.asarray(image, dtype=np.uint8)
        if img.shape[0] != self.height:
            raise ValueError(f"the image has {img.shape[0]} rows, the legend {self.height}")
        return np.concatenate([self.strip, img], axis=1)

    def render(self, luminance: np.ndarray) -> np.ndarray:
        """The falsecolour image of ``luminance`` (H, W) cd/m^2 with the legend attached."""
        return self.attach(map_luminance(luminance, self.lo, self.hi, self.lut))
