"""Tests for povsky.report.daylightmaps: a cell's pixels are the falsecolour band of its value
(band_index, as the legend), north up, a legend with its unit, dots for a points file."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from povsky.compose.falsecolor import band_index, falsecolor_lut
from povsky.errors import ParameterError
from povsky.report.daylightmaps import BANDS, MIN_CELL, NAN_COLOUR, plan_map
from povsky.sensors.points import PlaneGrid, SensorSet


def _plane(rows: int = 4, cols: int = 6, spacing: float = 0.5) -> SensorSet:
    """A y-up work plane at 0.8 over x in [0, cols*spacing], z in [1, 1 + rows*spacing]."""
    a = (np.arange(cols) + 0.5) * spacing
    b = 1.0 + (np.arange(rows) + 0.5) * spacing
    A, B = np.meshgrid(a, b)  # row-major: rows along b (z), cols along a (x)
    pts = np.column_stack([A.ravel(), np.full(A.size, 0.8), B.ravel()])
    plane = PlaneGrid((0.0, 1.0, 0.0), 0.8, (0, 2), (0.0, 1.0, cols * spacing,
                                                  1.0 + rows * spacing), spacing, (rows, cols))
    return SensorSet(pts, np.tile([0.0, 1.0, 0.0], (A.size, 1)), "work plane", (rows, cols),
                    plane)


def _pixels(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def _expected_log(values, lo, hi):
    return falsecolor_lut(BANDS)[band_index(values, lo, hi, BANDS)]


def test_each_cell_is_the_band_colour_of_its_value(tmp_path):
    s = _plane()
    values = np.geomspace(30.0, 9000.0, len(s))
    info = plan_map(values, s, tmp_path / "lux.png", unit="lux", title="E at noon",
                    vmin=10.0, vmax=10000.0)
    img = _pixels(info.path)
    assert info.cell >= MIN_CELL and (img.shape[1], img.shape[0]) == info.size
    expected = _expected_log(values, 10.0, 10000.0)
    half = info.cell // 2 - 1
    for i, (x, y) in enumerate(info.centres):
        block = img[y - half:y + half + 1, x - half:x + half + 1].reshape(-1, 3)
        assert (block == expected[i]).all(), i  # the whole cell, not only its centre


def test_north_up_east_right_and_the_grid_order(tmp_path):
    s = _plane(rows=3, cols=5)
    info = plan_map(np.arange(15.0), s, tmp_path / "o.png", unit="h", title="order")
    x, y = info.centres[:, 0], info.centres[:, 1]
    a, b = s.points[:, 0], s.points[:, 2]
    assert np.all(np.diff(x[:5]) == info.cell)  # +x (a) to the right along a row
    i_south, i_north = int(np.argmin(b)), int(np.argmax(b))
    assert y[i_north] < y[i_south]  # +z (b, north) up the page
    flipped = plan_map(np.arange(15.0), s, tmp_path / "f.png", unit="h", title="flipped",
                       north="-b")
    fy = flipped.centres[:, 1]
    assert fy[i_north] > fy[i_south]
    assert flipped.centres[int(np.argmax(a)), 0] < flipped.centres[int(np.argmin(a)), 0]


def test_linear_scale_cells_and_legend_rows_share_the_bands(tmp_path):
    s = _plane()
    values = np.linspace(0.3, 9.7, len(s))  # daylight factor, %
    info = plan_map(values, s, tmp_path / "df.png", unit="%", title="Daylight factor",
                    vmin=0.0, vmax=10.0)
    assert not info.log
    img = _pixels(info.path)
    lut = falsecolor_lut(BANDS)
    bands = band_index(10.0 ** (values / 10.0), 1.0, 10.0, BANDS)  # t = value share of range
    for i, (x, y) in enumerate(info.centres):
        assert tuple(img[y, x]) == tuple(lut[bands[i]])
    bx0, by0, bx1, by1 = info.bar
    assert by1 - by0 == BANDS
    for i in (0, len(s) // 2, len(s) - 1):  # the bar's row of a value shows its cell colour
        assert tuple(img[by1 - 1 - bands[i], (bx0 + bx1) // 2]) == tuple(img[info.centres[i][1],
                                                                          info.centres[i][0]])


def test_legend_title_and_ticks_are_drawn(tmp_path):
    s = _plane()
    info = plan_map(np.full(len(s), 500.0), s, tmp_path / "t.png", unit="lux",
                    title="A long title for the client: illuminance at 0.8 m")
    img = _pixels(info.path)
    white = np.array([255, 255, 255])
    bx0, by0, bx1, by1 = info.bar
    labels = img[by0:by1, bx1 + 4:]
    assert (np.abs(labels.astype(int) - white).sum(axis=2) > 100).sum() > 50  # tick labels
    unit_text = img[max(0, by0 - 24):by0 - 1, bx0:]
    assert (np.abs(unit_text.astype(int) - white).sum(axis=2) > 100).sum() > 10  # "lux"
    title = img[:36, :]
    assert (np.abs(title.astype(int) - white).sum(axis=2) > 100).sum() > 100
    plot_bottom = int(info.centres[:, 1].max()) + info.cell
    ticks = img[plot_bottom + 2:plot_bottom + 40, :bx0]
    assert (np.abs(ticks.astype(int) - white).sum(axis=2) > 100).sum() > 30  # scene ticks
    assert len(info.ticks) >= 3 and info.lo < 500.0 <= info.hi


def test_points_without_a_grid_are_dots_at_their_plan_position(tmp_path):
    pts = np.array([[0.0, 1.0, 0.0], [4.0, 1.2, 0.0], [0.0, 0.7, 3.0], [2.0, 1.0, 1.5]])
    s = SensorSet(pts, np.tile([0.0, 1.0, 0.0], (4, 1)), "points.pts")
    values = np.array([50.0, 400.0, 2500.0, np.nan])
    info = plan_map(values, s, tmp_path / "pts.png", unit="lux", title="points",
                    vmin=10, vmax=10000)
    img = _pixels(info.path)
    expected = _expected_log(values, 10.0, 10000.0)
    for i in range(3):
        x, y = info.centres[i]
        assert tuple(img[y, x]) == tuple(expected[i])
    assert tuple(img[info.centres[3][1], info.centres[3][0]]) == NAN_COLOUR
    (x0, y0), (x1, _), (_, y2) = info.centres[0], info.centres[1], info.centres[2]
    assert x1 > x0 and y2 < y0  # +x right, +z up
    assert x1 - x0 == pytest.approx((y0 - y2) * 4 / 3, abs=2)  # one scale for both axes


def test_refusals_write_nothing(tmp_path):
    s = _plane()
    with pytest.raises(ParameterError, match="3 values for 24 sensors"):
        plan_map(np.zeros(3), s, tmp_path / "a.png", unit="lux", title="t")
    with pytest.raises(ParameterError, match="unit"):
        plan_map(np.zeros(24), s, tmp_path / "a.png", unit="cd", title="t")
    with pytest.raises(ParameterError, match="vmin"):
        plan_map(np.ones(24), s, tmp_path / "a.png", unit="lux", title="t", vmin=0.0)
    assert not any(tmp_path.iterdir())
