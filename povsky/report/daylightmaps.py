"""Falsecolour plan-view maps of sensor values (lux, %, hours) with a legend, as PNG.

The work plane is seen from above, north up: the plane's ``b`` axis points up the page by
default (``north="+b"``: a y-up scene with north +z and east +x shows +x to the right), each
sensor a square cell of at least :data:`MIN_CELL` pixels.  Sensors without a grid (a points
file) are dots at their plan position (the two axes other than ``up_axis``).

Colours come from :mod:`povsky.compose.falsecolor`: its ``turbo`` table of :data:`BANDS`
entries and its :func:`~povsky.compose.falsecolor.band_index`.  A value's band is
:func:`value_bands` (``band_index`` on a log scale; on a linear scale ``band_index`` of
``10 ** t`` from 1 to 10, ``t`` the value's share of the range), and the legend's bar is drawn
one pixel row per band from the same function, so a cell has exactly the colour of the bar's
row at its value.  NaN values (no result) are grey.  Drawn with Pillow and numpy (no
antialiasing on the cells), text in DejaVu Sans (:mod:`povsky.compose.fonts`); written
atomically.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from povsky.atomic import atomic_write
from povsky.compose.falsecolor import band_index, falsecolor_lut
from povsky.compose.fonts import text_font
from povsky.errors import ParameterError

__all__ = ["BANDS", "MIN_CELL", "NAN_COLOUR", "MapInfo", "map_range", "plan_map",
           "value_bands"]

#: Colour bands of a map (and pixel rows of its legend bar).
BANDS = 256
#: The smallest cell (pixels) of a grid sensor; dots are this wide too.
MIN_CELL = 12
#: The largest cell, for small grids.
_MAX_CELL = 48
#: The plot's target size (pixels) that sets the cell size between the two.
_TARGET = 560
#: The colour of a sensor without a value.
NAN_COLOUR = (128, 128, 128)
_BG = (255, 255, 255)
_INK = (20, 20, 20)
_UNITS = {"lux": "lux", "%": "%", "h": "h"}
_NORTH = {"+b": (0, 1, 1, 1), "-b": (0, -1, 1, -1), "+a": (1, -1, 0, 1), "-a": (1, 1, 0, -1)}


@dataclass(frozen=True)
class MapInfo:
    """Where :func:`plan_map` put things (pixels of the PNG, x right, y down)."""

    path: Path
    size: tuple[int, int]              # width, height
    centres: np.ndarray                # (S, 2) int: each sensor's cell or dot centre (x, y)
    cell: int                          # a cell's (or dot's) width
    lo: float
    hi: float
    log: bool
    bar: tuple[int, int, int, int]     # the legend bar's x0, y0 (top), x1, y1 (exclusive)
    ticks: tuple[float, ...]           # the labelled values of the legend


def value_bands(values: Any, lo: float, hi: float, log: bool, n: int = BANDS) -> np.ndarray:
    """intp (...): the band (0 = lowest) of each value among ``n`` equal steps from ``lo`` to
    ``hi``, log or linear, by :func:`~povsky.compose.falsecolor.band_index`; NaN takes 0."""
    v = np.asarray(values, dtype=np.float64)
    if log:
        return band_index(v, lo, hi, n)
    with np.errstate(invalid="ignore", over="ignore"):
        t = np.clip((v - lo) / (hi - lo), -1.0, 2.0)
        return band_index(np.where(np.isfinite(t), 10.0 ** t, 0.0), 1.0, 10.0, n)


def _nice_up(x: float) -> float:
    e = math.floor(math.log10(x))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if m * 10.0**e >= x * (1 - 1e-12):
            return m * 10.0**e
    return 10.0 ** (e + 1)  # pragma: no cover


def map_range(values: Any, unit: str, vmin: float | None = None, vmax: float | None = None,
              log: bool | None = None) -> tuple[float, float, bool]:
    """``(lo, hi, log)`` of a map: ``log`` defaults to True for lux, False for % and h; the
    range to ``0 .. max`` rounded up (1-2-2.5-5), or for a log scale 3 decades below the
    maximum rounded up; ``vmin``/``vmax`` override either end."""
    if unit not in _UNITS:
        raise ParameterError("unit", f"expected 'lux', '%' or 'h'; got {unit!r}")
    log = (unit == "lux") if log is None else bool(log)
    v = np.asarray(values, dtype=np.float64).ravel()
    top = float(np.max(v[np.isfinite(v)], initial=0.0))
    if log:
        hi = float(vmax) if vmax is not None else _nice_up(max(top, 1.0))
        lo = float(vmin) if vmin is not None else hi / 1000.0
    else:
        lo = 0.0 if vmin is None else float(vmin)
        hi = float(vmax) if vmax is not None else _nice_up(max(top, lo + 1e-9, 1e-9))
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and (lo > 0 or not log)):
        need = " and vmin > 0 on a log scale" if log else ""
        raise ParameterError("vmin", f"expected a finite vmin < vmax{need}; got {lo:g}, "
                             f"{hi:g}")
    return lo, hi, log


def _ticks(lo: float, hi: float, log: bool) -> list[float]:
    """The legend's labelled values: decades (with 2x, 5x for <= 2 decades) on a log scale,
    about 5 round steps on a linear one; always within [lo, hi]."""
    eps = 1e-9 * (hi - lo if not log else hi)
    if log:
        span = math.log10(hi / lo)
        mults = (1.0, 2.0, 5.0) if span <= 2 + 1e-9 else (1.0,)
        out = [m * 10.0**e for e in range(math.floor(math.log10(lo)) - 1,
                                          math.ceil(math.log10(hi)) + 1) for m in mults]
        out = [v for v in out if lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9)]
        near = 0.06 * span  # the ends too, unless a decade label is close by
        for end in (lo, hi):
            if all(abs(math.log10(end / v)) > near for v in out):
                out.append(end)
        return sorted(out)
    step = _nice_up((hi - lo) / 5.0)
    first = math.ceil((lo - eps) / step)
    out = []
    k = first
    while k * step <= hi + eps:
        out.append(round(k * step, 12))
        k += 1
    return out


def _label(v: float) -> str:
    if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-2):
        return f"{v:.0e}".replace("e+0", "e").replace("e-0", "e-")
    return f"{v:g}"


def _plan_positions(sensors: Any, up_axis: int) -> tuple[np.ndarray, tuple[int, int]]:
    """(S, 2) plan coordinates (a, b) of points and the scene axes they are."""
    plane = getattr(sensors, "plane", None)
    axes = tuple(plane.axes) if plane is not None else tuple(i for i in range(3)
                                                             if i != up_axis)
    pts = np.asarray(sensors.points, dtype=np.float64).reshape(-1, 3)
    return pts[:, list(axes)], (int(axes[0]), int(axes[1]))


def plan_map(values: Any, sensors: Any, path: str | os.PathLike, *, unit: str, title: str,
             vmin: float | None = None, vmax: float | None = None, log: bool | None = None,
             north: str = "+b", up_axis: int = 1) -> MapInfo:
    """Write a PNG at ``path``: ``values`` (S,) of ``sensors`` (a SensorSet) in falsecolour
    over a plan view, with ``title``, axis ticks in scene units and a legend in ``unit``.

    ``north``: which plane axis points up the page (``+b``, ``-b``, ``+a``, ``-a``);
    ``up_axis``: the scene's up axis index for sensors without a plane (points files).
    Returns where things were drawn (:class:`MapInfo`).
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    count = len(sensors)
    if v.shape[0] != count:
        raise ParameterError("values", f"{v.shape[0]} values for {count} sensors; give one "
                             "per sensor")
    if count == 0:
        raise ParameterError("sensors", "no sensors to map")
    if north not in _NORTH:
        raise ParameterError("north", f"expected one of {', '.join(_NORTH)}; got {north!r}")
    lo, hi, log = map_range(v, unit, vmin, vmax, log)
    lut = falsecolor_lut(BANDS)
    colours = lut[value_bands(v, lo, hi, log)]
    colours[~np.isfinite(v)] = NAN_COLOUR

    ab, axes = _plan_positions(sensors, up_axis)
    ia, sa, ib, sb = _NORTH[north]  # page x = sa * coordinate ia; page up = sb * coordinate ib
    u, w = sa * ab[:, ia], sb * ab[:, ib]  # page coordinates: right, up
    grid = getattr(sensors, "grid", None)
    gridded = grid is not None and int(grid[0]) * int(grid[1]) == count
    if gridded:
        rows, cols = int(grid[0]), int(grid[1])
        n_ab = (cols, rows)
        idx = np.stack([np.arange(count) % cols, np.arange(count) // cols], axis=1)  # (a, b)
        for k in (0, 1):  # an index that runs against its coordinate counts from the far end
            runs = np.ptp(idx[:, k]) > 0 and np.ptp(ab[:, k]) > 0
            if runs and np.corrcoef(idx[:, k], ab[:, k])[0, 1] < 0:
                idx[:, k] = n_ab[k] - 1 - idx[:, k]
        ncols, nrows = n_ab[ia], n_ab[ib]
        cell = int(np.clip(_TARGET // max(nrows, ncols), MIN_CELL, _MAX_CELL))
        pa = idx[:, ia] if sa > 0 else ncols - 1 - idx[:, ia]
        pb = idx[:, ib] if sb > 0 else nrows - 1 - idx[:, ib]
        plot_w, plot_h = ncols * cell, nrows * cell
        cx, cy = pa * cell, (nrows - 1 - pb) * cell  # each cell's top-left within the plot
        scale = None
        for pix, coord in ((cx, u), (cy, -w)):
            if np.ptp(coord) > 0 and np.ptp(pix) > 0:
                scale = float(np.ptp(pix) / np.ptp(coord))
                break
        if scale is None:  # one row of one sensor: a cell is the plane's spacing
            spacing = getattr(getattr(sensors, "plane", None), "spacing", None) or 1.0
            scale = cell / float(spacing)
    else:
        cell = MIN_CELL
        span = max(float(np.ptp(u)), float(np.ptp(w)), 1e-9)
        scale = (_TARGET - cell) / span
        pad = cell // 2 + 2  # the outermost dots whole inside the frame
        plot_w = int(round(float(np.ptp(u)) * scale)) + cell + 2 * pad
        plot_h = int(round(float(np.ptp(w)) * scale)) + cell + 2 * pad
        cx = np.round((u - u.min()) * scale).astype(int) + pad
        cy = np.round((w.max() - w) * scale).astype(int) + pad
    half = cell // 2
    # pixel = pix0 + d * (scene - scene0) * scale along each page axis, at sensor 0
    x_axis = (float(cx[0] + half), float(ab[0, ia]), sa, axes[ia])
    y_axis = (float(cy[0] + half), float(ab[0, ib]), -sb, axes[ib])
    return _draw(path, title, unit, v, colours, cx, cy, cell, gridded, plot_w, plot_h,
                 scale, x_axis, y_axis, lo, hi, log, lut)


def _draw(path, title, unit, v, colours, cx, cy, cell, gridded, plot_w, plot_h, scale,
          x_axis, y_axis, lo, hi, log, lut) -> MapInfo:
    font, _ = text_font(14)
    small, _ = text_font(12)
    title_font, _ = text_font(16)
    left, top, gap = 84, 40, 24
    bar_w, label_w = 20, 84
    plot_h_min = BANDS + 24
    height = top + max(plot_h, plot_h_min) + 56
    width = left + plot_w + gap + bar_w + label_w + 12
    title_w = int(title_font.getlength(title)) + 2 * 12
    width = max(width, title_w)
    img = Image.new("RGB", (width, height), _BG)
    draw = ImageDraw.Draw(img)
    draw.text((12, 12), title, fill=_INK, font=title_font)
    x0, y0 = left, top
    arr = np.asarray(img).copy()
    if gridded:
        for i in range(v.shape[0]):
            arr[y0 + cy[i]:y0 + cy[i] + cell, x0 + cx[i]:x0 + cx[i] + cell] = colours[i]
    img = Image.fromarray(arr)
    draw = ImageDraw.Draw(img)
    if not gridded:
        for i in range(v.shape[0]):
            box = [x0 + cx[i], y0 + cy[i], x0 + cx[i] + cell - 1, y0 + cy[i] + cell - 1]
            draw.ellipse(box, fill=tuple(int(c) for c in colours[i]), outline=None)
    draw.rectangle([x0 - 1, y0 - 1, x0 + plot_w, y0 + plot_h], outline=_INK)
    centres = np.stack([x0 + cx + cell // 2, y0 + cy + cell // 2], axis=1).astype(int)

    # axis ticks in scene units: page x along the bottom, page y on the left
    _axis_ticks(draw, small, x0, y0, plot_w, plot_h, scale, x_axis, y_axis)

    # the legend bar: one pixel row per band, bottom = band 0
    bx0 = x0 + plot_w + gap
    by1 = y0 + 12 + BANDS
    by0 = by1 - BANDS
    arr = np.asarray(img).copy()
    arr[by0:by1, bx0:bx0 + bar_w] = lut[::-1][:, None, :]
    img = Image.fromarray(arr)
    draw = ImageDraw.Draw(img)
    draw.rectangle([bx0 - 1, by0 - 1, bx0 + bar_w, by1], outline=_INK)
    ticks = _ticks(lo, hi, log)
    for t in ticks:
        band = int(value_bands(t, lo, hi, log))
        y = by1 - 1 - band
        draw.line([(bx0 + bar_w, y), (bx0 + bar_w + 4, y)], fill=_INK)
        draw.text((bx0 + bar_w + 7, y), _label(t), fill=_INK, font=small, anchor="lm")
    draw.text((bx0, by0 - 6), _UNITS[unit] + (" (log)" if log else ""), fill=_INK, font=font,
              anchor="ld")
    # the north arrow below the legend, off the map
    nx, ny = bx0 + bar_w // 2, by1 + 34
    draw.line([(nx, ny + 18), (nx, ny + 4)], fill=_INK, width=2)
    draw.polygon([(nx - 5, ny + 8), (nx + 5, ny + 8), (nx, ny)], fill=_INK)
    draw.text((nx + 10, ny + 10), "N", fill=_INK, font=font, anchor="lm")
    if not np.isfinite(v).all():
        draw.rectangle([bx0, by1 + 10, bx0 + bar_w - 1, by1 + 22], fill=NAN_COLOUR)
        draw.text((bx0 + bar_w + 7, by1 + 16), "no value", fill=_INK, font=small, anchor="lm")
    dest = Path(path)
    atomic_write(dest, lambda tmp: img.save(tmp, format="PNG"))
    return MapInfo(path=dest, size=(width, height), centres=centres, cell=cell, lo=lo, hi=hi,
                   log=log, bar=(bx0, by0, bx0 + bar_w, by1), ticks=tuple(ticks))


def _axis_ticks(draw, font, x0, y0, plot_w, plot_h, scale, x_axis, y_axis) -> None:
    """Ticks at round scene coordinates along the plot's bottom and left edges; each axis is
    ``(pix0, scene0, d, index)``: pixel = pix0 + d * (scene - scene0) * scale."""
    for along, length, (pix0, scene0, d, index) in ((True, plot_w, x_axis),
                                                    (False, plot_h, y_axis)):
        ends = sorted(scene0 + (p - pix0) / (d * scale) for p in (0.0, float(length)))
        step = _nice_up(max((ends[1] - ends[0]) / 5.0, 1e-12))
        k = math.ceil(ends[0] / step - 1e-9)
        while k * step <= ends[1] + 1e-9 * step:
            c = k * step
            p = pix0 + d * (c - scene0) * scale
            text = _label(round(c, 9) + 0.0)
            if along:
                draw.line([(x0 + p, y0 + plot_h), (x0 + p, y0 + plot_h + 5)], fill=_INK)
                draw.text((x0 + p, y0 + plot_h + 7), text, fill=_INK, font=font, anchor="mt")
            else:
                draw.line([(x0 - 6, y0 + p), (x0 - 1, y0 + p)], fill=_INK)
                draw.text((x0 - 8, y0 + p), text, fill=_INK, font=font, anchor="rm")
            k += 1
        name = "xyz"[index]
        if along:
            draw.text((x0 + length / 2, y0 + plot_h + 26), f"{name} (scene units)",
                      fill=_INK, font=font, anchor="mt")
        else:
            draw.text((8, y0 + length / 2), name, fill=_INK, font=font, anchor="lm")
