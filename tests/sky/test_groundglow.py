"""The ground glow's weight ``rho (E_h,sky + E_n max(sin el, 0)) / pi`` (kcd/m^2 from klux)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.errors import ParameterError
from povsky.sky.groundglow import (
    DEFAULT_GROUND_REFLECTANCE,
    frame_ground_weights,
    ground_weight,
)
from povsky.sky.models import parse_sky_model
from povsky.sky.scales import sky_scales

_lux = st.floats(0.0, 150.0, allow_nan=False)
_rho = st.floats(0.0, 1.0, allow_nan=False)
_scale = st.floats(0.0, 50.0, allow_nan=False)
_elevation = st.floats(-89.0, 89.0, allow_nan=False)


def _sun(elevation_deg: float, azimuth_deg: float = 30.0) -> np.ndarray:
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([[math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)]])


@settings(max_examples=200, deadline=None)
@given(e_sky=_lux, e_n=_lux, el=_elevation, rho=_rho, k=_scale)
def test_the_weight_is_linear_in_the_sky_and_sun(e_sky, e_n, el, rho, k):
    s = _sun(el)
    base = ground_weight([e_sky], [e_n], s, rho)
    assert ground_weight([k * e_sky], [k * e_n], s, rho) == pytest.approx(k * base, rel=1e-12,
                                                                           abs=1e-300)


@settings(max_examples=200, deadline=None)
@given(e_sky=_lux, e_n=_lux, el=_elevation, rho=_rho)
def test_the_weight_is_linear_in_the_reflectance(e_sky, e_n, el, rho):
    s = _sun(el)
    one = ground_weight([e_sky], [e_n], s, 1.0)
    assert ground_weight([e_sky], [e_n], s, rho) == pytest.approx(rho * one, rel=1e-12,
                                                                  abs=1e-300)


@settings(max_examples=100, deadline=None)
@given(e_n=_lux, el=st.floats(-89.0, 0.0), rho=_rho)
def test_the_weight_is_zero_at_night(e_n, el, rho):
    """No sky light and the sun at or below the horizon: its beam lights no ground."""
    assert ground_weight([0.0], [e_n], _sun(el), rho).tolist() == [0.0]


@settings(max_examples=100, deadline=None)
@given(lum=st.floats(0.01, 40.0), rho=_rho)
def test_a_uniform_sky_gives_rho_times_its_luminance(lum, rho):
    """E_h of a uniform sky of luminance L is pi L, so the glow is rho pi L / pi = rho L."""
    assert ground_weight([math.pi * lum], 0.0, None, rho)[0] == pytest.approx(rho * lum,
                                                                                rel=1e-12)


@pytest.mark.parametrize("el", [5.0, 30.0, 75.0])
def test_povskys_uniform_sky_gives_rho_times_its_luminance(el):
    """CIE 5 at b = 1 is uniform of luminance clear_scale: the quadrature's E_h is pi L."""
    sky = parse_sky_model("cie:5")
    s = _sun(el)
    lum = float(sky_scales(sky, s, 1.0)[0][0])
    w = frame_ground_weights(sky, s, 1.0, reflectance=0.2)
    assert w[0] == pytest.approx(0.2 * lum, rel=1e-4)


def test_the_beam_adds_its_horizontal_part():
    s = _sun(30.0)
    assert ground_weight([10.0], [80.0], s, 0.2)[0] == pytest.approx(
        0.2 * (10.0 + 80.0 * 0.5) / math.pi, rel=1e-12)
    assert DEFAULT_GROUND_REFLECTANCE == 0.2


@pytest.mark.parametrize("rho", [-0.1, 1.5, math.nan, "grass"])
def test_a_bad_reflectance_is_named(rho):
    with pytest.raises(ParameterError, match="ground_reflectance: expected a ground "
                                             "reflectance from 0 to 1"):
        ground_weight([10.0], 0.0, None, rho)


def test_bad_illuminances_and_a_beam_without_suns_are_named():
    with pytest.raises(ParameterError, match="sky_horizontal"):
        ground_weight([-1.0])
    with pytest.raises(ParameterError, match="beam_normal"):
        ground_weight([1.0], [math.nan], _sun(10.0))
    with pytest.raises(ParameterError, match="suns: a beam needs"):
        ground_weight([1.0], [5.0])
    with pytest.raises(ParameterError, match="suns: expected 2 sun directions"):
        ground_weight([1.0, 2.0], [5.0, 5.0], _sun(10.0))
