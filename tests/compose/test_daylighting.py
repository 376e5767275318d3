"""Daylighting outputs on one tiny real bake of the outdoor scene (48x36, sky only, shared by
the module): the absolute EXR's units read back from its header and its sky pixels carrying
the model sky's luminance in cd/m^2; a falsecolour still whose pixels have the legend's
colour at their luminance; a two-day falsecolour video with absolute EXR frames, dated labels
and the illuminance plot beside it."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from povsky import api
from povsky.bake.bakedir import load_bake
from povsky.compose.exactsky import decode_escape
from povsky.compose.falsecolor import Legend
from povsky.compose.units import LUMINANCE_SCALE
from povsky.daylight.frames import compass_to_math
from povsky.images import read_exr, read_exr_header
from povsky.resources import bundled_scene
from povsky.sky.models import gradation, indicatrix
from povsky.sky.scales import sky_scales

pytestmark = pytest.mark.povray

PLACE = {"lat": 40.0, "lon": -75.19, "tz": "America/New_York"}
DATES = "2026-06-21,2026-12-21"


@pytest.fixture(scope="module")
def outdoor(tmp_path_factory):
    root = tmp_path_factory.mktemp("daylighting")
    scene = root / "outdoor.pov"
    shutil.copy(bundled_scene("outdoor.pov"), scene)
    # partly cloudy, so the bake has the overcast image the b = 0.4 case mixes in
    api.bake(scene, size="48x36", dates=DATES, start="10:00", end="14:00", step=120,
             sun=False, cloudiness=0.5, **PLACE)
    return root / "outdoor.povsky"


def _sky_check(bake_dir, exr, az, el, b):
    """(luminance of the EXR's directly seen sky pixels, the model's there), cd/m^2."""
    bake = load_bake(bake_dir)
    index, d, t = decode_escape(*bake.load_escape())
    seen = np.all(t > 0.999, axis=1)
    s = compass_to_math(az, el)
    away = d @ s < np.cos(np.radians(10.0))
    index, d = index[seen & away], d[seen & away]
    assert index.size > 50  # the outdoor camera sees plenty of sky
    clear, overcast = sky_scales(bake.spec.sky, s[None, :], b)
    model = (clear[0] * gradation(bake.spec.sky, d[:, 2]) * indicatrix(bake.spec.sky, d @ s)
             + overcast[0] * (1.0 + 2.0 * d[:, 2]) / 3.0) * LUMINANCE_SCALE
    img = read_exr(exr).reshape(-1, 3)[index]
    return img @ np.array([0.2126, 0.7152, 0.0722]), model


@pytest.mark.parametrize("colour, b, rtol", [("none", 1.0, 2e-3), ("none", 0.4, 2e-3),
                                             ("preetham", 1.0, 2e-2)])
def test_absolute_exr_units_and_sky_luminance(outdoor, tmp_path, colour, b, rtol):
    exr = tmp_path / "abs.exr"
    info = api.still(outdoor, time="12:00", date="2026-06-21", cloudiness=b,
                     output=tmp_path / "s.png", exr=exr, sky_colour=colour, with_sun=False,
                     **PLACE)
    meta = read_exr_header(exr).metadata
    assert meta["povsky:units"] == "cd/m^2"
    assert float(meta["povsky:luminance_scale"]) == 1.0
    assert "0.2126" in meta["povsky:luminance"]
    got, model = _sky_check(outdoor, exr, info["azimuth"], info["elevation"], b)
    np.testing.assert_allclose(got, model, rtol=rtol)
    assert 2000 < np.median(model) < 20000  # a daylit sky is thousands of cd/m^2
    # the composite's own EXR: the renders' units, kcd/m^2, said in its header
    api.still(outdoor, time="12:00", date="2026-06-21", cloudiness=b,
              output=tmp_path / "rel.exr", sky_colour=colour, with_sun=False, **PLACE)
    rel = read_exr_header(tmp_path / "rel.exr").metadata
    assert rel["povsky:units"] == "kcd/m^2" and float(rel["povsky:luminance_scale"]) == 1000
    np.testing.assert_allclose(read_exr(tmp_path / "rel.exr") * 1000, read_exr(exr),
                               rtol=1e-6, atol=1e-6)


def test_falsecolor_still_pixels_match_the_legend(outdoor, tmp_path):
    from PIL import Image

    png, exr = tmp_path / "fc.png", tmp_path / "fc.exr"
    info = api.still(outdoor, time="12:00", date="2026-06-21", output=png, exr=exr,
                     falsecolor=True, falsecolor_range="100,100000", with_sun=False, **PLACE)
    assert info["falsecolor"] == [100.0, 100000.0]
    rgb = np.asarray(Image.open(png).convert("RGB"))
    lum = read_exr(exr) @ np.array([0.2126, 0.7152, 0.0722])
    legend = Legend(36, 100.0, 100000.0)
    assert rgb.shape == (36, legend.width + 48, 3)
    np.testing.assert_array_equal(rgb[:, :legend.width], legend.strip)
    image = rgb[:, legend.width:]
    for y, x in [(2, 5), (10, 20), (30, 40), (20, 10)]:
        value = float(np.clip(lum[y, x], 100.0, 100000.0 * 0.999))
        np.testing.assert_array_equal(image[y, x], legend.strip[legend.row_of(value),
                                                                 legend.bar_x0])


@pytest.mark.timeout(400)
def test_two_day_falsecolor_video_exr_frames_and_plot(outdoor, tmp_path):
    video = tmp_path / "days.mp4"
    summary = api.animate(outdoor, output=video, dates=DATES, start="10:00", end="14:00",
                          step=120, sun=False, falsecolor=True, frames_dir=tmp_path / "f",
                          frames_format="exr", **PLACE)
    assert summary["frames"] == 6 and summary["days"] == 2
    assert "2026-06-21 10:00 to 2026-12-21 14:00" in summary["line"]
    # the clock label of a multi-day video shows the date and the time
    assert summary["labels"][0].startswith("10:00 EDT   2026-06-21")
    assert summary["labels"][1].startswith("14:00 EST   2026-12-21")
    frames = sorted((tmp_path / "f").glob("frame_*.exr"))
    assert len(frames) == 6
    assert read_exr_header(frames[0]).metadata["povsky:units"] == "cd/m^2"
    lo, hi = summary["falsecolor"]
    assert hi / lo == pytest.approx(1000.0)
    # the streamed frame is the still of the same moment (12:00 on the second day)
    api.still(outdoor, time="12:00", date="2026-12-21", output=tmp_path / "s.png",
              exr=tmp_path / "s.exr", with_sun=False, **PLACE)
    np.testing.assert_allclose(read_exr(frames[4]), read_exr(tmp_path / "s.exr"), rtol=1e-5,
                               atol=1e-3)
    plot = tmp_path / "days-illuminance.png"
    assert summary["plot"] == str(plot) and plot.stat().st_size > 5000
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    legend = Legend(36, lo, hi)
    assert tuple(meta["size"]) == (48 + legend.width, 36)
    reader.close()
