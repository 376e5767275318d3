"""Tests for povsky.report.figures: PNGs written atomically, readable, robust to zero errors."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.figure import Figure

from povsky.errors import PovskyError
from povsky.report.figures import (
    auto_exposure,
    error_vs_time_plot,
    side_by_side,
    to_display,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _rows(zero: bool = False) -> list[dict]:
    rows = []
    for quality, base, cost in (("draft", 0.04, 1.0), ("final", 0.02, 6.0)):
        for order in (1, 2, 3, 4):
            rows.append({"label": f"{quality} N={order}", "order": order, "quality": quality,
                         "seconds": cost * (order + 1) ** 2, "kind": "composite",
                         "error": 0.0 if zero else base * 0.5**order})
    rows.append({"label": "direct draft", "order": None, "quality": "draft", "seconds": 80.0,
                 "error": 0.0 if zero else 0.003, "kind": "direct"})
    return rows


def _images(h: int = 48, w: int = 64) -> tuple[np.ndarray, np.ndarray]:
    y, x = np.mgrid[0:h, 0:w]
    direct = np.stack([x / w, y / h, np.full((h, w), 0.3)], axis=-1) * 2.0
    direct[10:20, 20:30] = 0.0
    composite = direct * (1 + 0.02 * np.sin(x / 5.0))[..., None]
    return direct, composite


def _check_png(path: Path, min_side: int = 300, max_side: int = 4000) -> np.ndarray:
    """The only file in its directory, a PNG of sensible size; its pixels (H, W, 3|4)."""
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]
    assert path.read_bytes()[:8] == PNG_MAGIC
    pixels = mpimg.imread(path)
    assert pixels.ndim == 3 and pixels.shape[2] in (3, 4)
    assert min_side <= pixels.shape[0] <= max_side
    assert min_side <= pixels.shape[1] <= max_side
    assert pixels[..., :3].std() > 0.01  # something was drawn
    return pixels


# ---------------------------------------------------------------------------- error vs time


def test_error_vs_time_writes_png(tmp_path):
    out = tmp_path / "error_vs_time.png"
    error_vs_time_plot(_rows(), out, "error vs time")
    pixels = _check_png(out)
    assert pixels.shape[1] > pixels.shape[0]  # landscape


def test_error_vs_time_zero_errors(tmp_path):
    out = tmp_path / "zero.png"
    error_vs_time_plot(_rows(zero=True), out, "all exact")
    _check_png(out)


def test_error_vs_time_some_zero_and_zero_seconds(tmp_path):
    rows = _rows()
    rows[0]["error"] = 0.0
    rows[-1]["error"] = 0  # the reference itself
    rows[1]["seconds"] = 0.0
    out = tmp_path / "mixed.png"
    error_vs_time_plot(rows, out, "mixed", error_label="sky fit relative RMS")
    _check_png(out)


def test_error_vs_time_single_row_without_kind(tmp_path):
    out = tmp_path / "one.png"
    error_vs_time_plot([{"label": "x", "order": 2, "quality": "custom", "seconds": 3,
                         "error": 0.01}], out, "one point")
    _check_png(out)


def test_error_vs_time_overwrites_atomically(tmp_path):
    out = tmp_path / "plot.png"
    out.write_bytes(b"old")
    error_vs_time_plot(_rows(), out, "first")
    error_vs_time_plot(_rows(zero=True), out, "second")
    _check_png(out)


def test_error_vs_time_creates_directory(tmp_path):
    out = tmp_path / "report" / "figures" / "plot.png"
    error_vs_time_plot(_rows(), out, "nested")
    _check_png(out)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"error": -0.1}, ">= 0"),
        ({"error": float("nan")}, "finite"),
        ({"seconds": float("inf")}, "finite"),
        ({"seconds": "fast"}, "not a number"),
        ({"kind": "basis"}, "kind"),
    ],
)
def test_error_vs_time_bad_rows(tmp_path, change, message):
    rows = _rows()
    rows[2].update(change)
    with pytest.raises(PovskyError, match=message):
        error_vs_time_plot(rows, tmp_path / "bad.png", "bad")
    assert list(tmp_path.iterdir()) == []


def test_error_vs_time_missing_key_and_empty(tmp_path):
    rows = _rows()
    del rows[0]["seconds"]
    with pytest.raises(PovskyError, match="lacks seconds"):
        error_vs_time_plot(rows, tmp_path / "bad.png", "bad")
    with pytest.raises(PovskyError, match="no rows"):
        error_vs_time_plot([], tmp_path / "bad.png", "bad")
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_nothing_and_keeps_old_file(tmp_path, monkeypatch):
    out = tmp_path / "plot.png"
    out.write_bytes(b"previous")

    def boom(self, *args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(Figure, "savefig", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        error_vs_time_plot(_rows(), out, "fails")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plot.png"]
    assert out.read_bytes() == b"previous"


# ----------------------------------------------------------------------------- side by side


def test_side_by_side_writes_png(tmp_path):
    direct, composite = _images()
    out = tmp_path / "sbs.png"
    side_by_side(direct, composite, out, "direct vs composite")
    pixels = _check_png(out)
    assert pixels.shape[1] > 2.5 * pixels.shape[0]  # three panels in a row


def test_side_by_side_zero_error(tmp_path):
    direct, _ = _images()
    out = tmp_path / "same.png"
    side_by_side(direct, direct.copy(), out, "identical")
    _check_png(out)


def test_side_by_side_black_images(tmp_path):
    black = np.zeros((30, 40, 3))
    out = tmp_path / "black.png"
    side_by_side(black, black, out, "black")
    assert out.read_bytes()[:8] == PNG_MAGIC
    lit = black.copy()
    lit[5, 5] = 1.0  # infinite relative error on a black reference: clipped, no crash
    side_by_side(black, lit, out, "black reference, lit composite")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["black.png"]


def test_side_by_side_given_exposure_and_float32(tmp_path):
    direct, composite = _images(40, 30)  # portrait
    out = tmp_path / "exposed.png"
    side_by_side(direct.astype(np.float32), composite.astype(np.float32), out, "exposure 4",
                 exposure=4.0)
    _check_png(out, min_side=200)


@pytest.mark.parametrize("exposure", [0.0, -1.0, float("nan")])
def test_side_by_side_bad_exposure(tmp_path, exposure):
    direct, composite = _images()
    with pytest.raises(PovskyError, match="exposure"):
        side_by_side(direct, composite, tmp_path / "x.png", "bad", exposure=exposure)
    assert list(tmp_path.iterdir()) == []


def test_side_by_side_bad_input(tmp_path):
    direct, composite = _images()
    with pytest.raises(PovskyError, match="shapes differ"):
        side_by_side(direct, composite[:-1], tmp_path / "x.png", "bad")
    broken = composite.copy()
    broken[0, 0, 0] = np.nan
    with pytest.raises(PovskyError, match="non-finite"):
        side_by_side(direct, broken, tmp_path / "x.png", "bad")
    with pytest.raises(PovskyError, match="RGB"):
        side_by_side(direct[..., :2], composite[..., :2], tmp_path / "x.png", "bad")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------ tone mapping


def test_auto_exposure_puts_p99_at_white():
    img = np.random.default_rng(0).uniform(0.0, 5.0, (50, 50, 1)).repeat(3, axis=-1)
    k = auto_exposure(img)
    lum = img[..., 0]  # grey: luminance == value
    assert k == pytest.approx(1.0 / np.percentile(lum, 99))
    shown = to_display(img, k)
    assert np.mean(shown[..., 0] >= 1.0 - 1e-9) == pytest.approx(0.01, abs=0.002)


def test_auto_exposure_fallbacks():
    assert auto_exposure(np.zeros((4, 4, 3))) == 1.0
    sparse = np.zeros((20, 20, 3))
    sparse[0, 0] = 2.0  # the 99th percentile is 0: fall back to the maximum
    assert auto_exposure(sparse) == pytest.approx(0.5)


def test_to_display_srgb():
    x = np.array([[[0.0, 0.0031308, 0.18], [0.5, 1.0, 3.0]]])
    out = to_display(x, 1.0)
    assert out[0, 0] == pytest.approx([0.0, 0.04045, 0.4614], abs=1e-4)
    assert out[0, 1] == pytest.approx([0.7354, 1.0, 1.0], abs=1e-4)
    assert to_display(-x, 1.0).max() == 0.0
