"""The bundled outdoor scene in colour (tiny): the colour composite against a direct render of
the same coloured sky and sun (``povsky render --with-sun --sky-colour preetham``) at 07:00,
12:00 and 19:30 on 21 June at 40 N, within 0.02 relative RMS; a blue sky, a warm low sun."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from povsky import api
from povsky.bake.bakedir import load_bake
from povsky.images import read_exr
from povsky.resources import bundled_scene

pytestmark = pytest.mark.povray

PLACE = {"date": "2026-06-21", "lat": 40.0, "lon": -75.19, "tz": "America/New_York"}
SIZE = "48x36"


@pytest.fixture(scope="module")
def outdoor(tmp_path_factory):
    root = tmp_path_factory.mktemp("outdoor")
    scene = root / "outdoor.pov"
    shutil.copy(bundled_scene("outdoor.pov"), scene)
    api.bake(scene, size=SIZE, start="07:00", end="19:30", step=30, basis="steerable",
             **PLACE)
    return scene, root / "outdoor.povsky"


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("hhmm", ["07:00", "12:00", "19:30"])
def test_colour_composite_matches_a_direct_coloured_render(outdoor, tmp_path, hhmm):
    scene, bake_dir = outdoor
    info = api.still(bake_dir, time=hhmm, output=tmp_path / "c.exr", **PLACE)
    assert info["sky_colour"] == "preetham"
    sun = f"{info['azimuth']},{info['elevation']}"
    api.render(scene, sun=sun, output=tmp_path / "gt.exr", sky="clear", with_sun=True,
               size=SIZE)
    composite, truth = read_exr(tmp_path / "c.exr"), read_exr(tmp_path / "gt.exr")
    assert _rel(composite, truth) <= 0.02
    # the grey composite is far from the coloured truth: the test sees colour
    api.still(bake_dir, time=hhmm, output=tmp_path / "g.exr", sky_colour="none", **PLACE)
    assert _rel(read_exr(tmp_path / "g.exr"), truth) > 0.03
    # the sky seen in the top rows is blue
    top = truth[:4].reshape(-1, 3).mean(axis=0)
    assert top[2] > 1.2 * top[0]
    # where the camera sees the sky, the composite's exact coloured sky (numpy) is POV-Ray's
    # coloured sky_sphere (SDL): the same model twice, per channel
    _, throughput = load_bake(bake_dir).load_escape()
    sky = (throughput.min(axis=1) > 0.999).reshape(truth.shape[:2])
    assert sky.mean() > 0.2
    for c in range(3):
        assert _rel(composite[sky][:, c], truth[sky][:, c]) < 0.005
    beam = np.asarray(info["beam_colour"])
    if hhmm == "19:30":  # a warm low sun
        assert beam[0] > 1.5 * beam[1] > 1.5 * beam[2]


def test_weights_and_video_in_colour(outdoor, tmp_path):
    _, bake_dir = outdoor
    day = {**PLACE, "start": "07:00", "end": "19:30", "step": 150}
    table = api.weights(bake_dir, **day)
    grey = api.weights(bake_dir, sky_colour="none", **day)
    assert table["sky_colour"] == "preetham" and grey["sky_colour"] == "none"
    assert "weights_rgb" not in grey["frames"][0]
    luma = np.array([0.2126, 0.7152, 0.0722])
    for frame, plain in zip(table["frames"], grey["frames"], strict=True):
        w = np.asarray(frame["weights_rgb"])
        assert w.shape == (3, len(frame["weights"]))
        np.testing.assert_allclose(luma @ w, plain["weights"],
                                   atol=1e-3 * np.abs(plain["weights"]).max())
        assert float(luma @ frame["sun_rgb"]) == pytest.approx(1.0, abs=1e-5)
        assert len(frame["sky_colour_residual"]) == 3
    low, high = table["frames"][-1]["sun_rgb"], table["frames"][2]["sun_rgb"]
    assert low[0] / low[2] > high[0] / high[2]  # the evening sun is the warmer
    video = api.animate(bake_dir, output=tmp_path / "day.mp4", **day)
    assert video["sky_colour"] == "preetham" and video["frames"] == len(table["frames"])
    assert (tmp_path / "day.mp4").stat().st_size > 0
