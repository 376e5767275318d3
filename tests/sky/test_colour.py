"""The colour of daylight (povsky.sky.colour): Preetham's sky chromaticity against the paper's
printed polynomials, the sun's colour against pvlib's independent SPCTRL2, the data tables."""

from __future__ import annotations

import numpy as np
import pytest

from povsky.errors import PovskyError
from povsky.sky import colour
from povsky.sky.colour import RGB_TO_XYZ

LUMA = RGB_TO_XYZ[1]


def _zenith_by_hand(t: float, th: float) -> tuple[float, float]:
    """Preetham et al. 1999, appendix A.2, written out as printed:
    x_z = (0.00166 th^3 - 0.00375 th^2 + 0.00209 th) T^2
        + (-0.02903 th^3 + 0.06377 th^2 - 0.03202 th + 0.00394) T
        + (0.11693 th^3 - 0.21196 th^2 + 0.06052 th + 0.25886), and y_z likewise."""
    x = ((0.00166 * th**3 - 0.00375 * th**2 + 0.00209 * th) * t * t
         + (-0.02903 * th**3 + 0.06377 * th**2 - 0.03202 * th + 0.00394) * t
         + (0.11693 * th**3 - 0.21196 * th**2 + 0.06052 * th + 0.25886))
    y = ((0.00275 * th**3 - 0.00610 * th**2 + 0.00317 * th) * t * t
         + (-0.04214 * th**3 + 0.08970 * th**2 - 0.04153 * th + 0.00516) * t
         + (0.15346 * th**3 - 0.26756 * th**2 + 0.06670 * th + 0.26688) * 1.0)
    return x, y


@pytest.mark.parametrize("t, th, expected", [
    # the printed matrices' last column: a sun overhead, x_z = 0.00394 T + 0.25886
    (2.0, 0.0, (0.26674, 0.27720)),
    (4.0, 0.0, (0.27462, 0.28752)),
])
def test_zenith_chromaticity_is_the_papers_at_the_zenith(t, th, expected):
    assert colour.zenith_chromaticity(t, th) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("t", [2.0, 2.45, 3.0, 6.0])
@pytest.mark.parametrize("th", [0.3, 0.8, 1.2, 1.5])
def test_zenith_chromaticity_polynomials(t, th):
    assert colour.zenith_chromaticity(t, th) == pytest.approx(_zenith_by_hand(t, th), abs=1e-12)


def test_perez_coefficients_as_printed():
    cx, cy = colour.perez_coefficients(3.0)
    assert [float(v) for v in cx] == pytest.approx(
        [-0.0193 * 3 - 0.2592, -0.0665 * 3 + 0.0008, -0.0004 * 3 + 0.2125,
         -0.0641 * 3 - 0.8989, -0.0033 * 3 + 0.0452])
    assert [float(v) for v in cy] == pytest.approx(
        [-0.0167 * 3 - 0.2608, -0.0950 * 3 + 0.0092, -0.0079 * 3 + 0.2102,
         -0.0441 * 3 - 1.6537, -0.0109 * 3 + 0.0529])


def _sun(el_deg: float, az_deg: float = 0.0) -> np.ndarray:
    el, az = np.radians(el_deg), np.radians(az_deg)
    return np.array([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)])


def test_sky_chromaticity_at_the_zenith_is_the_zenith_value_and_normalised():
    s = _sun(35.0)
    x, y = colour.sky_chromaticity(np.array([0.0, 0.0, 1.0]), s, 2.45)
    assert (float(x), float(y)) == pytest.approx(
        _zenith_by_hand(2.45, np.radians(55.0)), abs=1e-12)


def test_the_clear_sky_is_blue_and_whiter_around_the_sun_and_at_the_horizon():
    s = _sun(30.0)
    zenith = colour.sky_rgb(np.array([0.0, 0.0, 1.0]), s, 2.45)
    opposite_horizon = colour.sky_rgb(np.array([0.0, -1.0, 0.02]), s, 2.45)
    near_sun = colour.sky_rgb(_sun(33.0), s, 2.45)
    assert zenith[2] > 3 * zenith[0]  # deep blue overhead
    assert near_sun[2] / near_sun[0] < 0.5 * zenith[2] / zenith[0]
    assert opposite_horizon[2] / opposite_horizon[0] < 0.5 * zenith[2] / zenith[0]


