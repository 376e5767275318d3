"""A direct render of an unobstructed white Lambertian plane shows ``E_h / pi`` in luminance.

``E_h`` is povsky's own analytic horizontal illuminance (the sky's by quadrature,
:func:`povsky.sky.illuminance.horizontal_illuminance`, plus the beam ``E_n sin(el)``), in
the sky's kcd/m^2.  The pixel's luminance is Rec. 709 ``Y``, not the mean of R, G and B:
under Preetham's blue clear sky (sun 180/40) the channel mean is 15.5 % above ``Y``
(3.36 vs 2.91, measured), which once looked like a 15 % error of the render.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

SCENE = """#version 3.7;
camera { location <0, 10, 0> look_at <0, 0, 0> sky <0, 0, 1> angle 40 }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 ambient 0 emission 0 } }
"""
AZIMUTH, ELEVATION = 180.0, 40.0
_LUMA = np.array([0.2126, 0.7152, 0.0722])


def _analytic(b: float, with_sun: bool) -> float:
    """``E_h / pi`` (kcd/m^2) of the clear CIE sky of cloudiness ``b`` (and its sun)."""
    from povsky.daylight.frames import compass_to_math
    from povsky.daylight.photometry import beam_normal_illuminance
    from povsky.sky.illuminance import horizontal_illuminance
    from povsky.sky.models import parse_sky_model

    sky = parse_sky_model("cie:12")
    e = float(horizontal_illuminance(sky, compass_to_math(AZIMUTH, ELEVATION)[None], b)[0])
    if with_sun:
        e_n = float(np.atleast_1d(beam_normal_illuminance(np.array([ELEVATION]),
                                                          np.array([b]), sky))[0])
        e += e_n * math.sin(math.radians(ELEVATION))
    return e / math.pi


def _render(tmp_path: Path, **kw) -> np.ndarray:
    from povsky import api
    from povsky.images import read_exr

    scene = tmp_path / "white.pov"
    scene.write_text(SCENE)
    out = tmp_path / "white.exr"
    api.render(scene, sun=f"{AZIMUTH},{ELEVATION}", output=out, size="48x36", **kw)
    return np.asarray(read_exr(out), dtype=np.float64)[..., :3]


@pytest.mark.povray
@pytest.mark.timeout(120)
@pytest.mark.parametrize("sky, b, with_sun, colour", [
    ("clear", 1.0, False, "preetham"),  # measured Y 2.9075, E_h/pi 2.9077
    ("clear", 1.0, True, "none"),  # measured 19.8174, E_h/pi 19.8179
    ("overcast", 0.0, False, "none"),  # measured 4.3974, E_h/pi = 7 L_z / 9 4.3952
])
def test_a_white_plane_shows_the_horizontal_illuminance_over_pi(tmp_path, sky, b, with_sun,
                                                                 colour):
    rgb = _render(tmp_path, sky=sky, with_sun=with_sun, sky_colour=colour)
    y = float((rgb @ _LUMA).mean())
    assert y == pytest.approx(_analytic(b, with_sun), rel=5e-3)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_the_mean_of_the_channels_is_not_the_luminance_of_a_blue_sky(tmp_path):
    """The trap behind the 15 % gap: the blue sky's R, G, B mean is well above its Y."""
    rgb = _render(tmp_path, sky="clear")
    y = float((rgb @ _LUMA).mean())
    assert float(rgb.mean()) / y == pytest.approx(1.155, abs=0.02)
    assert y == pytest.approx(_analytic(1.0, False), rel=5e-3)
