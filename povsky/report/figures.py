"""Figures for ``povsky report``: error against run time, and direct | composite | difference.

Drawn with matplotlib's object API on an Agg canvas (``Figure`` + ``FigureCanvasAgg``), so no
pyplot state, no GUI backend and no interference with other threads or callers. Every PNG is
written atomically (a temp file in the output's directory, then ``os.replace``) by
:func:`povsky.atomic.atomic_write`: a reader never sees a half-written figure and a failed
write leaves nothing behind.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib import patheffects
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from povsky.atomic import atomic_write
from povsky.errors import PovskyError
from povsky.metrics import FLOOR_FRACTION, compare, luminance, relative_error_map

__all__ = [
    "DIFF_RANGE_PCT",
    "auto_exposure",
    "error_vs_time_plot",
    "side_by_side",
    "to_display",
]

#: Colour-scale range of the difference heat map, in percent (log scale, clipped both ends).
DIFF_RANGE_PCT = (0.01, 100.0)

#: Known quality presets, cheapest first; other quality names follow in order of appearance.
_QUALITY_ORDER = ("draft", "medium", "final")

_REQUIRED = ("label", "order", "quality", "seconds", "error")
_DPI = 120
#: White outline behind annotations so they stay legible over lines and grid.
_HALO = [patheffects.withStroke(linewidth=2.5, foreground="white")]


def _save(fig: Figure, out_png: Path) -> None:
    """Render ``fig`` to ``out_png`` atomically (temp file beside it, then ``os.replace``)."""
    FigureCanvasAgg(fig)

    def write(tmp: Path) -> None:
        fig.savefig(tmp, format="png", dpi=_DPI)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; a figure is meant to be shared

    atomic_write(Path(out_png), write, suffix=".png")


def _percent(x: float) -> str:
    """``0.01 %``, ``0.5 %``, ``12 %``: a short percentage for axis ticks and captions."""
    if x == 0:
        return "0 %"
    if not math.isfinite(x):
        return "inf"
    return f"{x:.2g} %" if x < 10 else f"{x:.0f} %"


def _db(x: float) -> str:
    """``43.2 dB``; ``∞ dB`` for identical images."""
    if math.isinf(x):
        return "∞ dB" if x > 0 else "−∞ dB"
    return f"{x:.1f} dB"


# --------------------------------------------------------------------------- error vs time


def _check_rows(rows: Sequence[Mapping]) -> list[dict]:
    """Rows validated and normalised (``kind`` filled in, numbers as float)."""
    if not rows:
        raise PovskyError("the error-vs-time figure: no rows to plot")
    out = []
    for i, row in enumerate(rows):
        missing = [k for k in _REQUIRED if k not in row]
        if missing:
            raise PovskyError(f"the error-vs-time figure: row {i} "
                              f"({row.get('label', '?')!r}) lacks {', '.join(missing)}")
        kind = row.get("kind") or "composite"
        if kind not in ("composite", "direct"):
            raise PovskyError(f"the error-vs-time figure: row {i} ({row['label']!r}) has kind "
                              f"{kind!r}; use 'composite' or 'direct'")
        clean = dict(row, kind=kind)
        for key in ("seconds", "error"):
            try:
                value = float(row[key])
            except (TypeError, ValueError):
                raise PovskyError(f"the error-vs-time figure: row {i} ({row['label']!r}): {key} "
                                  f"{row[key]!r} is not a number") from None
            if not math.isfinite(value) or value < 0:
                raise PovskyError(f"the error-vs-time figure: row {i} ({row['label']!r}): "
                                  f"{key} must be finite and >= 0, got {value}")
            clean[key] = value
        out.append(clean)
    return out


def _log_floor(values: np.ndarray, default: float) -> float:
    """A power of ten at least 10x below the smallest positive value (``default`` if none)."""
    positive = values[values > 0]
    if positive.size == 0:
        return default
    return 10.0 ** math.floor(math.log10(float(positive.min())) - 1.0)


def _quality_key(quality: object, first_seen: dict) -> tuple:
    name = str(quality)
    if name in _QUALITY_ORDER:
        return (0, _QUALITY_ORDER.index(name))
    return (1, first_seen[name])


def _order_key(order: object) -> tuple:
    try:
        return (0, float(order))
    except (TypeError, ValueError):
        return (1, str(order))


def error_vs_time_plot(rows: list[dict], out_png: Path, title: str, *,
                       error_label: str = "relative RMS error",
                       default_label: str = "default") -> None:
    """Log-log plot of error (y) against run time in seconds (x), written to ``out_png``.

    Each row needs ``label``, ``order``, ``quality``, ``seconds``, ``error`` and may have
    ``kind`` (``"composite"``, the default, or ``"direct"``). Composites of the same quality
    are joined by a line in order of ``order`` and each point is annotated ``N=<order>``; direct
    renders are black stars annotated with their ``label``. ``error_label`` names the y axis.
    Rows with a true ``default`` (what the product does by default) get a red ring, named
    ``default_label`` in the legend.

    Log axes cannot show 0: an error (or a time) of 0 is drawn at a floor a decade below the
    smallest positive value (``1e-6`` for errors, ``1e-3`` s for times, if none is positive),
    marked with a hollow grey ring, and the legend says so. Raises :class:`PovskyError` for no
    rows, a missing key, an unknown kind, or a negative or non-finite number.
    """
    data = _check_rows(rows)
    errors = np.array([r["error"] for r in data])
    seconds = np.array([r["seconds"] for r in data])
    y_floor = _log_floor(errors, 1e-6)
    x_floor = _log_floor(seconds, 1e-3)
    for r in data:
        r["x"] = max(r["seconds"], x_floor)
        r["y"] = max(r["error"], y_floor)

    fig = Figure(figsize=(7.5, 5.0), layout="constrained")
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.set_yscale("log")

    first_seen: dict[str, int] = {}
    for r in data:
        first_seen.setdefault(str(r["quality"]), len(first_seen))
    composites = [r for r in data if r["kind"] == "composite"]
    qualities = sorted({str(r["quality"]) for r in composites},
                       key=lambda q: _quality_key(q, first_seen))
    colours = [f"C{i % 10}" for i in range(len(qualities))]
    for quality, colour in zip(qualities, colours, strict=True):
        group = sorted((r for r in composites if str(r["quality"]) == quality),
                       key=lambda r: _order_key(r["order"]))
        ax.plot([r["x"] for r in group], [r["y"] for r in group], "-o", color=colour, ms=6,
                lw=1.5, label=f"composite, {quality}", zorder=3)
        for r in group:
            label = str(r.get("label", ""))
            text = ("key times" if label.startswith("key times")  # the default basis's day
                    else f"N={r['order']}" if r["order"] is not None else label)
            ax.annotate(text, (r["x"], r["y"]), textcoords="offset points", xytext=(6, 5),
                        fontsize=8, color=colour, path_effects=_HALO, zorder=6)

    directs = [r for r in data if r["kind"] == "direct"]
    if directs:
        ax.plot([r["x"] for r in directs], [r["y"] for r in directs], linestyle="none",
                marker="*", ms=14, color="black", label="direct render", zorder=4)
        for r in directs:
            ax.annotate(str(r["label"]), (r["x"], r["y"]), textcoords="offset points",
                        xytext=(8, -12), fontsize=8, color="black", path_effects=_HALO,
                        zorder=6)

    marked = [r for r in data if r.get("default")]
    if marked:
        ax.plot([r["x"] for r in marked], [r["y"] for r in marked], linestyle="none",
                marker="o", ms=17, mfc="none", mec="red", mew=2.0, zorder=5,
                label=default_label)

    clipped_y = [r for r in data if r["error"] <= 0]
    clipped_x = [r for r in data if r["seconds"] <= 0]
    if clipped_y:
        ax.axhline(y_floor, color="0.6", lw=0.8, ls="--", zorder=1)
        ax.plot([r["x"] for r in clipped_y], [r["y"] for r in clipped_y], linestyle="none",
                marker="o", ms=13, mfc="none", mec="0.45", mew=1.2, zorder=5,
                label=f"error = 0, drawn at {y_floor:.0e}")
    if clipped_x:
        ax.axvline(x_floor, color="0.6", lw=0.8, ls=":", zorder=1)
        ax.plot([r["x"] for r in clipped_x], [r["y"] for r in clipped_x], linestyle="none",
                marker="s", ms=13, mfc="none", mec="0.45", mew=1.2, zorder=5,
                label=f"time = 0, drawn at {x_floor:.0e} s")

    # keep every point (and its annotation) off the frame, even for a single point
    xs = np.array([r["x"] for r in data])
    ys = np.array([r["y"] for r in data])
    ax.set_xlim(xs.min() / 2.0, xs.max() * (5.0 if directs else 3.0))
    y_lo, y_hi = ys.min() / 2.5, ys.max() * 2.5
    if y_hi / y_lo < 100.0:  # show at least two decades, so the log axis has labelled ticks
        centre = math.sqrt(y_lo * y_hi)
        y_lo, y_hi = centre / 10.0, centre * 10.0
    ax.set_ylim(y_lo, y_hi)

    ax.set_xlabel("run time (s)")
    ax.set_ylabel(error_label)
    ax.set_title(title)
    ax.grid(True, which="major", color="0.85", lw=0.8)
    ax.grid(True, which="minor", color="0.93", lw=0.5)
    ax.set_axisbelow(True)
    ax.legend(loc="best", fontsize=9, framealpha=0.9)
    _save(fig, out_png)


# --------------------------------------------------------------------------- side by side


def auto_exposure(image: np.ndarray, percentile: float = 99.0) -> float:
    """Exposure that maps the ``percentile`` of the image's luminance to 1.0.

    Falls back to the maximum luminance if that percentile is 0, and to 1.0 for a black image.
    """
    y = luminance(image)
    for level in (float(np.percentile(y, percentile)), float(y.max())):
        if level > 0:
            return 1.0 / level
    return 1.0


def _srgb_encode(x: np.ndarray) -> np.ndarray:
    """sRGB transfer function (IEC 61966-2-1) of linear values, clipped to [0, 1]."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def to_display(image: np.ndarray, exposure: float) -> np.ndarray:
    """Linear ``(H, W, 3)`` -> display sRGB floats in [0, 1]: ``srgb(clip(exposure * image))``."""
    return _srgb_encode(exposure * np.asarray(image, dtype=np.float64))


