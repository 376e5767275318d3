"""The exact seen sky at pixels that see only sky (issue 20, the outdoor CIE 8 / 15 frames):
the composite there is the frame's exact sky whatever the weights and whatever the rounding
of the rendered sky images (they were 87-92 % of those frames' squared error)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from povsky.compose.exactsky import ExactSkyLayer
from povsky.daylight.frames import compass_to_math
from povsky.pov.lights import ESCAPE_HALF, ESCAPE_MID
from povsky.sky.anysky import frame_sky_weights, frame_targets, parse_frame_skies
from povsky.sky.colourfit import basis_functions
from povsky.sky.weights import basis_spec


def test_pure_sky_pixels_are_the_exact_sky_through_rounded_images_and_large_weights():
    rng = np.random.default_rng(5)
    spec = basis_spec("cie:12", 2, "solid-angle", "paper", overcast_image=True,
                      lamps_image=False)
    n = 300
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.05
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t = np.ones((n, 3))
    t[::3] = 0.6  # seen through glass: partly
    direction = t * (ESCAPE_MID + ESCAPE_HALF * d)
    basis_d = basis_functions(spec, d)  # (n, J)
    # the rendered sky images: the basis functions times the throughput, with a rounding
    # error of 2e-4 relative (half float's is 2^-12)
    images = (t[None, :, :] * basis_d.T[:, :, None]) * (
        1.0 + 2e-4 * rng.uniform(-1, 1, size=(basis_d.shape[1], n, 3)))
    bake = SimpleNamespace(width=n, height=1, spec=spec,
                           load_basis=lambda: images.reshape(images.shape[0], -1))
    suns = np.array([compass_to_math(208.6, 67.8)])
    skies = parse_frame_skies("cie:15", 1)
    w, _ = frame_sky_weights(lambda u: basis_functions(spec, u), skies, suns, 1.0)
    layer = ExactSkyLayer(bake, suns, 1.0, (direction, t), skies=skies, weights=w)
    composite = (w @ images.reshape(images.shape[0], -1)).reshape(n, 3) + layer.image(
        0).reshape(n, 3)
    exact, _, _ = frame_targets(skies, suns, 1.0, d)
    pure = np.all(t >= 0.999, axis=1)
    np.testing.assert_allclose(composite[pure], exact[0][pure, None] * np.ones(3),
                               rtol=1e-6)  # the image is float32
    # partly seen pixels keep the analytic correction: t exact plus the images' own rounding
    part = ~pure
    err = np.abs(composite[part] - t[part] * exact[0][part, None])
    assert err.max() <= 2e-4 * (np.abs(w[0]) @ np.abs(basis_d[part].T)).max() * 1.01
