"""The Perez all-weather sky (povsky.sky.perez): definitions against pvlib, the published
tables, the normalisation integral by an independent quadrature, clamps and properties."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pvlib
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate

from povsky.errors import PovskyError
from povsky.sky import perez as pz
from povsky.sky.models import CieSky, clear_sky

DATA = Path(pvlib.__file__).parent / "data"


# --------------------------------------------------------------------------------------------
# air mass, E0, clearness, brightness, bins: against pvlib


def test_air_mass_is_kasten_young_as_pvlib():
    z = np.linspace(0, 89.9, 300)
    ref = pvlib.atmosphere.get_relative_airmass(z, model="kastenyoung1989")
    np.testing.assert_allclose(pz.air_mass(z), ref, rtol=1e-12)
    assert pz.air_mass(0.0) == pytest.approx(1.0, abs=1e-3)
    assert pz.air_mass(90.0) == pytest.approx(37.92, abs=0.01)  # Kasten & Young's horizon value


def test_extraterrestrial_irradiance_is_spencer_as_pvlib():
    doy = np.arange(1, 366)
    ref = pvlib.irradiance.get_extra_radiation(doy, solar_constant=1367.0, method="spencer")
    np.testing.assert_allclose(pz.extraterrestrial_irradiance(doy), ref, rtol=1e-12)


def _pvlib_f2(dhi, dni, zenith_deg, doy):
    """pvlib's Perez irradiance model on a vertical surface facing away from the sun: its
    horizon component is DHI * F2(bin(epsilon), Delta, Z)."""
    am = pvlib.atmosphere.get_relative_airmass(zenith_deg, model="kastenyoung1989")
    e0 = pvlib.irradiance.get_extra_radiation(doy, solar_constant=1367.0, method="spencer")
    comp = pvlib.irradiance.perez(90.0, 0.0, dhi, dni, e0, zenith_deg, 180.0, am,
                                  return_components=True)
    return float(np.asarray(comp["poa_horizon"])) / dhi


@pytest.mark.parametrize(("dhi", "dni", "zenith"), [
    (300.0, 0.0, 60.0), (250.0, 60.0, 30.0), (180.0, 200.0, 45.0), (150.0, 350.0, 20.0),
    (120.0, 500.0, 50.0), (100.0, 700.0, 35.0), (60.0, 850.0, 25.0), (40.0, 900.0, 70.0),
])
def test_clearness_brightness_and_bin_agree_with_pvlib_perez(dhi, dni, zenith):
    """pvlib.irradiance.perez uses the same epsilon (kappa = 1.041, Z in radians), Delta =
    DHI m / E0 and 8 bins: its F2 must be what our epsilon's bin and Delta give in pvlib's
    own coefficient table."""
    doy = 172
    z = np.radians(zenith)
    eps = float(pz.sky_clearness(dhi, dni, z))
    delta = float(pz.sky_brightness(dhi, pz.air_mass(zenith), pz.extraterrestrial_irradiance(doy)))
    _f1c, f2c = pvlib.irradiance._get_perez_coefficients("allsitescomposite1990")
    k = int(pz.clearness_bin(eps))
    expected = f2c[k][0] + f2c[k][1] * delta + f2c[k][2] * z
    assert _pvlib_f2(dhi, dni, zenith, doy) == pytest.approx(expected, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("edge", pz.EPSILON_BINS)
def test_bin_edges_agree_with_pvlib(edge):
    """Just below an edge the lower bin, at and above it the upper (pvlib, gendaylit)."""
    dhi, zenith = 200.0, 40.0
    z = np.radians(zenith)
    k3 = pz.KAPPA * z**3
    for eps in (edge * (1 - 1e-9), edge * (1 + 1e-9)):
        dni = dhi * (eps * (1 + k3) - k3 - 1)
        got = float(pz.sky_clearness(dhi, dni, z))
        assert got == pytest.approx(eps, rel=1e-12)
        k = int(pz.clearness_bin(got))
        assert k == (pz.EPSILON_BINS.index(edge) + (1 if got >= edge else 0))
        _f1c, f2c = pvlib.irradiance._get_perez_coefficients("allsitescomposite1990")
        delta = float(pz.sky_brightness(dhi, pz.air_mass(zenith),
                                       pz.extraterrestrial_irradiance(172)))
        expected = f2c[k][0] + f2c[k][1] * delta + f2c[k][2] * z
        assert _pvlib_f2(dhi, dni, zenith, 172) == pytest.approx(expected, rel=1e-9)


# --------------------------------------------------------------------------------------------
# the published tables


def test_table_entries_as_published():
    """Spot entries of Perez, Seals & Michalsky (1993) Table 1 (bin, coefficient, x1..x4)."""
    t = pz.PEREZ_TABLE
    assert t.shape == (8, 5, 4)
    np.testing.assert_array_equal(t[0, 0], [1.3525, -0.2576, -0.2690, -1.4366])  # bin 1 a
    np.testing.assert_array_equal(t[0, 2], [2.8000, 0.6004, 1.2375, 1.0000])  # bin 1 c
    np.testing.assert_array_equal(t[3, 2], [33.3389, -18.3000, -62.2500, 52.0781])  # bin 4 c
    np.testing.assert_array_equal(t[7, 4], [1.5000, -0.6426, 1.8564, 0.5636])  # bin 8 e
    np.testing.assert_array_equal(t[:, 0, 0], [1.3525, -1.2219, -1.1000, -0.5484, -0.6000,
                                               -1.0156, -1.0000, -1.0500])  # a1 per bin


def test_coefficients_by_hand():
    """The formulas evaluated by hand (independently of the code's vectorisation)."""
    z, d = np.radians(30.0), 0.1
    a, b, c, dd, e = pz.raw_coefficients(8.0, d, z)
    assert a == pytest.approx(-1.0500 + 0.0289 * z + d * (0.4260 + 0.3590 * z), rel=1e-12)
    assert b == pytest.approx(-0.3250 + 0.1156 * z + d * (0.7781 + 0.0025 * z), rel=1e-12)
    assert c == pytest.approx(31.0625 - 14.5 * z + d * (-46.1148 + 55.375 * z), rel=1e-12)
    assert dd == pytest.approx(-7.2312 + 0.4050 * z + d * (13.35 + 0.6234 * z), rel=1e-12)
    assert e == pytest.approx(1.5 - 0.6426 * z + d * (1.8564 + 0.5636 * z), rel=1e-12)
    assert a == pytest.approx(-0.973471, abs=1e-6)  # -1.05 + 0.015132 + 0.061397
    # bin 1's special forms: c = exp((Delta (c1 + c2 Z))^c3) - c4, d = -exp(Delta (d1 + d2 Z))
    # + d3 + Delta d4
    z, d = np.radians(50.0), 0.3
    _, _, c, dd, _ = pz.raw_coefficients(1.02, d, z)
    assert c == pytest.approx(np.exp((d * (2.8 + 0.6004 * z)) ** 1.2375) - 1.0, rel=1e-12)
    assert dd == pytest.approx(-np.exp(d * (1.8734 + 0.6297 * z)) + 0.9738 + d * 0.2809,
                               rel=1e-12)


def test_efficacies_by_hand_and_the_water_formula():
    z, d, w = np.radians(40.0), 0.25, 2.0
    eps = 3.0  # bin 6
    assert pz.diffuse_efficacy(eps, d, z, w) == pytest.approx(
        106.42 + 3.83 * w - 36.15 * np.cos(z) - 28.83 * np.log(d), rel=1e-12)
    assert pz.direct_efficacy(eps, d, z, w) == pytest.approx(
        107.19 - 1.25 * w - 1.51 * np.exp(5.73 * z - 5) - 26.73 * d, rel=1e-12)
    assert pz.precipitable_water(10.0) == pytest.approx(np.exp(0.7 - 0.075))
    # bin 1 at a low sun: 57.20 - 4.55 W - 2.98 exp(5.73 Z - 5) + 117.12 Delta can fall
    # below 0, which is clipped
    assert pz.direct_efficacy(1.01, 0.01, np.radians(89.0), 4.0) == 0.0


def test_efficacies_against_the_tmy3_files_illuminances():
    """NSRDB modelled the illuminance columns of pvlib's Sand Point TMY3 file with Perez-type
    efficacies from its own precipitable water: our DHI and DNI efficacies reproduce them to
    ~1 % in the median (per bin within 15 %: the producers' zenith and model variant
    differ)."""
    d, meta = pvlib.iotools.read_tmy3(DATA / "703165TY.csv", map_variables=True)
    loc = pvlib.location.Location(meta["latitude"], meta["longitude"],
                                  altitude=meta["altitude"])
    mid = d.index - pd.Timedelta("30min")
    zen = loc.get_solarposition(mid).apparent_zenith.to_numpy()
    ok = (zen < 80) & (d.dhi.to_numpy() > 20)
    dhi, dni, zd = d.dhi.to_numpy()[ok], d.dni.to_numpy()[ok], zen[ok]
    z = np.radians(zd)
    eps = pz.sky_clearness(dhi, dni, z)
    delta = pz.sky_brightness(dhi, pz.air_mass(zd),
                             pz.extraterrestrial_irradiance(mid.day_of_year.to_numpy()[ok]))
    w = d["precipitable_water"].to_numpy()[ok]
    dh = d["DH illum (lx)"].to_numpy()[ok]
    dn = d["DN illum (lx)"].to_numpy()[ok]
    diffuse = dhi * pz.diffuse_efficacy(eps, delta, z, w) / np.where(dh > 0, dh, np.nan)
    beam = dni * pz.direct_efficacy(eps, delta, z, w) / np.where(dn > 0, dn, np.nan)
    assert 0.98 < np.nanmedian(diffuse) < 1.02
    assert 0.96 < np.nanmedian(beam[dni > 200]) < 1.02


# --------------------------------------------------------------------------------------------
# the normalisation integral


def _reference_integral(co, zenith_rad) -> float:
    """integral of lv cos(zeta) d omega in sun-centred coordinates (gamma, psi) with the
    horizon as exact limits in psi: adaptive quadrature (scipy.quad) in gamma, over breaks
    it finds itself, of a 400-point Gauss-Legendre rule in psi (the integrand is analytic in
    psi between the limits)."""
    cz, sz = np.cos(zenith_rad), np.sin(zenith_rad)
    x, w = np.polynomial.legendre.leggauss(400)

    def inner(g):
        if sz * np.sin(g) < 1e-15:
            pmax = np.pi if cz * np.cos(g) > 0 else 0.0
        else:
            pmax = float(np.arccos(np.clip(-cz * np.cos(g) / (sz * np.sin(g)), -1.0, 1.0)))
        psi = 0.5 * pmax * (x + 1.0)
        mu = cz * np.cos(g) + sz * np.sin(g) * np.cos(psi)
        f = pz.relative_luminance(mu, g, co) * np.maximum(mu, 0.0) * np.sin(g)
        return 0.5 * pmax * float(np.dot(w, f))

    val, _err = integrate.quad(inner, 0.0, np.pi, epsabs=1e-13, epsrel=1e-11, limit=400)
    return 2.0 * val


@pytest.mark.parametrize(("dni", "dhi", "zenith"), [
    (0.0, 250.0, 55.0),  # overcast, bin 1
    (400.0, 200.0, 35.0),  # intermediate
    (850.0, 90.0, 25.0),  # clear, bin 8
    (600.0, 60.0, 84.0),  # a low sun
])
def test_normalisation_integral(dni, dhi, zenith):
    """scale * integral(lv u_z) = DHI * diffuse efficacy (klux), to 1e-6, by an independent
    adaptive quadrature in other coordinates."""
    sky = pz.perez_sky(dni, dhi, zenith, 172, dew_point_c=12.0)
    z = np.radians(zenith)
    ref = _reference_integral(sky.coefficients, z)
    target = dhi * sky.diffuse_efficacy / 1000.0
    assert sky.scale * ref == pytest.approx(target, rel=1e-6)
    assert sky.diffuse_illuminance == pytest.approx(target, rel=1e-12)
    assert sky.beam_illuminance == pytest.approx(dni * sky.direct_efficacy / 1000.0)


def test_cie_form_is_the_same_sky():
    """zenith luminance * clear_sky(u, s, sky.cie) equals scale * lv everywhere."""
    sky = pz.perez_sky(500.0, 150.0, 40.0, 100, dew_point_c=5.0)
    s = np.array([0.0, np.sin(np.radians(40.0)), np.cos(np.radians(40.0))])
    rng = np.random.default_rng(1)
    u = rng.normal(size=(500, 3))
    u[:, 2] = np.abs(u[:, 2]) + 1e-3
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    direct = sky.luminance(u, s)
    via_cie = sky.zenith_luminance * clear_sky(u, s, sky.cie)
    np.testing.assert_allclose(via_cie, direct, rtol=1e-10)
    assert isinstance(sky.cie, CieSky)


# --------------------------------------------------------------------------------------------
# shapes that the model must have


def test_overcast_and_clear_shapes():
    over = pz.perez_sky(0.0, 200.0, 50.0, 172)
    assert over.bin == 1 and not over.sun
    zen = over.luminance([0, 0, 1], [0, 0.77, 0.64])
    hor = over.luminance([1, 0, 0.05], [0, 0.77, 0.64])
    assert 1.5 < zen / hor < 4  # brighter zenith (CIE overcast: 3)
    clear = pz.perez_sky(850.0, 80.0, 30.0, 172)
    assert clear.bin == 8 and clear.sun
    s = np.array([0.0, np.sin(np.radians(30)), np.cos(np.radians(30))])
    near = clear.luminance(s * 0.99 + np.array([0, 0, 0.01]), s)
    away = clear.luminance([1.0, 0.0, 0.6], s)
    assert near > 5 * away


# --------------------------------------------------------------------------------------------
# extreme cases


def test_dhi_zero_is_no_sky_and_dni_zero_no_sun():
    sky = pz.perez_sky(300.0, 0.0, 40.0, 172)
    assert not sky.sky and sky.scale == 0.0 and sky.zenith_luminance == 0.0 and sky.sun
    sky = pz.perez_sky(0.0, 120.0, 40.0, 172)
    assert sky.sky and not sky.sun and sky.beam_illuminance == 0.0


def test_sun_at_and_below_the_horizon():
    at = pz.perez_sky(50.0, 20.0, 90.0, 172)
    assert not at.sky and not at.sun
    low = pz.perez_sky(50.0, 20.0, 89.9, 172)
    assert low.sky and np.isfinite(low.scale) and low.scale > 0


def test_tiny_delta_and_bin_edges_are_finite_and_clamped():
    sky = pz.perez_sky(0.0, 0.5, 30.0, 172)  # Delta ~ 4e-4
    assert sky.delta < 0.01 and "Delta clipped into [0.01, 0.6]" in sky.clamps
    assert np.isfinite(sky.scale) and sky.scale > 0
    co_lo, _ = pz.coefficients(1.065 - 1e-12, 0.3, 0.5)
    co_hi, _ = pz.coefficients(1.065, 0.3, 0.5)
    assert np.all(np.isfinite(co_lo)) and np.all(np.isfinite(co_hi))


def test_positive_b_is_clipped_and_reported():
    # bin 7, sun near the zenith, bright: b = -0.3 + 0.1922 Z + Delta (0.7023 - 1.6317 Z) > 0
    raw = pz.raw_coefficients(5.0, 0.6, 0.05)
    assert raw[1] > 0
    co, flags = pz.coefficients(5.0, 0.6, 0.05)
    assert co[1] == pz.B_MAX and flags & 4
    CieSky(*co)  # the CIE constraints hold


def test_negative_indicatrix_is_raised():
    raw = pz.raw_coefficients(1.7, 0.6, 0.0)  # bin 4 at the zenith: c < -1 at gamma = 0
    assert 1 + raw[2] * np.exp(raw[3] * 0.0) + raw[4] < 0
    co, flags = pz.coefficients(1.7, 0.6, 0.0)
    assert flags & 16
    g = np.linspace(0, np.pi, 2001)
    assert (1 + co[2] * np.exp(co[3] * g) + co[4] * np.cos(g) ** 2).min() >= -1e-9


def test_bad_inputs():
    with pytest.raises(PovskyError, match="DNI and DHI"):
        pz.perez_sky(-1.0, 100.0, 30.0, 1)
    with pytest.raises(PovskyError, match="DNI and DHI"):
        pz.perez_sky(float("nan"), 100.0, 30.0, 1)


# --------------------------------------------------------------------------------------------
# properties (hypothesis)

_eps = st.floats(1.0, 15.0)
_delta = st.floats(1e-4, 1.0)
_zen = st.floats(0.0, 89.9)


@settings(max_examples=150, deadline=None)
@given(_eps, _delta, _zen)
def test_clamped_sky_is_positive_finite_and_cie(eps, delta, zen):
    co, _flags = pz.coefficients(eps, delta, np.radians(zen))
    a, b, c, d, e = co
    sky = CieSky(a, b, c, d, e)  # constructor constraints: b < 0, gradation >= 0
    assert sky.b < 0
    mu = np.linspace(1e-6, 1.0, 200)
    g = np.linspace(0.0, np.pi, 361)
    lv = pz.relative_luminance(mu[:, None], g[None, :], co)
    assert np.all(np.isfinite(lv)) and lv.min() >= -1e-9
    assert 1 + c * np.exp(d * np.pi / 2) > 0  # the CIE form's K


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 1000.0), st.floats(1.0, 600.0), st.floats(0.0, 89.5),
       st.integers(1, 365), st.one_of(st.none(), st.floats(-30.0, 30.0)))
