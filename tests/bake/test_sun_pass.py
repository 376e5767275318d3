"""The sun pass (povsky.bake.sun): real POV-Ray renders at tiny sizes."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from povsky.bake.bakedir import load_bake
from povsky.bake.context import BakeOptions
from povsky.bake.execute import execute_plan
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.bake.sun import plan_sun
from povsky.compose.outputs import SunLayer
from povsky.daylight.frames import compass_to_math, math_to_compass
from povsky.daylight.photometry import disc_radiance_per_colour
from povsky.daylight.timeline import build_timeline
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.pov.runner import povray_binary

pytestmark = pytest.mark.povray
REPO = Path(__file__).resolve().parents[2]

#: A courtyard: floor, a south wall with a window, a pillar; y up, north +z, east +x.
COURT = """#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { location <0, 2.2, -1.5> look_at <0, 0, 2> angle 80 }
plane { y, 0 pigment { rgb 0.8 } finish { diffuse 1 } }
difference {
  box { <-3, 0, -0.1>, <3, 2.5, 0.1> }
  box { <-1, 0.6, -0.2>, <1, 2.0, 0.2> }
  pigment { rgb <0.9, 0.6, 0.4> } finish { diffuse 0.9 }
}
box { <0.8, 0, 2>, <1.2, 1.6, 2.4> pigment { rgb <0.3, 0.5, 0.9> } }
"""


def _options(tmp: Path, size=(48, 36), **kw) -> BakeOptions:
    return BakeOptions(size=size, quality=get_quality("draft"), out=tmp / "bake", quiet=True,
                       jobs=2, **kw)


def _povray_direct(tmp: Path, scene_text: str, sun_math: np.ndarray, size) -> np.ndarray:
    """POV-Ray's own direct-only render of a unit parallel sun, written here by hand."""
    east, up, north = sun_math[0], sun_math[2], sun_math[1]
    d = [float(v) * 1e6 for v in (east, up, north)]  # scene axes: x east, y up, z north
    src = tmp / "own.pov"
    src.write_text(scene_text + "global_settings { ambient_light 0 }\nbackground { rgb 0 }\n"
                   f"light_source {{ <{d[0]!r}, {d[1]!r}, {d[2]!r}> color rgb 1 parallel "
                   "point_at <0, 0, 0> }\n")
    out = tmp / "own.exr"
    subprocess.run([povray_binary(), f"+I{src.name}", f"+O{out.name}", "+FE", f"+W{size[0]}",
                    f"+H{size[1]}", "-D", "-A", "Work_Threads=1", "-GA"], cwd=tmp, check=True,
                   capture_output=True)
    return read_exr(out)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_direct_sun_equals_povrays_own_render_and_shadows_move(tmp_path):
    scene = tmp_path / "court.pov"
    scene.write_text(COURT)
    suns = np.stack([compass_to_math(160.0, 40.0), compass_to_math(200.0, 30.0),
                     compass_to_math(150.0, 55.0)])
    request = Request(suns, 1.0)
    plan = make_plan(scene, _options(tmp_path), request, sun=True, probe=False)
    assert plan.sun is not None and plan.sun.n_direct == 3
    execute_plan(plan)
    bake = load_bake(tmp_path / "bake")
    files = bake.direct_sun_files(suns, 1.0)
    lit = []
    for s, f in zip(suns, files, strict=True):
        mine = read_exr(f)
        own = _povray_direct(tmp_path, COURT, s, (48, 36))
        assert _rel(mine, own) <= 1e-4
        lit.append(own.mean(axis=2) > 0.05)
    # the sunlit pixel sets differ from sun to sun: the window's patch and the shadows move
    assert np.count_nonzero(lit[0] ^ lit[1]) > 20
    assert np.count_nonzero(lit[0] ^ lit[2]) > 20


def test_sun_disc_carries_the_beams_irradiance(tmp_path):
    """A camera looking at the sun sees its disc; radiance x solid angle sums to pi (the
    irradiance of a unit-colour light)."""
    sun = compass_to_math(180.0, 30.0)
    d = [float(sun[0]), float(sun[2]), float(sun[1])]
    scene = tmp_path / "look.pov"
    scene.write_text(f"""#version 3.7;
global_settings {{ assumed_gamma 1.0 }}
camera {{ location <0, 0, 0> right x up y look_at <{d[0]!r}, {d[1]!r}, {d[2]!r}> angle 3 }}
plane {{ y, -100 pigment {{ rgb 0.5 }} }}
""")
    plan = make_plan(scene, _options(tmp_path, size=(64, 64)), Request(sun[None], 1.0),
                     sun=True, probe=False)
    execute_plan(plan)
    bake = load_bake(tmp_path / "bake")
    img = read_exr(bake.direct_sun_files(sun[None], 1.0)[0]).mean(axis=2)
    pixel = np.radians(3.0) / 64  # small-angle pixel size
    assert img.max() == pytest.approx(disc_radiance_per_colour(), rel=1e-3)
    assert float(img.sum()) * pixel**2 == pytest.approx(np.pi, rel=0.05)