def side_by_side(direct: np.ndarray, composite: np.ndarray, out_png: Path, title: str,
                 exposure: float | None = None) -> None:
    """One PNG: direct render | composite | heat map of their relative luminance error.

    Both images are linear ``(H, W, 3)`` and shown with the same tone mapping: multiplied by
    ``exposure`` (default :func:`auto_exposure` of the direct image, which puts its 99th
    percentile of luminance at white), clipped to [0, 1], sRGB encoded. The heat map shows
    ``|Y_c - Y_d| / max(Y_d, floor)`` (:func:`povsky.metrics.relative_error_map`, floor =
    1 % of the direct image's mean luminance) on a log colour scale over
    :data:`DIFF_RANGE_PCT`, clipped at both ends (a zero error is drawn at the bottom colour),
    with a colour bar in percent. A footer gives :func:`povsky.metrics.compare`'s summary.
    Raises :class:`PovskyError` for mismatched shapes, non-RGB arrays, NaN or inf.
    """
    stats = compare(composite, direct)  # also validates shapes and finiteness
    if exposure is None:
        exposure = auto_exposure(direct)
        exposure_note = f"exposure {exposure:.3g} (99th percentile of direct luminance = white)"
    else:
        if not (math.isfinite(exposure) and exposure > 0):
            raise PovskyError(f"the side-by-side figure: exposure must be a positive number, got "
                              f"{exposure}")
        exposure_note = f"exposure {exposure:.3g}"
    rel_pct = relative_error_map(composite, direct, floor_fraction=FLOOR_FRACTION) * 100.0
    lo, hi = DIFF_RANGE_PCT
    rel_pct = np.clip(rel_pct, lo, hi)  # inf (black reference) -> hi

    h, w = rel_pct.shape
    panel_w = 4.0
    fig = Figure(figsize=(3 * panel_w + 0.9, panel_w * h / w + 0.95), layout="constrained")
    axes = fig.subplots(1, 3)
    axes[0].imshow(to_display(direct, exposure), interpolation="antialiased")
    axes[0].set_title("direct render")
    axes[1].imshow(to_display(composite, exposure), interpolation="antialiased")
    axes[1].set_title("composite (same exposure)")
    im = axes[2].imshow(rel_pct, cmap="inferno", norm=LogNorm(vmin=lo, vmax=hi),
                        interpolation="nearest")
    axes[2].set_title("relative error  |c − d| / max(d, floor)")
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    # the colour bar as an inset beside the image: exactly the image's height
    cax = axes[2].inset_axes([1.04, 0.0, 0.05, 1.0])
    bar = fig.colorbar(im, cax=cax, extend="both")
    bar.set_label("relative luminance error (%)")
    bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: _percent(v)))

    fig.suptitle(title, fontsize=13)
    footer = (f"rel. RMS {_percent(100 * stats['rel_rms'])}   ·   "
              f"PSNR {_db(stats['psnr_db'])}   ·   "
              f"pixels > 1 %: {_percent(100 * stats['share_over_1pct'])}, "
              f"> 5 %: {_percent(100 * stats['share_over_5pct'])}   ·   {exposure_note}")
    fig.supxlabel(footer, fontsize=9, color="0.25")
    _save(fig, out_png)