def test_perez_sky_is_finite_and_normalised(dni, dhi, zen, doy, dew):
    sky = pz.perez_sky(dni, dhi, zen, doy, dew)
    assert np.isfinite(sky.scale) and sky.scale > 0 and sky.zenith_luminance >= 0
    assert sky.diffuse_efficacy > 0 and sky.direct_efficacy >= 0
    integral = float(pz.horizontal_integral(sky.coefficients, np.radians(zen), n=96))
    assert sky.scale * integral == pytest.approx(sky.diffuse_illuminance, rel=1e-7)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 7), st.floats(0.0, 1.0), st.floats(0.011, 0.59), st.floats(0.0, 1.55))
def test_coefficients_continuous_within_a_bin(k, frac, delta, z):
    """Inside a bin the coefficients are smooth in Delta and Z (clamps are min/max)."""
    lo = 1.0 if k == 0 else pz.EPSILON_BINS[k - 1]
    hi = pz.EPSILON_BINS[k] if k < 7 else 12.0
    eps = lo + (hi - lo) * (0.01 + 0.98 * frac)
    h = 1e-7
    c0, _ = pz.coefficients(eps, delta, z)
    c1, _ = pz.coefficients(eps, delta + h, z)
    c2, _ = pz.coefficients(eps, delta, z + h)
    scale = 1.0 + np.abs(c0)
    assert np.all(np.abs(c1 - c0) <= 1e-3 * scale)
    assert np.all(np.abs(c2 - c0) <= 1e-3 * scale)
