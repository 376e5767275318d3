"""Bounded-memory frames (povsky.compose.streams, povsky.compose.units): the chunked
statistics, weights and linear frames equal the all-at-once ones; the tabulated sky
illuminance equals the quadrature; a year's timeline and key suns are linear in the frames."""

from __future__ import annotations

import resource
from types import SimpleNamespace

import numpy as np
import pytest

from povsky.compose.compositor import (
    channel_samples,
    exposure_scales,
    frame_statistic,
    luminance_samples,
    sample_pixels,
)
from povsky.compose.streams import (
    chunked_weights,
    frame_statistics,
    linear_frames,
    sample_luminances,
)

H, W, K, F = 12, 16, 5, 37


def _case(colour: bool):
    rng = np.random.default_rng(3)
    basis = rng.random((K, H * W * 3), dtype=np.float32)
    w = rng.random((F, 3, K) if colour else (F, K)).astype(np.float32)
    extra_images = rng.random((F, H * W * 3), dtype=np.float32) * 0.1
    extra_images[5] = 0.0

    def extra(i, m):
        return None if i == 0 and m == 1 else extra_images[i:i + m]

    return basis, w, extra_images, extra


@pytest.mark.parametrize("colour", [False, True])
@pytest.mark.parametrize("chunk", [1, 7, None])
def test_chunked_statistics_equal_the_whole(colour, chunk):
    basis, w, extra_images, extra = _case(colour)
    samples = channel_samples(basis) if colour else luminance_samples(basis)
    n_pix = H * W
    pix = sample_pixels(n_pix)
    ex = extra_images.reshape(F, n_pix, 3)[:, pix] @ np.array([0.2126, 0.7152, 0.0722],
                                                           dtype=np.float32)
    if chunk == 1:
        ex[0] = 0.0  # extra(0, 1) has no image
    whole = frame_statistic(w, samples, "logavg", ex)
    stats, tops = frame_statistics(w, samples, extra, n_pix, "logavg", chunk=chunk)
    np.testing.assert_allclose(stats, whole, rtol=1e-5)
    y = np.concatenate([y for _, y in sample_luminances(w, samples, extra, n_pix, chunk)])
    np.testing.assert_allclose(tops, np.percentile(y, 99.9, axis=1), rtol=1e-6)
    for mode in ("day", "frame"):
        np.testing.assert_allclose(
            exposure_scales(w, None, mode, statistic=stats),
            exposure_scales(w, samples, mode, extra_samples=ex), rtol=1e-5)


@pytest.mark.parametrize("colour", [False, True])
def test_linear_frames_are_the_composites(colour):
    basis, w, extra_images, extra = _case(colour)
    want = (np.einsum("fk,kp->fp", w, basis) if not colour else np.einsum(
        "fck,kpc->fpc", w, basis.reshape(K, -1, 3)).reshape(F, -1)) + extra_images
    got = np.stack([img.copy().reshape(-1) for _, img in
                    linear_frames(basis, w, H, W, lambda i, m: extra_images[i:i + m],
                                  chunk=6)])
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_chunked_weights_join_in_order():
    calls = []

    def weights_for(s, b):
        calls.append(len(s))
        return s[:, :2] * b[:, None], s[:, 2:] + 1.0

    suns = np.random.default_rng(0).normal(size=(300, 3))
    w, r = chunked_weights(weights_for, suns, np.linspace(0, 1, 300), chunk=128)
    assert calls == [128, 128, 44]
    np.testing.assert_allclose(w, suns[:, :2] * np.linspace(0, 1, 300)[:, None])
    np.testing.assert_allclose(r, suns[:, 2:] + 1.0)


def test_tabulated_sky_illuminance_equals_the_quadrature():
    from povsky.compose.units import frame_illuminances
    from povsky.daylight.frames import compass_to_math
    from povsky.sky.illuminance import horizontal_illuminance
    from povsky.sky.models import parse_sky_model
    from povsky.sky.scales import DEFAULT_TURBIDITY

    sky = parse_sky_model("cie:12")
    bake = SimpleNamespace(spec=SimpleNamespace(sky=sky, turbidity=DEFAULT_TURBIDITY))
    els = [-2.0, 0.3, 1.7, 4.2, 9.9, 23.0, 47.5, 71.0, 89.9]
    suns = np.stack([compass_to_math(37.0 * i, e) for i, e in enumerate(els)])
    for b in (1.0, 0.35, 0.0):
        lux = frame_illuminances(bake, suns, b)
        exact = horizontal_illuminance(sky, suns, b, DEFAULT_TURBIDITY) * 1000.0
        np.testing.assert_allclose(lux["sky_horizontal"], exact, rtol=1e-4, atol=1e-6)
    np.testing.assert_array_equal(lux["sun_normal"] == 0, True)  # b = 0: no beam
    lux = frame_illuminances(bake, suns, 1.0)
    assert lux["sun_normal"][0] == 0 and lux["sun_normal"][-1] == pytest.approx(90000, 0.01)
    np.testing.assert_allclose(lux["global_horizontal"],
                               lux["sun_horizontal"] + lux["sky_horizontal"])


@pytest.mark.timeout(120)
def test_a_year_timeline_and_key_suns_in_bounded_memory():
    """4448 frames: the timeline and the key-sun selection stay linear in F (no (F, F)
    array: 4448^2 doubles would be 158 MB)."""
    from povsky.api.settings import day_timeline
    from povsky.sky.fit import fit_indicatrix
    from povsky.sky.keysuns import select_key_suns
    from povsky.sky.models import parse_sky_model

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    year = day_timeline(date_from="2026-01-01", date_to="2026-12-31", step=60)
    assert len(year) == 4448
    sky = parse_sky_model("cie:12")
    keys = select_key_suns(fit_indicatrix(sky, 2), year.suns, 1e-3, sky=sky)
    assert keys.n_keys == 9  # a year of suns spans the whole order-2 space
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - before
    assert grown < 100, f"{grown:.0f} MB"