def test_the_colour_factor_keeps_the_luminance():
    rng = np.random.default_rng(1)
    u = rng.normal(size=(2000, 3))
    u[:, 2] = np.abs(u[:, 2])
    for el in (0.5, 5.0, 30.0, 80.0):
        g = colour.sky_rgb(u, _sun(el, 120.0), 2.45)
        assert np.all(g >= 0)
        np.testing.assert_allclose(g @ LUMA, 1.0, atol=1e-12)


def test_the_sun_reddens_monotonically_toward_the_horizon():
    zenith = np.linspace(0.0, 89.5, 90)
    rgb = colour.sun_rgb(zenith, 2.45)
    x, _ = colour.sun_chromaticity(zenith, 2.45)
    np.testing.assert_allclose(rgb @ LUMA, 1.0, atol=1e-12)
    assert np.all(np.diff(x) > 0)
    ratio = rgb[:, 0] / np.maximum(rgb[:, 2], 1e-9)
    assert np.all(np.diff(ratio) > 0)
    assert 1.2 < ratio[0] < 1.6  # slightly warm overhead
    assert rgb[-1, 2] < 0.1 * rgb[-1, 0]  # orange-red at the horizon


def test_more_turbidity_reddens_the_sun():
    assert (colour.sun_chromaticity(60.0, 6.0)[0] > colour.sun_chromaticity(60.0, 2.0)[0])


@pytest.mark.parametrize("zenith", [0.0, 30.0, 60.0, 75.0, 85.0])
def test_the_suns_colour_agrees_with_pvlibs_spectrl2(zenith):
    """Bird & Riordan's SPCTRL2 (pvlib, its own Rayleigh and aerosol formulas) with the same
    air mass, ozone and aerosol optical depth: the direct beam's chromaticity within 0.005."""
    pvlib = pytest.importorskip("pvlib")
    am = float(colour.air_mass(zenith))
    aod500 = 0.1
    r = pvlib.spectrum.spectrl2(
        apparent_zenith=zenith, aoi=zenith, surface_tilt=0, ground_albedo=0.2,
        surface_pressure=101325, relative_airmass=am, precipitable_water=0.0, ozone=0.35,
        aerosol_turbidity_500nm=aod500, dayofyear=1, alpha=1.3)
    cmf = colour.cmf_table()
    dni = np.interp(cmf[:, 0], r["wavelength"], np.asarray(r["dni"]).ravel())
    xyz = dni @ cmf[:, 1:]
    turbidity = (aod500 * 0.5**1.3 + 0.04586) / 0.04608  # the same beta at 1 um
    x, y = colour.sun_chromaticity(zenith, turbidity)
    assert (float(x), float(y)) == pytest.approx(tuple(xyz[:2] / xyz.sum()), abs=0.005)


def test_data_tables():
    cmf = colour.cmf_table()
    assert cmf.shape == (81, 4) and cmf[0, 0] == 380 and cmf[-1, 0] == 780
    assert cmf[np.argmax(cmf[:, 2]), 0] == 555 and cmf[:, 2].max() == 1.0
    white = cmf[:, 1:].sum(axis=0)  # the equal-energy spectrum: x = y = 1/3
    assert white[:2] / white.sum() == pytest.approx([1 / 3, 1 / 3], abs=1e-3)
    solar = colour.solar_table()
    assert solar[0, 0] == 380 and solar[-1, 0] == 780
    pvlib = pytest.importorskip("pvlib")
    from pvlib.spectrum.spectrl2 import _SPECTRL2_COEFFS as REF

    sel = (REF["wavelength"] >= 380) & (REF["wavelength"] <= 780)
    np.testing.assert_array_equal(solar[:, 1], REF["spectral_irradiance_et"][sel])
    np.testing.assert_array_equal(solar[:, 2], REF["ozone_absorption"][sel])
    assert pvlib is not None


def test_bad_turbidity_and_model_name():
    with pytest.raises(PovskyError, match="turbidity"):
        colour.sun_rgb(30.0, 0.5)
    with pytest.raises(PovskyError, match="sky_colour"):
        colour.check_sky_colour("rainbow")
