"""The frame-vectorised paths (issue 20: a year's skies and colour weights) agree with the
pointwise functions they replace: the colour on a fixed grid, the coloured least squares."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.daylight.frames import compass_to_math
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
