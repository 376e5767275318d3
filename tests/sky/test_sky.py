"""povsky.sky.models: CIE general skies, the paper's clear (eq. 9) and overcast (eq. 8) skies."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import unit, unit_vec

from povsky.errors import PovskyError
from povsky.sky.models import (
    CIE_SKIES,
    CLEAR,
    OVERCAST_TWILIGHT_DEG,
    CieSky,
    clear_sky,
    gradation,
    gradation_max,
    indicatrix,
    l1,
    overcast_sky,
    parse_sky_model,
    zenith_luminance_clear,
    zenith_luminance_overcast,
)

ZENITH = np.array([0.0, 0.0, 1.0])

# ISO 15469 table (docs/pov-facts.md), a b c d e
TABLE = {
    1: (4, -0.7, 0, -1, 0), 2: (4, -0.7, 2, -1.5, 0.15), 3: (1.1, -0.8, 0, -1, 0),
    4: (1.1, -0.8, 2, -1.5, 0.15), 5: (0, -1, 0, -1, 0), 6: (0, -1, 2, -1.5, 0.15),
    7: (0, -1, 5, -2.5, 0.3), 8: (0, -1, 10, -3, 0.45), 9: (-1, -0.55, 2, -1.5, 0.15),
    10: (-1, -0.55, 5, -2.5, 0.3), 11: (-1, -0.55, 10, -3, 0.45), 12: (-1, -0.32, 10, -3, 0.45),
    13: (-1, -0.32, 16, -3, 0.3), 14: (-1, -0.15, 16, -3, 0.3), 15: (-1, -0.15, 24, -2.8, 0.15),
}


def test_cie_table_and_clear_is_type_12():
    assert sorted(CIE_SKIES) == list(range(1, 16))
    for k, coeffs in TABLE.items():
        sky = CIE_SKIES[k]
        assert (sky.a, sky.b, sky.c, sky.d, sky.e) == coeffs
    assert CLEAR is CIE_SKIES[12]


def test_eq9_printed_constants():
    # 0.91 = 1 + c (exp(d chi) - exp(d pi/2)) with the exp(d chi) term taken out, 0.274 = L2(z)
    assert round(1 - 10 * np.exp(-3 * np.pi / 2), 2) == 0.91
    t = np.linspace(-1, 1, 11)
    rest = indicatrix(CLEAR, t) - 10 * np.exp(-3 * np.arccos(t)) - 0.45 * t**2
    assert np.allclose(rest, 0.9102, atol=5e-5)
    assert round(float(gradation(CLEAR, 1.0)), 3) == 0.274


def eq9_as_printed(u, s, k0=0.91, kz=0.274):
    t = np.clip(np.sum(u * s, axis=-1), -1, 1)
    num = (k0 + 10 * np.exp(-3 * np.arccos(t)) + 0.45 * t**2) * (1 - np.exp(-0.32 / u[..., 2]))
    return num / (kz * (k0 + 10 * np.exp(-3 * np.arccos(s[..., 2])) + 0.45 * s[..., 2] ** 2))


def test_clear_sky_is_eq9():
    rng = np.random.default_rng(1)
    u = unit(rng.normal(size=(500, 3)))
    u[:, 2] = np.abs(u[:, 2]) + 1e-3
    u = unit(u)
    s = unit(rng.normal(size=(500, 3)))
    exact = eq9_as_printed(u, s, k0=1 - 10 * np.exp(-1.5 * np.pi), kz=1 - np.exp(-0.32))
    assert np.allclose(clear_sky(u, s), exact, rtol=1e-12)
    assert np.allclose(clear_sky(u, s), eq9_as_printed(u, s), rtol=2e-3)


@settings(max_examples=100, deadline=None)
@given(unit_vec, st.sampled_from(sorted(CIE_SKIES)))
def test_zenith_value_is_one(s, k):
    assert float(clear_sky(ZENITH, s, CIE_SKIES[k])) == pytest.approx(1.0, rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(unit_vec, unit_vec, st.sampled_from(sorted(CIE_SKIES)))
def test_clear_sky_finite_nonnegative(u, s, k):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        val = float(clear_sky(u, s, CIE_SKIES[k]))
    assert np.isfinite(val) and val >= 0
    if u[2] <= 0:
        assert val == 0.0


def test_gradation_below_and_on_horizon_and_tiny():
    uz = np.array([-1.0, -1e-300, 0.0, -0.0, 5e-324, 1e-300, 1e-10, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for sky in CIE_SKIES.values():
            g = gradation(sky, uz)
            assert np.all(np.isfinite(g))
            assert np.all(g[:4] == 0.0)
            assert np.allclose(g[4:7], 1.0)  # phi -> 1 at the horizon
            assert g[7] == pytest.approx(1 + sky.a * np.exp(sky.b))
        assert gradation(CLEAR, np.nan) == 0.0


def test_gradation_max():
    uz = np.concatenate([np.geomspace(1e-8, 1e-2, 200), np.linspace(1e-2, 1, 2000)])
    for sky in CIE_SKIES.values():
        gmax = gradation_max(sky)
        assert gmax >= gradation(sky, uz).max() - 1e-12
        assert gmax <= gradation(sky, uz).max() + 1e-6  # attained (or the horizon limit)
    assert gradation_max(CIE_SKIES[1]) == pytest.approx(1 + 4 * np.exp(-0.7))
    assert gradation_max(CLEAR) == 1.0
    assert gradation_max(CIE_SKIES[5]) == 1.0


def test_indicatrix_clamps_and_is_one_at_right_angle():
    for sky in CIE_SKIES.values():
        assert float(indicatrix(sky, 0.0)) == pytest.approx(1.0, abs=1e-15)
        assert float(indicatrix(sky, 1 + 1e-9)) == float(indicatrix(sky, 1.0))
        assert float(indicatrix(sky, -1 - 1e-9)) == float(indicatrix(sky, -1.0))
        t = np.linspace(-1, 1, 20001)
        assert np.all(indicatrix(sky, t) > 0.5)  # positive on the whole sphere
    assert float(indicatrix(CLEAR, 1.0)) == pytest.approx(1 - 10 * np.exp(-1.5 * np.pi) + 10.45)


def test_l1_finite_everywhere_including_below_horizon():
    rng = np.random.default_rng(2)
    s = np.vstack([unit(rng.normal(size=(1000, 3))), [[0, 0, -1], [0, 0, 1], [1, 0, 0]],
                   [[1e-300, 1e-300, -1e-300]]])
    for sky in CIE_SKIES.values():
        v = l1(sky, s)
        assert v.shape == (len(s),)
        assert np.all(np.isfinite(v)) and np.all(v > 0)
    assert float(l1(CLEAR, [0, 0, 1])) == pytest.approx(1 / (0.27385 * 11.36), rel=1e-3)
    with pytest.raises(PovskyError):
        l1(CLEAR, [0, 0, 0])


def test_overcast_sky_eq8():
    u = unit(np.array([[0, 0, 1], [1, 0, 1], [1, 0, 0], [1, 0, -1], [0, 0, -1]]))
    assert np.allclose(overcast_sky(u), [1.0, (1 + np.sqrt(2)) / 3, 0.0, 0.0, 0.0])


def test_u_on_horizon_is_black():
    u = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    s = unit([0.3, 0.1, 0.5])
    assert np.all(clear_sky(u, s) == 0.0)
    assert np.all(overcast_sky(u) == 0.0)


def test_zenith_luminance_clear():
    el = np.array([10.0, 30.0, 60.0])
    expected = (1.376 * 2.45 - 1.81) * np.tan(np.radians(el)) + 0.38
    assert np.allclose(zenith_luminance_clear(el), expected)
    expected4 = (1.376 * 4 - 1.81) * np.tan(np.pi / 6) + 0.38
    assert np.allclose(zenith_luminance_clear(30.0, 4.0), expected4)
    assert float(zenith_luminance_clear(0.0)) == pytest.approx(0.38)
    # below the horizon: gensky's formula to its zero, -13.7 deg at T = 2.45
    zero = -np.degrees(np.arctan(0.38 / (1.376 * 2.45 - 1.81)))
    assert round(zero, 1) == -13.7
    assert float(zenith_luminance_clear(zero + 0.1)) > 0
    assert float(zenith_luminance_clear(zero - 0.1)) == 0
    # cap at 85 deg, finite at and beyond the zenith, NaN -> 0
    cap = float(zenith_luminance_clear(85.0))
    assert cap == pytest.approx((1.376 * 2.45 - 1.81) * np.tan(np.radians(85)) + 0.38)
    assert np.all(zenith_luminance_clear([85.0, 89.999, 90.0, 120.0]) == cap)
    assert float(zenith_luminance_clear(np.nan)) == 0.0
    grid = np.linspace(-90, 90, 100001)
    vals = zenith_luminance_clear(grid)
    assert np.all(np.isfinite(vals)) and np.all(vals >= 0)
    assert np.max(np.abs(np.diff(vals))) < 1e-2  # continuous (steepest near the 85 deg cap)
    assert zenith_luminance_clear(np.zeros((2, 3))).shape == (2, 3)


@pytest.mark.parametrize("turbidity", [1.0, 1.3, np.nan, np.inf])
def test_zenith_luminance_clear_bad_turbidity(turbidity):
    with pytest.raises(PovskyError, match="turbidity"):
        zenith_luminance_clear(30.0, turbidity)


def test_zenith_luminance_overcast():
    el = np.array([0.0, 10.0, 45.0, 90.0])
    assert np.allclose(zenith_luminance_overcast(el), 8.6 * np.sin(np.radians(el)) + 0.123)
    assert OVERCAST_TWILIGHT_DEG == -6.0
    assert float(zenith_luminance_overcast(-3.0)) == pytest.approx(0.123 / 2)
    assert np.all(zenith_luminance_overcast([-6.0, -10.0, -90.0, -200.0, np.nan]) == 0.0)
    grid = np.linspace(-90, 90, 100001)
    vals = zenith_luminance_overcast(grid)
    assert np.all(vals >= 0)
    assert np.max(np.abs(np.diff(vals))) < 1e-3  # continuous across the horizon and -6 deg


def test_parse_sky_model():
    assert parse_sky_model("cie:12") is CLEAR
    assert parse_sky_model(" CIE:7 ") is CIE_SKIES[7]
    assert parse_sky_model("clear") is CLEAR
    for bad in ["cie:0", "cie:16", "perez", "cie:", "cie:x", "12", ""]:
        with pytest.raises(PovskyError, match=r"cie:1 \.\. cie:15"):
            parse_sky_model(bad)
    with pytest.raises(PovskyError):
        parse_sky_model(12)


def test_cie_sky_validation():
    with pytest.raises(PovskyError, match="b must be negative"):
        CieSky(1, 0.0, 0, -1, 0)
    with pytest.raises(PovskyError, match="negative"):
        CieSky(-5, -0.1, 0, -1, 0)
    with pytest.raises(PovskyError, match="finite"):
        CieSky(np.nan, -0.1, 0, -1, 0)
