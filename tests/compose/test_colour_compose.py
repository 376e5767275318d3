"""Composing in colour (per-channel weights) with no extra renders, and ``sky_colour="none"``
bit-identical to the grey composite povsky wrote before colour existed."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from PIL import Image

from povsky.bake.bakedir import load_bake
from povsky.compose.compositor import (
    channel_matmul,
    channel_samples,
    compose_frames,
    frame_statistic,
    luminance_samples,
    render_uint8,
)
from povsky.compose.outputs import still
from povsky.daylight.frames import compass_to_math
from povsky.images import read_exr
from tests.synthetic import make_bake

#: sha256 of the float32 EXR pixels and of the PNG's bytes that povsky wrote for these stills
#: of the synthetic bake before colour existed (the commit before h/colour, f38c98f).
GOLDEN = {
    "a": ((135.0, 20.0, 1.0), "d0eba76e787ebb268bd2018f2a9fc810d08a83a1e7a0b3a95e918fab1c2863c0",
          "c256ce197d5f82598f3c1fc17e78d7e771d2931d4b5c0e0bda4addd0aa0ec30b"),
    "b": ((250.0, 50.0, 0.4), "db6c360d0c82fb141fd262576dc961334b592a4c322702add3eccc8c92e57f6e",
          "98d4fcaa178e2872f4b4239e3f950ee5cc698d7c0187749a635b90d6c8452270"),
}


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


@pytest.fixture(scope="module")
def bake(tmp_path_factory):
    bdir, _ = make_bake(tmp_path_factory.mktemp("colour"))
    return load_bake(bdir)


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_sky_colour_none_is_todays_grey_composite_bit_for_bit(bake, tmp_path, name):
    (az, el, b), exr_sha, png_sha = GOLDEN[name]
    s = compass_to_math(az, el)
    for kwargs in ({}, {"sky_colour": "none"}):
        still(bake, s, b, out_path=tmp_path / "s.exr", **kwargs)
        still(bake, s, b, out_path=tmp_path / "s.png", **kwargs)
        assert _sha(read_exr(tmp_path / "s.exr").astype(np.float32)) == exr_sha
        assert _sha(np.asarray(Image.open(tmp_path / "s.png"))) == png_sha
    info = still(bake, s, b, out_path=tmp_path / "c.exr", sky_colour="preetham")
    colour = read_exr(tmp_path / "c.exr")
    assert _sha(colour.astype(np.float32)) != exr_sha
    assert np.asarray(info["weights"]).shape == (3, bake.n_images)
    assert len(info["sky_colour_residual"]) == 3


def test_per_channel_weights_compose_each_channel_from_its_own_weights():
    rng = np.random.default_rng(3)
    basis = rng.uniform(0, 1, size=(5, 4 * 6 * 3)).astype(np.float32)
    w = rng.normal(size=(7, 3, 5)).astype(np.float32)
    out = np.empty((7, basis.shape[1]), np.float32)
    channel_matmul(w, basis, out)
    b3 = basis.reshape(5, -1, 3)
    for c in range(3):
        np.testing.assert_allclose(out.reshape(7, -1, 3)[:, :, c], w[:, c] @ b3[:, :, c],
                                   rtol=1e-5, atol=1e-5)
    # the same weights in every channel are the grey composite
    grey = rng.normal(size=(7, 5)).astype(np.float32)
    frames = list(compose_frames(basis, np.repeat(grey[:, None], 3, axis=1), 4, 6))
    np.testing.assert_allclose(np.stack(frames).reshape(7, -1), grey @ basis, rtol=1e-5,
                               atol=1e-5)
    # exposure statistics from the channel samples
    lum = frame_statistic(np.repeat(grey[:, None], 3, axis=1), channel_samples(basis),
                          "mean")
    np.testing.assert_allclose(lum, frame_statistic(grey, luminance_samples(basis), "mean"),
                               rtol=1e-5)
    # the video path: per-channel weights tile whole pixels
    got = [f.copy() for f, _ in render_uint8(basis, w, 4, 6, 1.0, tile=10)]
    ref = [f.copy() for f, _ in render_uint8(basis, w, 4, 6, 1.0, tile=72)]
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_array_equal(a, b)


def test_overcast_stays_neutral(bake, tmp_path):
    s = compass_to_math(180.0, 40.0)
    info = still(bake, s, 0.0, out_path=tmp_path / "o.exr", sky_colour="preetham")
    grey = still(bake, s, 0.0, out_path=tmp_path / "g.exr")
    w = np.asarray(info["weights"])
    np.testing.assert_array_equal(w[0], w[2])
    np.testing.assert_allclose(w[1], grey["weights"], rtol=1e-12)
    np.testing.assert_allclose(read_exr(tmp_path / "o.exr"), read_exr(tmp_path / "g.exr"),
                               rtol=1e-6)


def test_an_unknown_colour_model_is_refused_naming_the_option(bake, tmp_path):
    from click.testing import CliRunner

    from povsky import api
    from povsky.cli import main
    from povsky.errors import ParameterError

    with pytest.raises(ParameterError, match="sky_colour"):
        api.still(bake.path, sun="180,30", output=tmp_path / "o.png", sky_colour="rainbow")
    result = CliRunner().invoke(main, ["still", str(bake.path), "--sun", "180,30",
                                       "--sky-colour", "rainbow", "-o", str(tmp_path / "o.png")])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("povsky: error:") and "--sky-colour" in lines[0]
    assert not (tmp_path / "o.png").exists()
