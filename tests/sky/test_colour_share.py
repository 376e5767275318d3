"""Overcast skies stay neutral (issue 20): the colour share of a sky (povsky.sky.colour
.cie_colour_share, shared_colour) in the compose targets, the bake's own-sky colour weights,
the exact seen sky and the direct renderer."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_frame_light, direct_sky_light
from povsky.daylight.frames import SceneFrame, compass_to_math
from povsky.pov.skysdl import sky_sphere_sdl
from povsky.sky.anysky import FrameSkies, frame_targets, parse_frame_skies
from povsky.sky.colour import (
    CIE_COLOUR_SHARE,
    RGB_TO_XYZ,
    cie_colour_share,
    shared_colour,
    sky_rgb,
)
from povsky.sky.colourfit import colour_image_weights, hemisphere_quadrature
from povsky.sky.models import CIE_SKIES, CieSky
from povsky.sky.weights import basis_spec, image_weights

SUN = compass_to_math(200.0, 35.0)


def test_overcast_types_are_neutral_partly_cloudy_half_clear_full():
    assert [cie_colour_share(CIE_SKIES[t]) for t in range(1, 16)] == [
        0.0] * 5 + [0.5] * 5 + [1.0] * 5
    assert CIE_COLOUR_SHARE[3] == 0.0
    assert cie_colour_share(CieSky(-1.0, -0.4, 10.0, -3.0, 0.45)) == 1.0  # custom: full


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(-1.0, 1.0), st.floats(0.0, 1.0),
       st.floats(1.0, 89.0), st.floats(1.7, 10.0))
def test_a_shared_colour_keeps_the_luminance_and_lies_between_grey_and_the_colour(
        w, x, z, sun_el, turbidity):
    u = np.array([x, np.sqrt(max(0.0, 1 - x * x - z * z)), z]) if x * x + z * z <= 1 else \
        np.array([x, 0.0, np.sqrt(max(0.0, 1 - x * x))])
    s = compass_to_math(120.0, sun_el)
    g = sky_rgb(u, s, turbidity)
    h = shared_colour(g, w)
    assert float(h @ RGB_TO_XYZ[1]) == pytest.approx(1.0, abs=1e-9)
    assert np.all(h >= -1e-12)
    assert np.all(h <= np.maximum(g, 1.0) + 1e-12) and np.all(h >= np.minimum(g, 1.0) - 1e-12)
    np.testing.assert_array_equal(shared_colour(g, 1.0), g)
    np.testing.assert_allclose(shared_colour(g, 0.0), 1.0)


def test_the_compose_targets_of_overcast_types_are_neutral():
    u = hemisphere_quadrature()[0]
    skies = parse_frame_skies(["cie:1", "cie:3", "cie:5", "cie:8", "cie:12"], 5)
    suns = np.repeat(SUN[None, :], 5, axis=0)
    t, _, _ = frame_targets(skies, suns, 1.0, u, colour=True)
    grey, _, _ = frame_targets(skies, suns, 1.0, u, colour=False)
    for i in range(3):  # CIE 1, 3, 5: every channel the grey sky
        np.testing.assert_allclose(t[i], np.repeat(grey[i][:, None], 3, axis=1), rtol=1e-12)
    assert np.abs(t[4, :, 2] - t[4, :, 0]).max() > 0.1 * t[4].max()  # CIE 12: blue
    half = np.abs(t[3, :, 2] - t[3, :, 0]).max()
    full = FrameSkies(skies.skies, skies.index, None, np.ones(5))
    tf, _, _ = frame_targets(full, suns, 1.0, u, colour=True)
    assert half == pytest.approx(0.5 * np.abs(tf[3, :, 2] - tf[3, :, 0]).max(), rel=1e-9)


def test_a_bake_in_an_overcast_type_composes_a_neutral_sky():
    spec = basis_spec("cie:3", 2, "solid-angle", "paper", overcast_image=True, lamps_image=False)
    suns = np.array([compass_to_math(az, el) for az, el in [(90, 10), (180, 60), (260, 30)]])
    b = np.array([1.0, 0.6, 1.0])
    w, res = colour_image_weights(spec, suns, b)
    grey = image_weights(spec, suns, b)
    for c in range(3):
        np.testing.assert_array_equal(w[:, c], grey)
    assert np.all(res == 0)


def test_the_direct_renderer_draws_overcast_types_grey_and_the_clear_sky_as_before():
    options = BakeOptions(size=(8, 6))
    grey = direct_sky_light(options, "cie:3", (200.0, 35.0), 1.0, with_sun=True,
                            sky_colour="preetham")
    assert grey.sky_colour is None and "sky_colour" not in grey.to_dict()
    assert grey.sun is None  # an overcast type (CIE 1-5) has no beam, whatever b
    partly = direct_sky_light(options, "cie:8", (200.0, 35.0), 1.0, with_sun=True,
                              sky_colour="preetham")
    assert partly.sun.rgb is not None and partly.sun.rgb[0] > partly.sun.rgb[2]  # coloured
    clear = direct_sky_light(options, "clear", (200.0, 35.0), 1.0, with_sun=True,
                             sky_colour="preetham")
    assert clear.sky_colour is not None and "share" not in clear.to_dict()["sky_colour"]
    half = direct_sky_light(options, "cie:8", (200.0, 35.0), 1.0, sky_colour="preetham")
    assert half.to_dict()["sky_colour"]["share"] == 0.5


def test_a_frames_share_reaches_the_sdl_and_its_bound():
    frame = SceneFrame.make((0.0, 1.0, 0.0))
    skies = FrameSkies((CIE_SKIES[12],), np.zeros(2, dtype=int), np.array([[5.0, 0.0]] * 2),
                       np.array([1.0, 0.25]))
    full = sky_sphere_sdl(direct_frame_light(skies, 0, SUN, sky_colour="preetham"), frame)
    part = sky_sphere_sdl(direct_frame_light(skies, 1, SUN, sky_colour="preetham"), frame)
    assert "1 + 0.25 * (povsky_gug0" in part and "1 + " not in full.split("povsky_g0 =")[1][:40]
    grey = direct_frame_light(skies, 1, SUN, sky_colour="none")
    assert grey.sky_colour is None
    with pytest.raises(ValueError):
        direct_frame_light(FrameSkies(skies.skies, skies.index, skies.scales,
                                      np.array([1.0, 1.5])), 1, SUN, sky_colour="preetham")
