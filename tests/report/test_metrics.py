"""Tests for povsky.metrics: known differences, edge cases, invariants, OIIO cross-check."""

from __future__ import annotations

import math

import numpy as np
import OpenImageIO as oiio  # noqa: N813
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from povsky.errors import PovskyError
from povsky.metrics import (
    FLOOR_FRACTION,
    KEYS,
    compare,
    compare_oiio,
    luminance,
    relative_error_map,
)

H, W = 6, 8


def _ref(seed: int = 0, lo: float = 0.2, hi: float = 3.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(lo, hi, (H, W, 3))


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


# ----------------------------------------------------------------------- known differences


def test_keys_exactly():
    r = _ref()
    assert tuple(compare(r, r)) == KEYS
    assert tuple(compare_oiio(r, r)) == KEYS


def test_identical():
    r = _ref()
    m = compare(r.copy(), r)
    assert m["rel_rms"] == 0.0
    assert m["psnr_db"] == math.inf
    assert m["max_abs"] == 0.0
    assert m["share_over_1pct"] == 0.0
    assert m["share_over_5pct"] == 0.0
    assert m["mean_reference"] == pytest.approx(r.mean(), rel=1e-15)


def test_constant_offset():
    r = np.full((H, W, 3), 2.0)
    r[0, 0] = 4.0  # peak 4
    c = 0.05  # 2.5 % of 2.0, 1.25 % of 4.0
    m = compare(r + c, r)
    assert m["rel_rms"] == pytest.approx(c / _rms(r), rel=1e-12)
    assert m["max_abs"] == pytest.approx(c, rel=1e-12)
    assert m["psnr_db"] == pytest.approx(20 * math.log10(4.0 / c), rel=1e-12)
    assert m["share_over_1pct"] == 1.0
    assert m["share_over_5pct"] == 0.0


def test_negative_offset_same_as_positive():
    r = _ref()
    up, down = compare(r + 0.1, r), compare(r - 0.1, r)
    for key in ("rel_rms", "psnr_db", "max_abs"):
        assert up[key] == pytest.approx(down[key], rel=1e-12)


@pytest.mark.parametrize("e", [1e-6, 0.003, 0.02, 0.2, -0.03])
def test_scaling_gives_rel_rms_e(e):
    r = _ref(1)
    m = compare((1 + e) * r, r)
    assert m["rel_rms"] == pytest.approx(abs(e), rel=1e-9)
    assert m["share_over_1pct"] == (1.0 if abs(e) > 0.01 else 0.0)
    assert m["share_over_5pct"] == (1.0 if abs(e) > 0.05 else 0.0)


def test_single_pixel_spike():
    r = _ref(2)
    t = r.copy()
    spike = 5.0
    t[3, 5, 1] += spike
    m = compare(t, r)
    assert m["share_over_1pct"] == pytest.approx(1 / (H * W))
    assert m["share_over_5pct"] == pytest.approx(1 / (H * W))
    assert m["max_abs"] == pytest.approx(spike)
    assert m["rel_rms"] == pytest.approx(spike / math.sqrt(H * W * 3) / _rms(r), rel=1e-12)
    assert m["psnr_db"] == pytest.approx(20 * math.log10(r.max() / (spike / math.sqrt(H * W * 3))))


def test_share_is_max_over_channels():
    """A pixel counts when any one channel is off (here only blue, 3 %)."""
    r = np.ones((H, W, 3))
    t = r.copy()
    t[:2, :, 2] *= 1.03  # 2 of 6 rows
    m = compare(t, r)
    assert m["share_over_1pct"] == pytest.approx(2 / H)
    assert m["share_over_5pct"] == 0.0


def test_floor_keeps_black_pixels_from_exploding():
    r = np.ones((H, W, 3))
    r[0, 0] = 0.0  # a black pixel; floor = FLOOR_FRACTION * mean(r) ~ 0.01
    floor = FLOOR_FRACTION * r.mean()
    small = r.copy()
    small[0, 0] = 0.5 * 0.01 * floor  # half the 1 % threshold at the floor
    assert compare(small, r)["share_over_1pct"] == 0.0
    big = r.copy()
    big[0, 0] = 2.0 * 0.05 * floor  # twice the 5 % threshold
    m = compare(big, r)
    assert m["share_over_1pct"] == pytest.approx(1 / (H * W))
    assert m["share_over_5pct"] == pytest.approx(1 / (H * W))
    loose = compare(big, r, floor_fraction=1.0)  # floor = mean: 0.1 % of it does not count
    assert loose["share_over_1pct"] == 0.0


def test_all_black_reference():
    z = np.zeros((H, W, 3))
    both = compare(z, z)
    assert both["rel_rms"] == 0.0
    assert both["psnr_db"] == math.inf
    assert both["share_over_1pct"] == 0.0
    assert both["mean_reference"] == 0.0
    t = z.copy()
    t[1, 1, 0] = 1e-4
    t[2, 3, :] = 0.5
    m = compare(t, z)
    assert m["rel_rms"] == math.inf
    assert m["psnr_db"] == -math.inf
    assert m["max_abs"] == 0.5
    assert m["share_over_1pct"] == pytest.approx(2 / (H * W))
    assert m["share_over_5pct"] == pytest.approx(2 / (H * W))


def test_psnr_known_value():
    r = np.ones((H, W, 3))
    t = r + 0.1  # rms 0.1, peak 1 -> 20 dB
    assert compare(t, r)["psnr_db"] == pytest.approx(20.0, abs=1e-9)


def test_float32_input_accepted():
    r = _ref().astype(np.float32)
    m = compare(r * np.float32(1.25), r)
    assert m["rel_rms"] == pytest.approx(0.25, rel=1e-6)


# ----------------------------------------------------------------------------------- errors


@pytest.mark.parametrize("func", [compare, compare_oiio])
def test_shape_mismatch(func):
    with pytest.raises(PovskyError, match="shapes differ"):
        func(np.zeros((4, 5, 3)), np.zeros((5, 4, 3)))


@pytest.mark.parametrize("func", [compare, compare_oiio])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", ["test", "reference"])
def test_non_finite(func, bad, where):
    good = _ref()
    broken = good.copy()
    broken[2, 3, 1] = bad
    args = (broken, good) if where == "test" else (good, broken)
    with pytest.raises(PovskyError, match=f"{where} image.*x=3, y=2, channel 1"):
        func(*args)


@pytest.mark.parametrize("shape", [(4, 5), (0, 5, 3), (2, 2, 2, 3)])
def test_bad_dimensions(shape):
    with pytest.raises(PovskyError, match="non-empty"):
        compare(np.zeros(shape), np.zeros(shape))


def test_oiio_bad_thresholds():
    r = _ref()
    with pytest.raises(PovskyError, match="positive"):
        compare_oiio(r, r, fail=0.0)


def test_luminance_needs_rgb():
    with pytest.raises(PovskyError, match="RGB"):
        luminance(np.zeros((2, 2, 4)))
    assert luminance(np.ones((2, 2, 3))) == pytest.approx(np.ones((2, 2)))


# -------------------------------------------------------------------- relative error map


def test_relative_error_map():
    r = np.ones((H, W, 3))
    r[0, 0] = 0.0
    t = r * 1.02
    t[0, 0] = 0.001
    m = relative_error_map(t, r)
    assert m.shape == (H, W)
    assert m[1, 1] == pytest.approx(0.02)
    floor = FLOOR_FRACTION * luminance(r).mean()
    assert m[0, 0] == pytest.approx(0.001 / floor)
    z = np.zeros((H, W, 3))
    zt = z.copy()
    zt[1, 2] = 1.0
    black = relative_error_map(zt, z)
    assert black[1, 2] == math.inf
    assert np.count_nonzero(black) == 1


# --------------------------------------------------------------------- OpenImageIO agreement


def _agree(key: str, ours: float, theirs: float, reference: np.ndarray,
           test: np.ndarray | None = None) -> bool:
    """Equal up to OIIO's single-precision arithmetic (see compare_oiio).

    OIIO's values carry absolute errors of ~1e-7 of the image magnitude, so ``rel_rms`` and
    ``psnr_db`` are compared as the RMS difference they stand for, in image units.
    """
    if key.startswith("share"):
        return ours == theirs
    peak = float(reference.max())
    if key == "psnr_db" and peak > 0:  # inf (identical in float32) stands for an RMS of 0
        ours, theirs = (peak * 10 ** (-v / 20) for v in (ours, theirs))
        key = "rms"
    if math.isinf(ours) or math.isinf(theirs):
        return ours == theirs
    scale = float(np.abs(reference).max())
    if test is not None:
        scale = max(scale, float(np.abs(test).max()))
    tol = 1e-6 * scale
    if key == "rel_rms":
        rms_ref = _rms(reference)
        return abs(ours - theirs) * rms_ref <= tol
    if key == "rms":
        return abs(ours - theirs) <= tol
    return math.isclose(ours, theirs, rel_tol=1e-6, abs_tol=tol)


def _cases() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    r = _ref(3)
    spike = r.copy()
    spike[4, 2, 0] += 3.0
    offset = np.full((H, W, 3), 2.0)
    black = np.zeros((H, W, 3))
    lit = black.copy()
    lit[1, 1] = 0.3
    dark = r.copy()
    dark[:2] = 0.0  # black rows: the floor decides there
    dark_t = dark * 1.03
    dark_t[0, :4] = 1e-3
    noise = r + np.random.default_rng(4).normal(0.0, 0.02, r.shape)
    return {
        "identical": (r.copy(), r),
        "offset": (offset + 0.05, offset),
        "scale 2 %": (1.02 * r, r),
        "scale 8 %": (1.08 * r, r),
        "scale -0.5 %": (0.995 * r, r),
        "spike": (spike, r),
        "black both": (black, black),
        "black reference": (lit, black),
        "dark rows": (dark_t, dark),
        "noise": (noise, r),
    }


@pytest.mark.parametrize("name", list(_cases()))
def test_oiio_agrees(name):
    t, r = _cases()[name]
    ours, theirs = compare(t, r), compare_oiio(t, r)
    for key in KEYS:
        assert _agree(key, ours[key], theirs[key], r, t), key


def test_oiio_relative_denominator_differs_near_threshold():
    """Documented difference: OIIO divides by mean(|t|, |r|), compare by |r|."""
    r = _ref(5)
    t = 1.0502 * r  # 5.02 % of r, but 5.02 / 1.0251 = 4.90 % of the mean
    assert compare(t, r)["share_over_5pct"] == 1.0
    assert compare_oiio(t, r)["share_over_5pct"] == 0.0


def test_oiio_native_psnr_peak_is_at_least_one():
    """Documented difference: OIIO's own PSNR uses max(1, max|A|, max|B|) as the peak."""
    for scale in (0.25, 1.0, 7.0):
        r = scale * _ref(6)
        t = r * 1.01
        t[0, 0, 0] += scale  # the test image has the larger maximum
        res = oiio.ImageBufAlgo.compare(oiio.ImageBuf(t), oiio.ImageBuf(r), 1.0, 1.0)
        peak = max(1.0, np.abs(t).max(), np.abs(r).max())
        native_psnr = float(res.PSNR)
        assert native_psnr == pytest.approx(20 * math.log10(peak / res.rms_error), rel=1e-6)
        ours = compare_oiio(t, r)["psnr_db"]
        assert ours == pytest.approx(20 * math.log10(r.max() / res.rms_error), abs=1e-4)
        assert ours == pytest.approx(compare(t, r)["psnr_db"], abs=1e-4)


# ------------------------------------------------------------------------------ properties

_values = st.one_of(st.just(0.0), st.floats(1e-3, 10.0))
_shapes = hnp.array_shapes(min_dims=3, max_dims=3, min_side=1, max_side=5).map(
    lambda s: (s[0], s[1], 3))


@st.composite
def _pairs(draw, signed: bool = False):
    shape = draw(_shapes)
    elems = st.one_of(_values, _values.map(lambda v: -v)) if signed else _values
    a = draw(hnp.arrays(np.float64, shape, elements=elems))
    b = draw(hnp.arrays(np.float64, shape, elements=elems))
    return a, b


def _same(x: float, y: float, rel: float = 1e-9, abs_: float = 0.0) -> bool:
    if math.isinf(x) or math.isinf(y):
        return x == y
    return math.isclose(x, y, rel_tol=rel, abs_tol=abs_)


@settings(max_examples=200, deadline=None)
@given(_pairs(signed=True), st.floats(1e-3, 1e3))
def test_rel_rms_scale_invariant(pair, k):
    a, b = pair
    assert _same(compare(k * a, k * b)["rel_rms"], compare(a, b)["rel_rms"])


@settings(max_examples=200, deadline=None)
@given(_pairs(), st.floats(1e-3, 1e3))
def test_psnr_scale_invariant(pair, k):
    a, b = pair
    # differences at float64 rounding (PSNR above ~250 dB, a 1e-12 error of the peak) change
    # with the rounding of k * a - k * b: no meaningful PSNR there (hypothesis found one)
    assume(not math.isfinite(compare(a, b)["psnr_db"]) or compare(a, b)["psnr_db"] < 250)
    assert _same(compare(k * a, k * b)["psnr_db"], compare(a, b)["psnr_db"], rel=0, abs_=1e-9)


@settings(max_examples=200, deadline=None)
@given(_pairs(signed=True), st.integers(-20, 20))
def test_power_of_two_scaling_is_exact(pair, j):
    """Scaling by 2**j is exact in binary floating point, so every ratio is unchanged."""
    a, b = pair
    k = 2.0**j
    m, mk = compare(a, b), compare(k * a, k * b)
    for key in ("rel_rms", "psnr_db", "share_over_1pct", "share_over_5pct"):
        assert mk[key] == m[key], key
    assert mk["max_abs"] == k * m["max_abs"]
    assert mk["mean_reference"] == pytest.approx(k * m["mean_reference"], rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(_pairs(signed=True))
def test_ranges(pair):
    a, b = pair
    m = compare(a, b)
    assert m["rel_rms"] >= 0.0
    assert m["max_abs"] >= 0.0
    assert 0.0 <= m["share_over_5pct"] <= m["share_over_1pct"] <= 1.0
    assert (m["rel_rms"] == 0.0) == np.array_equal(a, b)
    assert (m["psnr_db"] == math.inf) == np.array_equal(a, b)


@settings(max_examples=200, deadline=None)
@given(_pairs(signed=True))
def test_symmetric_cases(pair):
    a, b = pair
    ab, ba = compare(a, b), compare(b, a)
    assert ab["max_abs"] == ba["max_abs"]
    # a reference and its mirror image have the same RMS: rel_rms is then symmetric
    flipped = a[::-1, ::-1]
    assert _same(compare(a, flipped)["rel_rms"], compare(flipped, a)["rel_rms"], rel=1e-12)
    # an error and its negative are equally bad
    d = a - b
    plus, minus = compare(b + d, b), compare(b - d, b)
    assert _same(plus["rel_rms"], minus["rel_rms"], rel=1e-12)
    assert _same(plus["max_abs"], minus["max_abs"], rel=1e-12)


@settings(max_examples=100, deadline=None)
@given(_pairs(), st.randoms(use_true_random=False))
def test_pixel_order_does_not_matter(pair, rnd):
    a, b = pair
    h, w, _ = a.shape
    order = list(range(h * w))
    rnd.shuffle(order)
    pa = a.reshape(-1, 3)[order].reshape(a.shape)
    pb = b.reshape(-1, 3)[order].reshape(b.shape)
    m, mp = compare(a, b), compare(pa, pb)
    for key in KEYS:
        assert _same(m[key], mp[key], rel=1e-12), key


@st.composite
def _near_pairs(draw):
    """A reference and a slightly perturbed copy (relative errors around 1e-6 .. 1e-1)."""
    b = draw(hnp.arrays(np.float64, draw(_shapes), elements=_values))
    small = st.floats(1e-6, 0.1)
    e = draw(hnp.arrays(np.float64, b.shape,
                        elements=st.one_of(st.just(0.0), small, small.map(lambda v: -v))))
    scale = draw(st.sampled_from([1e-5, 1e-3, 1.0]))
    return b * (1 + scale * e) + scale * 1e-3 * e, b


@settings(max_examples=150, deadline=None)
@given(st.one_of(_pairs(), _near_pairs()))
def test_oiio_agrees_on_random_images(pair):
    """The global metrics agree everywhere (the shares may differ right at a threshold)."""
    a, b = pair
    ours, theirs = compare(a, b), compare_oiio(a, b)
    for key in ("rel_rms", "psnr_db", "max_abs", "mean_reference"):
        assert _agree(key, ours[key], theirs[key], b, a), key
