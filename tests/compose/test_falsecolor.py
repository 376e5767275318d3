"""Falsecolour of luminance (povsky.compose.falsecolor) on synthetic images of known
luminance: a pixel of L cd/m^2 has the legend's colour at L; the scale is logarithmic,
ordered, labelled in cd/m^2 at the decades; bad ranges are refused naming the option."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from povsky.compose.falsecolor import Legend, auto_range, map_luminance, parse_range
from povsky.errors import ParameterError


@pytest.mark.parametrize("height", [36, 240, 600])
def test_a_pixel_has_the_legend_colour_at_its_luminance(height):
    lo, hi = 10.0, 10000.0
    legend = Legend(height, lo, hi)
    values = lo * (hi / lo) ** np.linspace(0.0, 0.999, 64)  # known luminances, cd/m^2
    image = legend.render(np.tile(values, (height, 1)))
    assert image.shape == (height, legend.width + 64, 3)
    for j, v in enumerate(values):
        assert tuple(image[0, legend.width + j]) == tuple(
            legend.strip[legend.row_of(float(v)), legend.bar_x0]), v


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.0, 6.0), st.floats(0.5, 5.0), st.floats(0.0, 0.9999),
       st.integers(24, 400))
@example(0.0, 0.5, 0.5, 24)  # t * bands an integer: numpy's and math's log10 differed by an ulp
def test_legend_property(log_lo, decades, t, height):
    """For any range and height: the colour of L is the bar's colour at L."""
    lo = 10.0**log_lo
    hi = lo * 10.0**decades
    legend = Legend(height, lo, hi)
    value = lo * (hi / lo) ** t
    got = map_luminance(np.array([value]), lo, hi, legend.lut)[0]
    assert tuple(got) == tuple(legend.strip[legend.row_of(value), legend.bar_x0])


def test_scale_is_logarithmic_ordered_and_clipped():
    legend = Legend(240, 1.0, 1000.0)
    # equal ratios take equal numbers of bands: 1 -> 10 -> 100 -> 1000
    bands = [legend._band(v) for v in (1.0, 10.0, 100.0, 999.999)]
    assert bands[1] - bands[0] == pytest.approx(bands[2] - bands[1], abs=1)
    rows = [legend.row_of(v) for v in (1.0, 10.0, 100.0, 999.0)]
    assert rows == sorted(rows, reverse=True)  # brighter higher on the bar
    ends = map_luminance(np.array([0.0, -5.0, 1e-9, 1e9, np.nan, np.inf]), 1.0, 1000.0,
                         legend.lut)
    np.testing.assert_array_equal(ends[:3], legend.lut[[0, 0, 0]])
    np.testing.assert_array_equal(ends[3], legend.lut[-1])
    # dark blue at the bottom, red at the top (turbo)
    assert legend.lut[0][2] > legend.lut[0][0] and legend.lut[-1][0] > legend.lut[-1][2]


def test_ticks_are_decades_with_labels():
    assert Legend(240, 1.0, 1000.0).ticks() == [1.0, 10.0, 100.0, 1000.0]
    assert Legend(240, 10.0, 1000.0).ticks() == [10.0, 20.0, 50.0, 100.0, 200.0, 500.0,
                                                 1000.0]
    strip = Legend(240, 1.0, 1000.0).strip
    text = strip[:, Legend(240, 1.0, 1000.0).bar_x1 + 5:]
    assert (text == 255).any()  # white labels drawn beside the bar


def test_auto_range_and_parse_range():
    y = np.full((10, 10), 50.0)
    y[0, 0] = 3000.0
    lo, hi = auto_range(y)
    assert hi >= np.percentile(y, 99.9) and math.isclose(hi / lo, 1000.0)
    assert auto_range(np.zeros(4)) == (1e-3, 1.0)
    assert parse_range("1,1e4") == (1.0, 1e4) and parse_range(None) is None
    for bad in ("0,10", "10,1", "a,b", "5", "1,inf"):
        with pytest.raises(ParameterError) as err:
            parse_range(bad)
        assert err.value.parameter == "falsecolor_range"


@pytest.mark.parametrize("text", ["1e-300,1e300", "1e-30,1e30", "1,1e21"])
def test_a_range_of_too_many_decades_is_refused(text):
    with pytest.raises(ParameterError, match="at most 20 decades"):
        parse_range(text)
    assert parse_range("1e-10,1e10") == (1e-10, 1e10)


def test_every_band_boundary_maps_to_the_bar_colour():
    """Values exactly on band boundaries (t * n an integer), where rounding decides."""
    for height in (24, 36, 100, 240):
        for lo, hi in ((1.0, 10.0**0.5), (1.0, 1000.0), (0.3, 7.0e4)):
            legend = Legend(height, lo, hi)
            n = legend.lut.shape[0]
            for k in range(n + 1):
                value = lo * (hi / lo) ** (k / n)
                got = map_luminance(np.array([value]), lo, hi, legend.lut)[0]
                assert tuple(got) == tuple(legend.strip[legend.row_of(value), legend.bar_x0])
