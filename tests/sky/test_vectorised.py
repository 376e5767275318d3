"""The frame-vectorised paths (issue 20: a year's skies and colour weights) agree with the
pointwise functions they replace: the colour on a fixed grid, the coloured least squares,
the Perez skies of many frames and their normalisation integral."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.daylight.frames import compass_to_math
from povsky.sky import perez as pz
from povsky.sky.colour import sky_rgb, sky_rgb_grid
from povsky.sky.colourfit import _Fit, clear_colour_weights, hemisphere_quadrature
from povsky.sky.weights import basis_spec

SUN = st.tuples(st.floats(0.0, 360.0), st.floats(-5.0, 90.0))


@settings(max_examples=25, deadline=None)
@given(st.lists(SUN, min_size=1, max_size=6), st.floats(1.7, 10.0))
def test_the_colour_on_a_grid_is_the_pointwise_colour(suns, turbidity):
    u = hemisphere_quadrature(12, 24)[0]
    s = np.array([compass_to_math(az, el) for az, el in suns])
    grid = sky_rgb_grid(u, s, turbidity)
    point = sky_rgb(u[None, :, :], s[:, None, :], turbidity)
    np.testing.assert_allclose(grid, point, rtol=0, atol=1e-12)


def test_the_chunked_colour_weights_are_the_per_frame_least_squares():
    spec = basis_spec("cie:12", 2, "solid-angle", "paper", overcast_image=True,
                      lamps_image=False)
    suns = np.array([compass_to_math(az, el) for az, el in
                     [(80, 1), (120, 25), (180, 70), (240, 40), (290, 5)]])
    w, res = clear_colour_weights(spec, suns)
    fit = _Fit(spec)
    grey = np.zeros((len(suns), fit.a.shape[1]))
    grey[:, :spec.n_sky_images] = spec.steering.weights(suns)
    for i, s in enumerate(suns):  # the fit written out per frame, pointwise colour
        t = np.clip(fit.u @ s, -1.0, 1.0)
        lum = fit.l2 * np.polynomial.polynomial.polyval(t, fit.monomial)
        target = lum[:, None] * sky_rgb(fit.u, s[None, :], fit.turbidity) * fit.sqrt_w[:, None]
        ref = grey[i][None, :] + (fit.pinv @ (target - (fit.a @ grey[i])[:, None])).T
        np.testing.assert_allclose(w[i], ref, rtol=0, atol=1e-9)
        err = np.linalg.norm(fit.a @ ref.T - target, axis=0) / np.linalg.norm(target, axis=0)
        np.testing.assert_allclose(res[i], err, rtol=1e-9)


def _integral_one(cf, zs, n=64):
    """The normalisation integral of one frame, written per frame (the loop the vectorised
    :func:`povsky.sky.perez.horizontal_integral` replaced): the reference."""
    x, w = np.polynomial.legendre.leggauss(n)
    t, wt = 0.5 * (x + 1.0), 0.5 * w
    zs = float(np.clip(zs, 0.0, np.pi / 2))
    cz, sz = np.cos(zs), np.sin(zs)
    edges = sorted({0.0, np.pi / 2 - zs, np.pi / 2 + zs, np.pi})
    g, wg = [], []
    for a, b in zip(edges[:-1], edges[1:], strict=False):
        if b - a > 1e-12:
            g.append(a + (b - a) * 0.5 * (x + 1.0))
            wg.append((b - a) * 0.5 * w)
    g, wg = np.concatenate(g), np.concatenate(wg)
    sg, cg = np.sin(g), np.cos(g)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lim = np.where(sz * sg > 1e-15, -cz * cg / (sz * sg), np.where(cz * cg > 0, -2.0, 2.0))
    psi_max = np.arccos(np.clip(lim, -1.0, 1.0))
    mu = cz * cg[:, None] + sz * sg[:, None] * np.cos(psi_max[:, None] * t[None, :])
    lv = pz.relative_luminance(mu, g[:, None], cf)
    return 2.0 * float(np.sum(lv * np.maximum(mu, 0.0) * (wg * sg * psi_max)[:, None]
                              * wt[None, :]))


FRAME = st.tuples(st.floats(0.0, 1000.0), st.floats(0.0, 500.0), st.floats(0.0, 95.0),
                  st.integers(1, 366))


@settings(max_examples=10, deadline=None)
@given(st.lists(FRAME, min_size=1, max_size=24))
def test_the_skies_of_many_frames_are_each_frames_sky(frames):
    dni, dhi, z, doy = (np.array(v, dtype=float) for v in zip(*frames, strict=True))
    z[::7] = 0.0  # the sun at the zenith and on the horizon: panels of zero width
    z[3::11] = 90.0
    many = pz.perez_skies(dni, dhi, z, doy.astype(int))
    for i, sky in enumerate(many):
        assert sky == pz.perez_sky(dni[i], dhi[i], z[i], int(doy[i]))
    # the normalisation integral of every frame at once, against the per-frame reference
    co = np.array([sky.coefficients for sky in many])
    zr = np.radians(np.minimum(z, 90.0))
    got = pz.horizontal_integral(co, zr)
    for i in range(len(many)):
        assert got[i] == pytest.approx(_integral_one(co[i], zr[i]), rel=1e-12)


def test_the_targets_of_many_frame_skies_are_each_frames_own():
    """anysky.frame_targets (all frames at once) against each frame's sky written out with
    the pointwise models: CIE types at gensky scales, and absolute Perez-like skies."""
    from povsky.sky.anysky import FrameSkies, frame_targets, parse_frame_skies
    from povsky.sky.colour import cie_colour_share, shared_colour
    from povsky.sky.models import CieSky, gradation, indicatrix
    from povsky.sky.scales import sky_scales

    u = hemisphere_quadrature(12, 24)[0]
    suns = np.array([compass_to_math(az, el) for az, el in
                     [(90, 5), (150, 40), (200, 70), (260, 20), (300, 1), (120, 55)]])
    b = np.array([1.0, 0.5, 1.0, 0.0, 1.0, 0.8])
    cie = parse_frame_skies(["cie:1", "cie:8", "cie:12", "cie:3", "cie:15", "cie:8"], 6)
    perez = FrameSkies(tuple(CieSky(-1.0 + 0.3 * k, -0.3 - 0.1 * k, 5.0 + k, -2.5, 0.2)
                             for k in range(6)), np.arange(6), np.abs(np.sin(np.arange(
                                 6.0)))[:, None] * [4.0, 0.0], np.linspace(0, 1, 6))
    for skies in (cie, perez):
        for colour in (False, True):
            got, clear, over = frame_targets(skies, suns, b, u, colour=colour)
            for i in range(6):
                sky = skies.sky(i)
                if skies.scales is None:
                    c, o = (float(v[0]) for v in sky_scales(sky, suns[i:i + 1], b[i:i + 1]))
                    share = cie_colour_share(sky)
                else:
                    (c, o), share = skies.scales[i], skies.colour[i]
                ref = c * gradation(sky, u[:, 2]) * indicatrix(sky, u @ suns[i])
                ov = o * np.where(u[:, 2] > 0, (1 + 2 * u[:, 2]) / 3, 0.0)
                if colour:
                    g = shared_colour(sky_rgb(u, suns[i][None, :], 2.45), share)
                    ref = ref[:, None] * g + ov[:, None]
                else:
                    ref = ref + ov
                np.testing.assert_allclose(got[i], ref, rtol=1e-12, atol=1e-14)
                assert (clear[i], over[i]) == (c, o)
