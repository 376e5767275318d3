"""povsky.daylight.photometry and povsky.sky.illuminance: the sun's beam and the sky's light."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import dblquad

from povsky.daylight.frames import compass_to_math
from povsky.daylight.photometry import (
    beam_colour,
    beam_normal_illuminance,
    disc_radiance_per_colour,
    sun_solid_angle,
)
from povsky.errors import PovskyError
from povsky.sky.illuminance import horizontal_illuminance, overcast_horizontal_factor
from povsky.sky.models import CLEAR, gradation, indicatrix
from povsky.sky.scales import sky_scales


def test_gensky_beam_at_reference_elevations():
    # 1.5e9 cd/m2 x 6e-5 sr x (1.147 - 0.147 / sin el), floored at sin el = 0.16
    assert beam_normal_illuminance(90.0) == pytest.approx(90.0)
    assert beam_normal_illuminance(30.0) == pytest.approx(90 * (1.147 - 0.147 / 0.5))
    low = 90 * (1.147 - 0.147 / 0.16)
    assert beam_normal_illuminance(5.0) == pytest.approx(low)
    assert beam_normal_illuminance(0.5) == pytest.approx(low)
    assert beam_normal_illuminance(0.0) == 0.0
    assert beam_normal_illuminance(-3.0) == 0.0


@given(st.floats(-90, 90), st.floats(-90, 90), st.floats(0, 1))
def test_beam_grows_with_elevation_and_scales_with_b(e1, e2, b):
    lo, hi = sorted((e1, e2))
    assert beam_normal_illuminance(lo) <= beam_normal_illuminance(hi) + 1e-12
    assert beam_normal_illuminance(hi, b) == pytest.approx(b * beam_normal_illuminance(hi))
    assert beam_colour(hi, b) == pytest.approx(beam_normal_illuminance(hi, b) / math.pi)


def test_bad_inputs_are_refused():
    with pytest.raises(PovskyError, match="finite"):
        beam_normal_illuminance(float("nan"))
    with pytest.raises(PovskyError, match=r"\[0, 1\]"):
        beam_normal_illuminance(30.0, 1.5)
    with pytest.raises(PovskyError, match="diameter"):
        sun_solid_angle(0.0)


def test_disc_solid_angle_and_radiance():
    omega = sun_solid_angle(0.53)
    assert omega == pytest.approx(math.pi * math.radians(0.265) ** 2, rel=1e-5)
    # unit colour = irradiance pi: the disc's radiance times its solid angle gives that back
    assert disc_radiance_per_colour() * omega == pytest.approx(math.pi)
    assert disc_radiance_per_colour() < 65504  # fits half float


def test_overcast_horizontal_factor_is_seven_pi_over_nine():
    assert overcast_horizontal_factor() == pytest.approx(7 * math.pi / 9)


@pytest.mark.parametrize(("az", "el", "b"), [(180.0, 60.0, 1.0), (100.0, 15.0, 1.0),
                                             (250.0, 35.0, 0.4), (0.0, 2.0, 0.0)])
def test_sky_horizontal_illuminance_matches_scipy_quadrature(az, el, b):
    s = compass_to_math(az, el)
    clear, overcast = sky_scales(CLEAR, s[None], b)

    def radiance(theta, phi):  # theta from the zenith
        u = np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi),
                      math.cos(theta)])
        clear_part = gradation(CLEAR, u[2]) * indicatrix(CLEAR, float(np.clip(u @ s, -1, 1)))
        return float(clear[0] * clear_part + overcast[0] * (1 + 2 * u[2]) / 3)

    want, _ = dblquad(lambda th, ph: radiance(th, ph) * math.cos(th) * math.sin(th),
                      0, 2 * math.pi, 0, math.pi / 2, epsabs=1e-6, epsrel=1e-6)
    got = horizontal_illuminance(CLEAR, s[None], b)[0]
    assert got == pytest.approx(want, rel=2e-3)


@settings(max_examples=20, deadline=None)
@given(st.floats(0, 360), st.floats(1, 89))
def test_sky_illuminance_is_positive_and_below_the_sun_at_high_elevations(az, el):
    s = compass_to_math(az, el)
    e_sky = horizontal_illuminance(CLEAR, s[None])[0]
    assert e_sky > 0
    if el > 30:  # a clear sky gives a fraction of the sun's light on a horizontal surface
        assert e_sky < beam_normal_illuminance(el) * math.sin(math.radians(el))
