"""--scene-sun replace|keep|drop in a bake: real POV-Ray renders at tiny sizes.

The scenes (tests/scenes/sun_*/) light a white plane and a black box (only its shadow shows)
with their own sun.  ``replace`` takes the scene's sun out of the lamps layer and gives
povsky's sun its tint (colour ratios of the plane) and its softness (a penumbra); ``keep``
leaves it in the lamps layer; ``drop`` removes it and uses the plain sun.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from povsky.bake.baker import ensure_images
from povsky.bake.context import BakeOptions, basis_lights, prepare
from povsky.bake.direct import direct_sky_light
from povsky.bake.sun import bake_sun, plan_sun
from povsky.daylight.frames import compass_to_math
from povsky.images import read_exr
from povsky.pov.lights import lamps_light, sun_light
from povsky.pov.quality import get_quality

pytestmark = pytest.mark.povray
SCENES = Path(__file__).resolve().parents[1] / "scenes"
LUMA = np.array([0.2126, 0.7152, 0.0722])
SUN = compass_to_math(200.0, 40.0)


def _ctx(tmp: Path, scene: str, mode: str, size=(48, 36), name: str | None = None):
    options = BakeOptions(size=size, quality=get_quality("draft", None, 1), jobs=2, quiet=True,
                          out=tmp / (name or mode), scene_sun=mode)
    return prepare(SCENES / scene, options)


def _render(ctx, light) -> np.ndarray:
    (record,), _ = ensure_images(ctx, [light])
    return read_exr(ctx.directory / record["file"])


def test_lamps_layer_replace_keep_drop(tmp_path):
    """A scene lit only by its own far sun: no lamps layer in replace and drop (and its lamps
    render is black), the lit lamps layer in keep."""
    lamps = {}
    for mode in ("replace", "keep", "drop"):
        ctx = _ctx(tmp_path, "sun_far/far.pov", mode)
        kinds = [light.kind for light in basis_lights(ctx)]
        assert ("lamps" in kinds) is (mode == "keep")
        assert ctx.analysis.has_lamps is (mode == "keep")
        lamps[mode] = _render(ctx, lamps_light())
        assert (ctx.sun_style is not None) is (mode == "replace")  # a tinted sun
    assert lamps["replace"].max() == 0 and lamps["drop"].max() == 0
    assert lamps["keep"].mean() > 0.1  # the scene's own sun lights the plane


def test_replace_gives_povskys_sun_the_tint(tmp_path):
    """The bake's sun pass (bake_sun) renders povsky's sun in the scene sun's tint: the white
    plane's colour ratios are the tint's, its luminance that of the plain sun."""
    images = {}
    for mode in ("replace", "drop", "keep"):
        ctx = _ctx(tmp_path, "sun_parallel/parallel.pov", mode)
        section, _ = bake_sun(ctx, plan_sun([SUN], 1.0))
        images[mode] = read_exr(ctx.directory / section["direct"][0]["file"])
        if mode == "replace":
            tint = np.asarray(ctx.sun_style.tint)
    plain, tinted = images["drop"], images["replace"]
    assert np.array_equal(images["keep"], plain)  # keep: povsky's plain sun is added too
    lit = plain[..., 1] > 0.5 * plain[..., 1].max()
    assert lit.sum() > 500 and (~lit).sum() > 20  # the plane, and the box's shadow
    assert np.allclose(plain[lit][:, 0], plain[lit][:, 1], rtol=1e-3)  # white
    ratios = tinted[lit] / tinted[lit][:, 1:2]
    assert np.allclose(ratios, tint / tint[1], rtol=2e-3)
    assert np.allclose(tinted[lit] @ LUMA, plain[lit] @ LUMA, rtol=2e-3)
    assert np.array_equal(tinted[~lit] == 0, plain[~lit] == 0)  # the same shadow


def _penumbra(image: np.ndarray) -> int:
    g = image[..., 1]
    level = np.percentile(g, 90)
    return int(np.count_nonzero((g > 0.05 * level) & (g < 0.95 * level)))


def test_replace_keeps_an_area_sun_soft(tmp_path):
    soft = _ctx(tmp_path, "sun_area/area.pov", "replace", size=(64, 48))
    sharp = _ctx(tmp_path, "sun_area/area.pov", "drop", size=(64, 48))
    assert soft.sun_style.area.size_deg == pytest.approx((10.0, 10.0))
    a = _render(soft, sun_light(SUN, kind="sun-bare"))
    b = _render(sharp, sun_light(SUN, kind="sun-bare"))
    assert _penumbra(b) == 0  # a parallel light, one ray per pixel: lit or not
    assert _penumbra(a) >= 20
    assert a.mean() == pytest.approx(b.mean(), rel=0.03)  # softer, not brighter


def test_tinted_disc_and_direct_render_with_the_sun(tmp_path):
    """The disc the camera sees carries the tint too, also in a direct render of sky + sun
    (povsky render --with-sun), where the sky itself stays grey."""
    scene = tmp_path / "look.pov"
    d = SUN
    look = (float(d[0]), float(d[2]), float(d[1]))  # scene axes: x east, y up, z north
    scene.write_text(
        "#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
        f"camera {{ location 0 look_at <{look[0]!r}, {look[1]!r}, {look[2]!r}> angle 2 }}\n"
        "light_source { <1, 2, 3> color rgb <1, 0.7, 0.4> parallel point_at 0 }\n")
    options = BakeOptions(size=(16, 12), quality=get_quality("draft", None, 1), jobs=2,
                          quiet=True, out=tmp_path / "bake")
    ctx = prepare(scene, options)
    tint = np.asarray(ctx.sun_style.tint)
    disc = _render(ctx, sun_light(d, kind="sun"))
    centre = disc[5:7, 7:9].reshape(-1, 3)
    assert centre.min() > 0 and np.allclose(centre / centre[:, 1:2], tint / tint[1], rtol=2e-3)
    assert disc[0, 0].max() == 0  # outside the disc: black
    both = _render(ctx, direct_sky_light(options, "clear", (200.0, 40.0), 1.0, with_sun=True))
    sky = both[0, 0]
    assert sky.min() > 0 and np.allclose(sky, sky[1], rtol=2e-3)  # the grey sky
    c = both[5:7, 7:9].reshape(-1, 3)
    assert np.allclose(c / c[:, 1:2], tint / tint[1], rtol=5e-3)  # the disc dominates


def test_the_mode_is_recorded_and_old_bakes_read_as_keep(tmp_path):
    from povsky.bake.context import options_from_record, options_record

    ctx = _ctx(tmp_path, "sun_far/far.pov", "drop")
    record = options_record(ctx)
    assert record["scene_sun"] == "drop"
    assert options_from_record(record, tmp_path).scene_sun == "drop"
    del record["scene_sun"]  # a bake from before --scene-sun: its sun stayed a lamp
    assert options_from_record(record, tmp_path).scene_sun == "keep"
    light = sun_light(SUN, kind="sun")
    keys = {mode: _ctx(tmp_path, "sun_far/far.pov", mode).key(light)
            for mode in ("replace", "keep", "drop")}
    assert len(set(keys.values())) == 3
    # a scene without a sun keeps the keys it always had, whatever the mode
    plain = {mode: _ctx(tmp_path, "basic/room.pov", mode, name=f"room-{mode}").key(light)
             for mode in ("replace", "drop")}
    assert plain["replace"] == plain["drop"]


def test_cli_scene_sun_option(tmp_path):
    import json

    from click.testing import CliRunner

    from povsky.cli import main

    runner = CliRunner()
    result = runner.invoke(main, ["inspect", str(SCENES / "sun_parallel/parallel.pov"),
                                  "--scene-sun", "keep", "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["scene_sun"]["mode"] == "keep"
    bad = runner.invoke(main, ["inspect", str(SCENES / "sun_parallel/parallel.pov"),
                               "--scene-sun", "swap"])
    assert bad.exit_code != 0
    out = tmp_path / "direct.exr"
    result = runner.invoke(main, ["render", str(SCENES / "sun_parallel/parallel.pov"),
                                  "--sun", "200,40", "--with-sun", "--scene-sun", "drop",
                                  "--size", "16x12", "--out", str(tmp_path / "bake"),
                                  "--quiet", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert read_exr(out).shape == (12, 16, 3)
