"""The one frame model (povsky/compose/frame.py): a steerable bake and a key-time day are both
frame sources, and a frame is ``weights @ images`` plus its per-frame images for either."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from povsky import api
from povsky.bake.bakedir import load_bake
from povsky.compose import outputs
from povsky.compose.frame import (
    Extras,
    FrameParts,
    FrameSource,
    SteerableFrames,
    composite,
    frame_source,
    layer_roles,
    layer_weights,
)
from povsky.compose.keybake import load_keytime_bake
from povsky.daylight.timeline import build_timeline
from povsky.errors import ParameterError
from povsky.images import read_exr
from povsky.report.day import compose_frames_like_animate

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "interior.pov"
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
DATE = "2026-06-21"
TINY = {"size": "48x36", "quality": "draft"}


class _Fixed:
    """A per-frame layer with given images (F, P)."""

    def __init__(self, images: np.ndarray) -> None:
        self.images = images

    def extra(self, first: int, m: int) -> np.ndarray:
        return self.images[first:first + m]

    def samples(self) -> np.ndarray:  # pragma: no cover - not used here
        raise NotImplementedError


finite = st.floats(-1e3, 1e3, width=32)


@settings(max_examples=60, deadline=None)
@given(data=st.data(), n_frames=st.integers(1, 4), k=st.integers(0, 3),
       n_pix=st.integers(1, 5), colour=st.booleans(), extra=st.booleans())
def test_a_composite_is_the_weighted_images_plus_the_frame_images(data, n_frames, k, n_pix,
                                                                  colour, extra):
    p = 3 * n_pix
    basis = data.draw(arrays(np.float32, (k, p), elements=finite))
    shape = (n_frames, 3, k) if colour else (n_frames, k)
    w = data.draw(arrays(np.float32, shape, elements=finite))
    images = data.draw(arrays(np.float32, (n_frames, p), elements=finite))
    parts = FrameParts(basis=basis, weights=w,
                       extras=Extras(_Fixed(images)) if extra else Extras())
    for i in range(n_frames):
        b3 = basis.reshape(k, n_pix, 3).astype(np.float64)
        if colour:
            want = np.einsum("ck,kpc->pc", w[i].astype(np.float64), b3).reshape(-1)
        else:
            want = (w[i].astype(np.float64) @ basis.astype(np.float64))
        if extra:
            want = want + images[i]
        got = composite(parts, i)
        assert got.dtype == np.float32 and got.shape == (p,)
        np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-2)
        if k == 0:  # no weighted image: the frame is its per-frame images exactly
            np.testing.assert_array_equal(got, images[i] if extra else np.zeros(p))


@pytest.fixture(scope="module")
def bakes(tmp_path_factory):
    root = tmp_path_factory.mktemp("frame_model")
    for basis in ("steerable", "keytimes"):
        api.bake(SCENE, step=120, basis=basis, date=DATE, out=str(root / basis), **PLACE,
                 **TINY)
    full = build_timeline(DATE, **PLACE, step_minutes=120)
    t = full.times
    day = build_timeline(DATE, **PLACE, start=t[2].time(), end=t[4].time(), step_minutes=120)
    return root, day


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_key_time_day_is_a_frame_source_with_no_weighted_image(bakes, tmp_path):
    root, day = bakes
    bake = load_keytime_bake(root / "keytimes", day.suns)
    assert isinstance(bake, FrameSource) and frame_source(bake) is bake
    assert not hasattr(bake, "load_basis")  # no stand-in basis
    parts = bake.frame_parts(day.suns, day.b, sky_colour=bake.composer.sky_colour)
    assert parts.basis.shape == (0, bake.width * bake.height * 3)
    assert parts.weights.shape == (len(day), 0)
    assert parts.sun and parts.info == {"basis": "keytimes"}
    # the still's EXR is the frame model's composite, and so is the report's frame
    info = outputs.still(bake, day.frame(1), out_path=tmp_path / "k.exr",
                         sky_colour=bake.composer.sky_colour)
    assert info["basis"] == "keytimes" and info["weights"] == []
    got = read_exr(tmp_path / "k.exr").reshape(-1)
    np.testing.assert_array_equal(got, composite(parts, 1))
    np.testing.assert_array_equal(got, bake.composer.frames(
        day.suns[1:2], day.b[1:2], sky_colour=bake.composer.sky_colour).__next__())
    with pytest.raises(ParameterError, match="cannot compose the sky alone"):
        bake.frame_parts(day.suns, day.b, with_sun=False)


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_steerable_bake_frames_and_its_layers_for_the_view(bakes, tmp_path):
    root, day = bakes
    bake = load_bake(root / "steerable")
    source = frame_source(bake)
    assert isinstance(source, SteerableFrames) and source.name == "steerable"
    for colour in ("none", "preetham"):
        parts = source.frame_parts(day.suns, day.b, sky_colour=colour)
        roles = layer_roles(bake)
        assert len(roles) == parts.basis.shape[0] == parts.weights.shape[-1]
        assert sum(r.startswith("sun-total:") for r in roles) == len(bake.sun["indirect"])
        w, image_w = layer_weights(bake, day.suns, day.b, sky_colour=colour)
        np.testing.assert_array_equal(w, parts.weights)
        assert image_w.shape[-1] == len(bake.images)
        off, _ = layer_weights(bake, day.suns, day.b, sky_colour=colour, with_sun=False)
        assert off.shape == w.shape and not off[..., len(bake.images):].any()
        info = outputs.still(bake, day.frame(1), out_path=tmp_path / f"{colour}.exr",
                             sky_colour=colour)
        assert "basis" not in info and info["exact_sky"] == parts.exact_sky
        np.testing.assert_array_equal(read_exr(tmp_path / f"{colour}.exr").reshape(-1),
                                      composite(parts, 1))
    frames = compose_frames_like_animate(bake, day, [0, 2])
    parts = source.frame_parts(day.suns[[0, 2]], day.b[[0, 2]], sky_colour="preetham")
    np.testing.assert_array_equal(frames[1].reshape(-1), composite(parts, 1))