@pytest.fixture(scope="module")
def interior_day(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sunday")
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", step_minutes=30)
    options = _options(tmp)
    plan = make_plan(REPO / "scenes" / "interior.pov", options, Request.from_timeline(tl),
                     sun=True, sun_key_spacing=15.0)
    result = execute_plan(plan)
    return tmp, tl, options, plan, result


def test_composite_with_sun_equals_direct_render_between_keys(interior_day):
    from povsky.bake.baker import render_light
    from povsky.bake.direct import direct_sky_light

    tmp, tl, options, plan, _ = interior_day
    bake = load_bake(tmp / "bake")
    keys = bake.sun_keys
    checked = 0
    for i in range(0, len(tl), 5):
        f = tl.frame(i)
        if f.sun[2] <= 0.05:
            continue
        az, el = math_to_compass(f.sun)
        light = direct_sky_light(options, "poly", (float(az), float(el)), 1.0, with_sun=True)
        path, _ = render_light(REPO / "scenes" / "interior.pov", options, light)
        truth = read_exr(path).reshape(-1)
        layer = SunLayer(bake, f.sun[None], np.array([1.0]))
        basis, w = layer.join(bake.load_basis(), bake.weights(f.sun[None], 1.0))
        composite = (w.astype(np.float32) @ basis)[0] + layer.direct(0)
        assert _rel(composite, truth) <= 0.02, (i, f.time)
        checked += int(np.min(np.degrees(np.arccos(np.clip(keys @ f.sun, -1, 1)))) > 1.0)
    assert checked >= 2  # at least two of the frames lie between keys


def test_rerun_renders_nothing_and_night_frames_get_no_sun(interior_day):
    tmp, tl, options, plan, result = interior_day
    assert result.timings["sun"]["rendered"] > 0
    again = execute_plan(make_plan(REPO / "scenes" / "interior.pov", options,
                                   Request.from_timeline(tl), sun=True, sun_key_spacing=15.0))
    assert again.timings["rendered"] == 0
    bake = load_bake(tmp / "bake")
    night = compass_to_math(0.0, -10.0)
    assert bake.direct_sun_files(night[None], 1.0) == [None]
    assert np.all(bake.sun_weights(night[None], 1.0) == 0)


def test_plan_leaves_out_night_and_overcast_frames():
    suns = np.stack([compass_to_math(90.0, -5.0), compass_to_math(120.0, 20.0),
                     compass_to_math(180.0, 50.0)])
    sp = plan_sun(suns, [1.0, 0.0, 1.0])
    assert sp.lit.tolist() == [False, False, True]
    assert sp.n_direct == 1 and len(sp.key_suns) == 1
    reasons = " ".join(item["reason"] for item in sp.left_out)
    assert "below the horizon" in reasons and "overcast" in reasons
    none = plan_sun(suns, 0.0)
    direct, total, bare = none.lights()
    assert direct == [] and total == [] and bare == []


def test_cli_still_renders_its_sun_once_and_no_sun_composes_the_sky(tmp_path):
    from click.testing import CliRunner

    from povsky.cli import main

    scene = tmp_path / "court.pov"
    scene.write_text(COURT)
    runner = CliRunner()
    base = ["--size", "32x24", "--quality", "draft", "--out", str(tmp_path / "b"), "--quiet"]
    assert runner.invoke(main, ["bake", str(scene), *base]).exit_code == 0
    where = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz",
             "America/New_York", "--time", "15:10"]
    first = runner.invoke(main, ["still", str(tmp_path / "b"), *where, "-o",
                                 str(tmp_path / "a.exr")])
    assert first.exit_code == 0, first.output
    assert "rendered the sun for this still" in first.output
    again = runner.invoke(main, ["still", str(tmp_path / "b"), *where, "-o",
                                 str(tmp_path / "b.exr")])
    assert again.exit_code == 0 and "rendered the sun" not in again.output
    sky = runner.invoke(main, ["still", str(tmp_path / "b"), *where, "--no-sun", "-o",
                               str(tmp_path / "c.exr")])
    assert sky.exit_code == 0, sky.output
    with_sun, without = read_exr(tmp_path / "b.exr"), read_exr(tmp_path / "c.exr")
    assert np.array_equal(read_exr(tmp_path / "a.exr"), with_sun)
    assert with_sun.mean() > 1.5 * without.mean()  # the beam outshines the sky's light
    table = runner.invoke(main, ["weights", str(tmp_path / "b"), *where[:-2], "--start",
                                 "15:10", "--end", "15:10", "--json"])
    frame = __import__("json").loads(table.output)["frames"][0]
    assert frame["sun_normal_klux"] > 50 and 0 < frame["sky_horizontal_klux"] < 50
