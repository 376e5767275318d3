"""CIE 171:2006-style analytic cases through povsky's sensor pipeline (issue 31).

One real bake of ``tests/scenes/analytic/roofboxes.pov`` seen from five sensors
(:func:`povsky.bake.sensorbake.sensor_bakes`, ``bake_sky``, ``render_ground``; N = 4096
cosine-weighted rays each, draft radiosity: the boxes are black, so nothing is interreflected):

* sensors 0-2: the floor centre of a closed black box under a centred square roof opening
  a x a at height h = 1, a/h = 0.5, 1, 2 (facing up);
* sensor 3: an unobstructed point facing up; sensor 4: an unobstructed vertical point facing +x.

The values are read as ``povsky daylight`` reads them: a uniform sky (CIE 5 at a fixed clear
scale of 1 kcd/m^2, :class:`povsky.sky.anysky.FrameSkies`) and the CIE overcast sky composed
from the basis by :func:`povsky.compose.sensorframes.sky_illuminance` (the exact seen sky on);
the daylight factor from :func:`povsky.api.daylightrun.daylight_factor`; the ground glow's image
weighted by :func:`povsky.sky.groundglow.ground_weight` and added by
:func:`povsky.sensors.annual.annual_illuminance`.

References: E = pi L (uniform), 7 pi / 9 Lz (overcast) for the open point; pi F L with the view
factor of a differential element to a centred parallel square (four times Howell's B-3); the
overcast sky through the opening by Gauss-Legendre quadrature over the opening; the vertical
surface (pi / 2)(1 + rho) L with the ground glow of reflectance rho under a uniform sky.
The measured errors are in docs/daylighting.md, "Analytic cases".
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

SCENE = Path(__file__).parent / "scenes" / "analytic" / "roofboxes.pov"
RAYS = 4096
#: the openings' a/h (sensors 0, 1, 2); h = 1
RATIOS = (0.5, 1.0, 2.0)
UP, SIDE = 3, 4  # the open sensors
POINTS = np.array([[0, 0, 0], [10, 0, 0], [20, 0, 0], [-1000, 0, 0], [-1000, 0, 0]], float)
NORMALS = np.array([[0, 1, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0]], float)
#: the unobstructed horizontal illuminance of the overcast sky per unit zenith luminance
OVERCAST_H = 7.0 * math.pi / 9.0
#: one frame's sun (math frame); a uniform or overcast sky does not depend on it
SUN = np.array([[0.3, -0.5, 0.8]]) / np.linalg.norm([0.3, -0.5, 0.8])
TOLERANCE = 0.03  # issue 31: the roof opening within 3 %


# -- the references ------------------------------------------------------------------------

def view_factor(a: float, h: float = 1.0) -> float:
    """The view factor of a differential element to a centred parallel square a x a at height
    h (four times Howell's B-3, element to a rectangle with its normal through a corner)."""
    x = a / (2.0 * h)
    s = x / math.sqrt(1.0 + x * x)
    return 4.0 / math.pi * s * math.atan(s)


def opening_integral(a: float, h: float = 1.0, overcast: bool = False, n: int = 64) -> float:
    """E / L (uniform) or E / Lz (CIE overcast, L = Lz (1 + 2 cos t) / 3) of a point under a
    square opening a x a at height h, by n x n Gauss-Legendre quadrature over the opening:
    dE = L cos t d(omega) = L h^2 / r^4 dA."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * a * x, 0.5 * a * w
    xx, zz = np.meshgrid(x, x)
    r2 = xx ** 2 + zz ** 2 + h * h
    f = h * h / r2 ** 2
    if overcast:
        f = f * (1.0 + 2.0 * h / np.sqrt(r2)) / 3.0
    return float(w @ f @ w)


def test_the_view_factor_is_the_textbook_values():
    """docs/sensors.md's E/L = pi F for a/h = 0.25, 0.5, 1, 2."""
    got = [math.pi * view_factor(a) for a in (0.25, 0.5, 1.0, 2.0)]
    assert got == pytest.approx([0.06123, 0.23084, 0.75227, 1.74084], abs=1e-5)


@settings(max_examples=50, deadline=None)
@given(st.floats(0.05, 4.0), st.floats(0.2, 5.0))
def test_the_quadrature_is_the_view_factor_and_the_overcast_lies_between(ratio, h):
    """The uniform quadrature is pi F; the overcast one lies between 1/3 and 1 of it (the
    luminance (1 + 2 cos t) / 3 is between 1/3 and 1) and below the open sky's 7 pi / 9."""
    a = ratio * h
    uniform = opening_integral(a, h, n=96)
    assert uniform == pytest.approx(math.pi * view_factor(a, h), rel=1e-6)
    overcast = opening_integral(a, h, overcast=True, n=96)
    assert uniform / 3.0 <= overcast <= uniform
    assert overcast < OVERCAST_H


# -- one bake ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def bake(tmp_path_factory):
    """The hemisphere bake (sky basis and overcast image) and the ground glow's image."""
    from povsky.api.settings import bake_options
    from povsky.bake.bakedir import load_bake
    from povsky.bake.sensorbake import bake_sky, render_ground, sensor_bakes
    from povsky.compose.sensorframes import image_illuminance
    from povsky.sensors.points import SensorSet

    sensors = SensorSet(POINTS, NORMALS, "analytic cases")
    base = bake_options(quality="draft", lights="drop", order=2)
    bakes = sensor_bakes(base, sensors, RAYS, tmp_path_factory.mktemp("analytic"))
    bake_sky(SCENE, bakes)
    sky_bake = load_bake(bakes.hemisphere_dir)
    ground = image_illuminance(render_ground(SCENE, bakes), sky_bake.width, sky_bake.height)
    return sky_bake, ground


def _composed(sky_bake, sky: str, scales, exact_sky: bool = True) -> np.ndarray:
    """(S,) lux of one frame of ``sky`` at absolute (clear, overcast) ``scales`` (kcd/m^2)."""
    from povsky.compose.sensorframes import sky_illuminance
    from povsky.sky.anysky import FrameSkies
    from povsky.sky.models import parse_sky_model

    skies = FrameSkies((parse_sky_model(sky),), np.zeros(1, int), scales=np.array([scales]))
    return sky_illuminance(sky_bake, SUN, skies, exact_sky=exact_sky, normals=NORMALS)[0]


@pytest.fixture(scope="module")
def uniform(bake):
    """E / L per sensor under the uniform sky (CIE 5, L = 1 kcd/m^2)."""
    return _composed(bake[0], "cie:5", (1.0, 0.0)) / 1000.0


@pytest.fixture(scope="module")
def overcast(bake):
    """E / Lz per sensor under the CIE overcast sky (Lz = 1 kcd/m^2)."""
    return _composed(bake[0], "cie:1", (0.0, 1.0)) / 1000.0


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_an_unobstructed_point_receives_pi_l_and_seven_pi_ninths_lz(uniform, overcast):
    assert uniform[UP] == pytest.approx(math.pi, rel=1e-3)
    assert overcast[UP] == pytest.approx(OVERCAST_H, rel=1e-3)


@pytest.mark.povray
@pytest.mark.timeout(120)
@pytest.mark.parametrize("i", range(len(RATIOS)))
def test_a_roof_opening_under_a_uniform_sky_is_the_view_factor(uniform, i):
    expected = math.pi * view_factor(RATIOS[i])
    assert uniform[i] == pytest.approx(expected, rel=TOLERANCE)


@pytest.mark.povray
@pytest.mark.timeout(120)
@pytest.mark.parametrize("i", range(len(RATIOS)))
def test_a_roof_opening_under_the_overcast_sky_is_its_quadrature(overcast, i):
    expected = opening_integral(RATIOS[i], overcast=True)
    assert overcast[i] == pytest.approx(expected, rel=TOLERANCE)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_the_daylight_factor_under_a_roof_opening_is_its_quadrature(bake):
    """DF = 100 E / E_h,open under the overcast sky, read by ``daylight_factor`` from the
    bake's overcast image, with and without the ground glow (the box hides the ground)."""
    from povsky.api.daylightrun import daylight_factor

    sky_bake, ground = bake
    expected = [100.0 * opening_integral(r, overcast=True) / OVERCAST_H for r in RATIOS]
    for glow, rho in ((None, 0.0), (ground, 0.2)):
        df = daylight_factor(sky_bake, glow, rho)
        assert df[:3] == pytest.approx(expected, rel=TOLERANCE)
        assert df[UP] == pytest.approx(100.0, rel=1e-3)
    assert np.all(ground[:UP] == 0.0)  # no ray of a roof-opening sensor reaches the ground


@pytest.mark.povray
@pytest.mark.timeout(120)
@pytest.mark.parametrize("rho", [0.0, 0.2])
def test_a_vertical_surface_gets_half_the_sky_and_the_ground_glow(bake, uniform, rho):
    """E = (pi / 2)(1 + rho) L (1.885 L at rho = 0.2) through the composed path: the uniform
    sky from the basis plus the ground image weighted by rho E_h / pi (``ground_weight`` of
    the sky's horizontal illuminance pi L) in ``annual_illuminance``."""
    from povsky.sensors.annual import annual_illuminance
    from povsky.sky.groundglow import ground_weight

    _, ground = bake
    sky = 1000.0 * uniform[None, :]
    zeros = np.zeros_like(sky)
    weight = ground_weight(np.array([math.pi]), 0.0, None, rho)  # E_h = pi L klux
    total, direct = annual_illuminance(sky, np.zeros(1), zeros, zeros, ground, weight)
    e = total[0] / 1000.0
    assert np.all(direct == 0.0)
    assert e[SIDE] == pytest.approx(0.5 * math.pi * (1.0 + rho), rel=3e-3)
    assert e[UP] == pytest.approx(math.pi, rel=1e-3)  # a horizontal sensor: the sky alone
    if rho == 0.2:
        assert e[SIDE] == pytest.approx(1.885, abs=0.005)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_the_ground_image_of_a_vertical_sensor_is_half_a_unit_hemisphere(bake):
    _, ground = bake
    assert ground[SIDE] / 1000.0 == pytest.approx(0.5 * math.pi, rel=5e-3)
    assert ground[UP] == 0.0


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_the_exact_sky_keeps_a_vertical_sensors_horizon(uniform):
    """The escape pass holds a direction to ~1/64, which put rays up to 1.4 deg above the
    horizon below it (0.4954 pi L, not 0.5); the sensors' own ray directions, where the
    escape agrees with them, keep the horizon (Bake.refine_escape)."""
    assert uniform[SIDE] == pytest.approx(0.5 * math.pi, rel=3e-3)
