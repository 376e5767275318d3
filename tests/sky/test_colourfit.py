"""Per-channel weights of the coloured sky (povsky.sky.colourfit): the luminance stays the
luminance weights', overcast stays neutral, the fit converges with the order."""

from __future__ import annotations

import numpy as np
import pytest

from povsky.daylight.frames import compass_to_math
from povsky.sky.colour import RGB_TO_XYZ, sky_rgb
from povsky.sky.colourfit import basis_functions, colour_image_weights, hemisphere_quadrature
from povsky.sky.keysuns import select_key_suns
from povsky.sky.models import gradation
from povsky.sky.weights import BasisSpec, basis_spec, image_weights

SUNS = np.array([compass_to_math(az, el) for az, el in
                 [(70, 4), (95, 20), (180, 72), (250, 40), (295, 2)]])
LUMA = RGB_TO_XYZ[1]


def test_quadrature_integrates_the_hemisphere():
    u, w = hemisphere_quadrature()
    assert w.sum() == pytest.approx(2 * np.pi)
    assert (w * u[:, 2]).sum() == pytest.approx(np.pi)  # cosine: pi


@pytest.mark.parametrize("overcast_image", [True, False])
def test_luminance_of_the_channels_is_the_luminance_weights(overcast_image):
    spec = basis_spec("cie:12", 2, "solid-angle", "paper", overcast_image=overcast_image,
                      lamps_image=True)
    b = np.array([1.0, 0.7, 1.0, 0.3, 1.0])
    w, res = colour_image_weights(spec, SUNS, b, lamps_gain=0.5)
    assert w.shape == (5, 3, spec.n_images) and res.shape == (5, 3)
    np.testing.assert_allclose(np.einsum("c,fck->fk", LUMA, w), image_weights(
        spec, SUNS, b, lamps_gain=0.5), atol=1e-9)
    assert np.all(w[:, :, -1] == 0.5)  # the lamps stay neutral
    # the channels differ: the sky is coloured
    assert np.abs(w[:, 2] - w[:, 0]).max() > 0.1 * np.abs(w).max()


def test_overcast_frames_are_neutral():
    spec = basis_spec("cie:12", 2, "solid-angle", "paper")
    w, res = colour_image_weights(spec, SUNS, 0.0)
    np.testing.assert_array_equal(w[:, 0], w[:, 1])
    np.testing.assert_array_equal(w[:, 1], w[:, 2])
    assert np.all(res == 0)


def test_the_fit_is_the_least_squares_of_the_coloured_sky():
    """The fitted channel sky is closer (in solid angle) to ``L2 P(u.s) g_c`` than the grey
    weights' sky, and the reported residual is that distance."""
    spec = basis_spec("cie:12", 2, "solid-angle", "paper")
    u, wq = hemisphere_quadrature()
    s = SUNS[1:2]
    w, res = colour_image_weights(spec, s, 1.0)
    grey = image_weights(spec, s, 1.0)
    from povsky.sky.scales import sky_scales

    clear, _ = sky_scales(spec, s, 1.0)
    lum = clear[0] * gradation(spec.sky, u[:, 2]) * np.polynomial.polynomial.polyval(
        np.clip(u @ s[0], -1, 1), spec.polynomial.monomial)
    target = lum[:, None] * sky_rgb(u, s[0][None, :], spec.turbidity)
    B = basis_functions(spec, u)
    for c in range(3):
        fit = B @ w[0, c, :B.shape[1]]
        plain = B @ grey[0, :B.shape[1]]
        err = np.sqrt(np.sum(wq * (fit - target[:, c]) ** 2))
        norm = np.sqrt(np.sum(wq * target[:, c] ** 2))
        assert err / norm == pytest.approx(res[0, c], rel=1e-6)
        assert err < np.sqrt(np.sum(wq * (plain - target[:, c]) ** 2))


def test_residual_falls_with_the_order():
    worst = []
    for order in (1, 2, 4):
        spec = basis_spec("cie:12", order, "solid-angle", "optimal")
        worst.append(colour_image_weights(spec, SUNS, 1.0)[1].max())
    assert worst[0] > worst[1] > worst[2]


def test_key_sun_basis():
    """A planned bake's key suns (least-squares luminance weights, nearly dependent along
    the day's path): the colour weights' luminance is its luminance weights to 1e-3, and the
    ridge keeps them of the grey weights' size (without it they reached +-940)."""
    from povsky.sky.fit import fit_indicatrix
    from povsky.sky.models import CLEAR

    poly = fit_indicatrix(CLEAR, 2, weighting="solid-angle")
    day = np.array([compass_to_math(az, el) for az, el in zip(
        np.linspace(60, 300, 25), 60 * np.sin(np.linspace(0.05, np.pi - 0.05, 25)),
        strict=True)])
    keys = select_key_suns(poly, day, sky=CLEAR, tolerance=1e-3)
    spec = BasisSpec(CLEAR, poly, keys.directions, True, False,
                     steering_mode="least-squares")
    w, res = colour_image_weights(spec, day, 1.0)
    lum = np.einsum("c,fck->fk", LUMA, w)
    grey = image_weights(spec, day, 1.0)
    assert np.abs(lum - grey).max() < 1e-3 * np.abs(grey).max()
    assert np.abs(w).max() < 2 * np.abs(grey).max()
    assert np.all(res[:, 1] < 0.05)
