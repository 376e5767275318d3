"""Tone curves, sRGB, and the lookup-table tone mapper against the direct formulas."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.compose.tonemap import (
    CURVES,
    ToneMapper,
    display_input,
    srgb_decode,
    srgb_encode,
    to_uint8,
    tone_curve,
    tonemap_direct,
    white_input,
)
from povsky.errors import PovskyError


def test_srgb_encode_exact_values():
    x = np.array([0.0, 0.0031308, 0.18, 0.5, 1.0, 2.0, -1.0], dtype=np.float32)
    v = srgb_encode(x)
    ref = [0.0, 12.92 * 0.0031308, 1.055 * 0.18 ** (1 / 2.4) - 0.055,
           1.055 * 0.5 ** (1 / 2.4) - 0.055, 1.0, 1.0, 0.0]
    assert np.allclose(v, ref, atol=2e-7)
    assert abs(v[3] - 0.7353569) < 1e-6
    # continuous at the joint, and decode inverts encode
    lo, hi = srgb_encode(np.float32([0.0031308 - 1e-7, 0.0031308 + 1e-7]))
    assert abs(hi - lo) < 1e-5
    t = np.linspace(0, 1, 1001)
    assert np.allclose(srgb_decode(srgb_encode(t)), t, atol=1e-6)


@pytest.mark.parametrize("curve", list(CURVES))
def test_curves_monotone_bounded(curve):
    x = np.concatenate([[-1.0, 0.0], np.geomspace(1e-5, 1e3, 2000)]).astype(np.float32)
    y = tone_curve(x, curve)
    assert y.dtype == np.float32 and y[0] == 0 and y[1] == 0
    assert np.all(np.diff(y) >= -1e-7) and y.min() >= 0 and y.max() <= 1
    assert y[-1] == pytest.approx(1.0, abs=1e-3)
    xw = white_input(curve)
    assert tonemap_direct(np.float32(xw), curve) == 255
    assert tonemap_direct(np.float32(xw * 0.999), curve) == 254
    assert tone_curve(np.float32(display_input(curve, 0.9)), curve) == pytest.approx(0.9, abs=1e-4)


def test_linear_is_clip_and_aces_is_narkowicz():
    x = np.float32([0.0, 0.25, 1.0, 3.0])
    assert np.allclose(tone_curve(x, "linear"), [0, 0.25, 1, 1])
    aces = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    assert np.allclose(tone_curve(x, "aces"), np.minimum(aces, 1), atol=1e-6)
    assert white_input("linear") == pytest.approx(float(srgb_decode(254.5 / 255)), abs=1e-5)


@pytest.mark.parametrize("curve", list(CURVES))
def test_lut_matches_direct_within_one_code(curve):
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-0.1, 0.02, 20000), rng.uniform(0, 1, 50000),
                        np.geomspace(1e-6, 100, 30000)]).astype(np.float32)
    tm = ToneMapper(curve)
    for exposure in (1.0, 0.37):
        fast = tm(x, exposure)
        ref = tonemap_direct(x, curve, exposure)
        diff = np.abs(fast.astype(int) - ref.astype(int))
        assert diff.max() <= 1
        assert np.mean(diff) < 0.02  # almost always exact (mostly off in the darkest codes)
    assert np.all(tm(np.float32([-5, np.inf, 1e30])) == [0, 255, 255])


@settings(max_examples=60, deadline=None)
@given(st.floats(-10, 1e4, allow_nan=False, width=32))
def test_lut_any_value(v):
    tm = _TM
    a = int(tm(np.float32([v]))[0])
    b = int(tonemap_direct(np.float32([v]), "aces")[0])
    assert abs(a - b) <= 1


_TM = ToneMapper("aces")


def test_map_indices_counts_negatives_and_works_in_place():
    tm = ToneMapper("linear")
    v = np.float32([-0.01, -0.0005, 0.0, 0.5, 2.0]) * np.float32(tm.index_scale)
    out, neg = tm.map_indices(v.copy(), negative_below=1e-3 * tm.index_scale)
    assert neg == 1
    assert list(out) == [0, 0, 0, int(to_uint8(srgb_encode(np.float32(0.5)))), 255]


def test_unknown_curve():
    with pytest.raises(PovskyError, match="tonemap"):
        ToneMapper("sepia")
