"""The view's day table for a new date evaluates the exact sky's exposure term at the exposure's
sample pixels only (``povsky view``'s ``/api/day`` at 640x480 was 5-9 s here, 34-42 s on a
loaded server), to the same values as before and as ``povsky still``'s exposure."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import PLACE
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky import api
from povsky.api.jobs import _day_factory
from povsky.bake.bakedir import Bake
from povsky.compose.compositor import sample_pixels
from povsky.compose.exactsky import ExactSkyLayer, decode_escape
from povsky.view.scene import ViewScene, sampled_escape

#: more pixels than the exposure's 16384 samples (so some sky pixels are not sampled)
SIZE = "160x120"


@settings(max_examples=60, deadline=None)
@given(n_pix=st.integers(1, 400), n_samples=st.integers(1, 500), seed=st.integers(0, 2**31 - 1))
def test_the_sampled_escape_decodes_to_the_sampled_sky_pixels_exactly(n_pix, n_samples, seed):
    rng = np.random.default_rng(seed)
    direction = rng.uniform(0, 1, (n_pix, 3)).astype(np.float32)
    throughput = rng.uniform(0, 1, (n_pix, 3)).astype(np.float32)
    throughput[rng.uniform(size=n_pix) < 0.3] = 0.0  # pixels that see no sky
    index, d, t = decode_escape(direction, throughput)
    keep = np.isin(index, sample_pixels(n_pix, n_samples))
    got_index, got_d, got_t = decode_escape(*sampled_escape(direction, throughput, n_samples))
    np.testing.assert_array_equal(got_index, index[keep])
    np.testing.assert_array_equal(got_d, d[keep])
    np.testing.assert_array_equal(got_t, t[keep])


@pytest.fixture(scope="module")
def outdoor_bake(tmp_path_factory) -> Path:
    """The bundled outdoor scene (much of the picture sky), baked for PLACE's day at SIZE."""
    if shutil.which("povray") is None:
        pytest.skip("POV-Ray is not installed (make setup installs it)")
    root = tmp_path_factory.mktemp("daytable")
    scene = root / "outdoor.pov"
    shutil.copy(Path(__file__).resolve().parents[2] / "scenes" / "outdoor.pov", scene)
    job = api.bake(scene, size=SIZE, step=60, cloudiness=0.5, basis="steerable",
                   quality="draft", **PLACE)
    return Path(job.directory)


def _scene(bake: Path, cls=ViewScene) -> ViewScene:
    return cls(bake, _day_factory({**PLACE, "cloudiness": 0.5}))


class _WholeSkyScene(ViewScene):
    """The table as it was computed before: the exact sky's correction over every sky pixel
    (:meth:`ExactSkyLayer.samples` of the layer ``povsky still`` builds), then sampled."""

    def _sky_samples(self, suns, b, exact_sky, colour_weights, skies=None, weights=None):
        layer = ExactSkyLayer.make(self.bake, suns, b, exact_sky, colour_weights, skies,
                                   weights)
        return None if layer is None else layer.samples()


@pytest.mark.povray
@pytest.mark.timeout(300)
@pytest.mark.parametrize(("day", "sky_fix"), [
    ({"date": "2026-03-10", "cloudiness": 0.5}, True),
    ({"date": "2026-12-01", "cloudiness": 0.0}, False),  # overcast: its own image is exact
    ({"date": "2026-09-02", "cloudiness": 1.0, "sky_colour": "none"}, True),
    ({"date": "2026-07-01", "cloudiness": 0.7, "exact_sky": False}, False),
])
def test_the_day_table_is_the_same_as_with_the_whole_sky(outdoor_bake, day, sky_fix):
    new = _scene(outdoor_bake).day(**day)
    old = _scene(outdoor_bake, _WholeSkyScene).day(**day)
    assert new == old  # every value, exposures included, bit for bit
    assert any(f["sky_fix"] for f in new["frames"]) == sky_fix


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_the_exact_sky_is_evaluated_at_the_sampled_pixels_only(outdoor_bake, monkeypatch):
    scene = _scene(outdoor_bake)
    n_pix = scene.bake.width * scene.bake.height
    index, _, _ = decode_escape(*scene.bake.load_escape())
    sampled = int(np.isin(index, sample_pixels(n_pix)).sum())
    assert 0 < sampled < index.size  # the bake has sky pixels off the samples
    seen: list[int] = []
    original = ExactSkyLayer.samples

    def counting(layer, *args, **kwargs):
        seen.append(layer.index.size)
        return original(layer, *args, **kwargs)

    monkeypatch.setattr(ExactSkyLayer, "samples", counting)
    table = scene.day(date="2026-03-10", cloudiness=0.5)
    assert seen == [sampled]  # before: every sky pixel of the picture, once per frame
    assert any(f["sky_fix"] for f in table["frames"])


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_reload_does_not_read_the_direct_sun_images_again(outdoor_bake, monkeypatch):
    scene = _scene(outdoor_bake)
    scene.day(date="2026-03-10", cloudiness=0.5)
    reads: list[Path] = []
    original = Bake.load_direct_sun

    def counting(bake, path):
        reads.append(path)
        return original(bake, path)

    monkeypatch.setattr(Bake, "load_direct_sun", counting)
    scene.reload()  # what a finished render does
    table = scene.day(date="2026-03-11", cloudiness=0.5)
    assert any(f["direct"] for f in table["frames"])
    assert reads == []  # before: every direct-sun image the table uses, again
