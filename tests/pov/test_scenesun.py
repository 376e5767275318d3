"""The scene's own sun (povsky.pov.scenesun): found in its forms, evaluated by the real POV-Ray.

Detection runs the parse-only probe (real povray) whenever a light or camera is not a plain
literal; nothing here is mocked.  The renders that show the sun's design reaching povsky's
sun (tint, softness) and the lamps layer without it are in tests/bake/test_scene_sun_bake.py.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from povsky.daylight.frames import SceneFrame, compass_to_math, math_to_compass
from povsky.pov.inspect_report import format_inspection, inspection_json
from povsky.pov.lightbody import expression_end, light_body
from povsky.pov.lights import AreaSun, SunStyle, sun_light
from povsky.pov.rewrite import plan, rewrite
from povsky.pov.scene import analyze
from povsky.pov.scenesun import FAR_FACTOR, SunSearch, find_scene_suns
from povsky.pov.tokenizer import match_braces, tokenize

SCENES = Path(__file__).resolve().parents[1] / "scenes"
_no_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")


def needs_povray(test):
    """The test runs POV-Ray (the scene-sun probe): marked ``povray``."""
    return pytest.mark.povray(_no_povray(test))


LUMA = np.array([0.2126, 0.7152, 0.0722])
#: y up, north +z, east +x: the default frame of these scenes
FRAME = SceneFrame.make((0.0, 1.0, 0.0))

HEAD = """#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 6, -6> look_at <0, 0, 0> angle 60 }
plane { y, 0 pigment { rgb 1 } }
"""


def search(path: Path, **kw) -> SunSearch:
    return find_scene_suns(analyze(path), **kw)


def scene(tmp_path: Path, body: str, name: str = "s.pov") -> Path:
    path = tmp_path / name
    path.write_text(HEAD + body)
    return path


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def compass(direction) -> tuple[float, float]:
    az, el = math_to_compass(FRAME.to_math(np.asarray(direction)))
    return float(az), float(el)


def test_parallel_sun_with_tint_and_a_near_lamp():
    s = search(SCENES / "sun_parallel/parallel.pov")
    assert s.probe is None  # every light and the camera are literals: no POV-Ray run
    sun = s.sun
    assert sun is not None and sun.where == "parallel.pov:5" and sun.form == "parallel"
    assert sun.evaluated == "literal"
    assert np.allclose(sun.direction, unit([-4, 10, -6]))
    colour = np.array([1, 0.8, 0.6])
    assert np.allclose(sun.tint, colour / (LUMA @ colour))
    assert LUMA @ np.asarray(sun.tint) == pytest.approx(1.0)
    lamp = [f for f in s.lights if f.where == "parallel.pov:6"]
    assert lamp and lamp[0].status == "lamp" and "3.606" in lamp[0].reason
    style = s.style("replace")
    assert style.tint == sun.tint and style.area is None and style.source == "parallel.pov:5"
    assert s.style("keep") is None and s.style("drop") is None


def test_far_point_sun_literal():
    s = search(SCENES / "sun_far/far.pov")
    sun = s.sun
    assert sun is not None and sun.form == "far point" and sun.evaluated == "literal"
    assert s.scale == pytest.approx(math.sqrt(72))  # the camera's location, 8.49 from the origin
    assert sun.distance == pytest.approx(math.sqrt(2000**2 + 5000**2 + 3000**2))
    assert np.allclose(sun.direction, unit([-2000, 5000, -3000]))


@needs_povray
def test_far_point_sun_computed_by_sunpos_and_a_transform():
    """sunpos.inc's SunPos macro, a colour from colors.inc times a #declare'd vector and a
    rotate after the location: POV-Ray evaluates them; the direction matches pvlib's sun
    position for that time and place, turned by the scene's ``rotate 10*y``."""
    pvlib = pytest.importorskip("pvlib")
    pd = pytest.importorskip("pandas")
    s = search(SCENES / "sun_computed/computed.pov")
    assert s.probe is not None and s.probe["error"] is None
    sun = s.sun
    assert sun is not None and sun.form == "far point" and sun.evaluated == "povray"
    assert sun.distance == pytest.approx(1e9, rel=1e-9)
    assert s.scale == pytest.approx(math.sqrt(72))  # camera location from a #declare'd vector
    assert np.allclose(sun.colour, [1, 0.9, 0.7], atol=1e-6)
    when = pd.DatetimeIndex(["2026-06-21 15:00"], tz="Etc/GMT+5")
    pos = pvlib.solarposition.get_solarposition(when, 39.95, -75.17)
    az, el = compass(sun.direction)
    assert az == pytest.approx(float(pos["azimuth"].iloc[0]) + 10.0, abs=0.05)
    assert el == pytest.approx(float(pos["elevation"].iloc[0]), abs=0.05)


@needs_povray
def test_area_sun_softness_and_jitter_note():
    s = search(SCENES / "sun_area/area.pov")
    sun = s.sun
    assert sun is not None and sun.form == "far point" and sun.area is not None
    a = sun.area
    assert a.samples == (5, 5) and a.adaptive == 1 and a.circular and a.orient and a.jitter
    assert a.size_deg == pytest.approx((10.0, 10.0), abs=1e-9)
    # <0, 0, -10000> rotate <50, 30, 0>: elevation 50, azimuth 180 + 30
    assert compass(sun.direction) == pytest.approx((210.0, 50.0), abs=1e-6)
    assert any("jitter" in n for n in sun.notes)
    style = s.style("replace")
    assert style.tint is None
    assert style.area == AreaSun(size_deg=a.size_deg, samples=(5, 5), adaptive=1,
                                 circular=True, orient=True)
    assert "jitter is dropped" in s.action("replace")


def test_far_factor_rule(tmp_path):
    """A point light farther than 100 R is a sun, one nearer a lamp (R = |camera| here)."""
    r = math.sqrt(72)
    near = scene(tmp_path, f"light_source {{ <0, {0.9 * FAR_FACTOR * r}, 0> color rgb 1 }}\n",
                 "near.pov")
    far = scene(tmp_path, f"light_source {{ <0, {1.1 * FAR_FACTOR * r}, 0> color rgb 1 }}\n",
                "far.pov")
    assert search(near).sun is None and search(near).lights[0].status == "lamp"
    assert search(far).sun is not None
    assert search(far).style("replace") is None  # white and sharp: povsky's plain sun


@pytest.mark.parametrize("body, status", [
    ("light_source { <0, 1e6, 0> color rgb 1 spotlight point_at 0 }", "lamp"),
    ("light_source { <0, 1e6, 0> color rgb 1 shadowless }", "lamp"),
    ("light_group { light_source { <0, 1e6, 0> color rgb 1 } sphere { 0, 1 } }", "lamp"),
    ("#declare Unused = light_source { <0, 1e6, 0> color rgb 1 }", "not in scene"),
    ("light_source { <0, 1e6, 0> #if (1) color rgb 1 #end }", "unread"),
])
def test_lights_that_are_not_suns(tmp_path, body, status):
    s = search(scene(tmp_path, body + "\n"), probe=False)
    assert s.sun is None and s.lights[0].status == status


@needs_povray
def test_transforms_apply_to_what_they_follow(tmp_path):
    """Measured POV-Ray rule: a translate before point_at does not move point_at."""
    before = scene(tmp_path, "light_source { <0, 10, 0> color rgb 1 translate <10, 0, 0> "
                   "parallel point_at <0, 0, 0> }\n", "before.pov")
    after = scene(tmp_path, "light_source { <0, 10, 0> color rgb 1 parallel point_at "
                  "<0, 0, 0> translate <10, 0, 0> }\n", "after.pov")
    default = scene(tmp_path, "light_source { <0, 1, 0> color rgb 1 parallel rotate 90*x }\n",
                    "default.pov")
    assert np.allclose(search(before).sun.direction, unit([1, 1, 0]))
    assert np.allclose(search(after).sun.direction, [0, 1, 0])
    # no point_at: <0, 0, 1>, rotated with the location: <0,1,0> - <0,0,1> -> rotate 90 x
    assert np.allclose(search(default).sun.direction, unit([0, 1, 1]), atol=1e-9)


@needs_povray
def test_declared_macro_and_loop_lights(tmp_path):
    body = """#declare Sun_Dir = vnormalize(<1, 2, -1>);
#declare Sun = light_source { Sun_Dir * 1e5 color rgb <1, 1, 0.8> parallel point_at 0 }
light_source { Sun }
#macro Bulb(P) light_source { P color rgb 0.3 } #end
#for (I, 0, 2) Bulb(<I, 2, 0>) #end
"""
    s = search(scene(tmp_path, body))
    assert s.probe is not None and s.probe["error"] is None
    by_line = {f.block.line: f for f in s.lights}
    assert by_line[6].status == "sun" and by_line[6].form == "parallel"
    assert np.allclose(by_line[6].direction, unit([1, 2, -1]))
    assert by_line[7].status == "instance"
    assert by_line[8].status == "lamp" and by_line[8].runs == 3
    # the instance goes with the declared sun; the bulbs stay lamps
    a = analyze(tmp_path / "s.pov")
    assert s.for_bake(a, "replace").lamp_reasons == ["light_source at s.pov:8"]
    assert s.for_bake(a, "keep").lamp_reasons == a.lamp_reasons and len(a.lamp_reasons) == 3


@needs_povray
def test_two_suns_the_brightest_is_the_scenes(tmp_path):
    body = ("#declare K = 0.5;\nlight_source { <1, 1, 1> color rgb K parallel }\n"
            "light_source { <-1, 2, 0> * 1e6 color rgb 2 }\n")
    s = search(scene(tmp_path, body))
    assert len(s.suns) == 2 and s.sun.block.line == 7
    assert any("another sun-like light" in w for w in s.warnings)
    assert list(s.removed("replace").values())[0].startswith("the scene's sun (far point)")


@needs_povray
def test_probe_failure_is_a_warning_not_an_error(tmp_path):
    s = search(scene(tmp_path, "light_source { Undefined_Vector color rgb 1 }\n"))
    assert s.sun is None and s.lights[0].status == "unread"
    assert any("probe failed" in w for w in s.warnings)


@needs_povray
def test_probe_result_is_cached(tmp_path):
    path = SCENES / "sun_area/area.pov"
    first = search(path, cache_dir=tmp_path / "cache")
    second = search(path, cache_dir=tmp_path / "cache")
    assert first.probe["cached"] is False and second.probe["cached"] is True
    assert second.sun.area == first.sun.area and second.sun.direction == first.sun.direction


def test_rewrite_blacks_out_only_the_removed_sun(tmp_path):
    a = analyze(SCENES / "sun_parallel/parallel.pov")
    s = find_scene_suns(a)
    out = rewrite(a, tmp_path / "out", "keep", removed=s.removed("replace"), layer="lamps")
    lines = out.main.read_text().splitlines()
    assert lines[4] == "light_source { <0,0,0> color rgb 0 }"  # same line, black
    assert lines[5].startswith("light_source { <0, 3, 2>")  # still a lamp (the lamps layer)
    kept = rewrite(a, tmp_path / "kept", "keep", removed=s.removed("keep"),
                   layer="lamps").main.read_text()
    assert "light_source { <-0.4, 1, -0.6> * 10" in kept
    changes = [c.text for c in plan(a, "keep", removed=s.removed("drop")).changes]
    assert any("--scene-sun drop" in c for c in changes)


def test_inspect_names_the_sun_and_the_action():
    a = analyze(SCENES / "sun_parallel/parallel.pov")
    text = format_inspection(a, "keep")
    assert "Scene's sun (--scene-sun replace):" in text
    assert "parallel.pov:5" in text and "tint <1.208, 0.9661, 0.7246>" in text
    assert "replace: the scene's sun at parallel.pov:5 is removed from the lamps layer" in text
    assert "light_source at parallel.pov:5" not in text.split("Lamps:")[1].splitlines()[0]
    keep = format_inspection(a, "keep", scene_sun="keep")
    assert "stays in the lamps layer" in keep
    data = json.loads(json.dumps(inspection_json(a, "keep", scene_sun="drop")))
    sun = data["scene_sun"]
    assert sun["mode"] == "drop" and sun["sun"] == "parallel.pov:5" and sun["style"] is None
    assert sun["lights"][0]["form"] == "parallel" and sun["lights"][0]["tint"] is not None
    assert sun["compass"]["elevation"] == pytest.approx(
        math.degrees(math.asin(unit([-4, 10, -6])[1])))
    none = inspection_json(analyze(SCENES / "basic/room.pov"), "keep")["scene_sun"]
    assert none["sun"] is None and none["style"] is None


def test_light_body_reader():
    src = (b"light_source { vrotate(<0,0,-1e6>, <a, b, 0>) + Off * 2, Col * <1, 0.9, 0.8> "
           b"area_light x*2, y*2, N, 3 adaptive 1 jitter translate <1, 2, 3> rotate 5*y }")
    tokens = tokenize(src, "x.pov")
    pairs, _ = match_braces(tokens)
    body = light_body(tokens, src, 1, pairs[1])
    assert body.location.text == "vrotate(<0,0,-1e6>, <a, b, 0>) + Off * 2"
    assert body.colour == "Col * <1, 0.9, 0.8>" and not body.colour_literal
    assert [e.text for e in body.items["area_light"][1]] == ["x*2", "y*2", "N", "3"]
    assert {"jitter"} <= body.flags
    assert [t.text for t in body.transforms] == ["translate <1, 2, 3>", "rotate 5*y"]
    tokens = tokenize(b"<1, (2 > 1), 3>.x * 2 White", "y")
    assert tokens[expression_end(tokens, 0, len(tokens))].text == "White"


def test_plain_sun_definition_is_unchanged():
    """Image keys hash Light.to_dict(): the plain sun's must stay byte-identical."""
    d = compass_to_math(200.0, 35.0)
    light = sun_light(d, kind="sun-bare")
    expected = {"kind": "sun-bare", "lamps": False, "terms": [],
                "sun": {"direction": [float(v) for v in unit(d)], "colour": 1.0},
                "radiosity": False}
    assert json.dumps(light.to_dict(), sort_keys=True) == json.dumps(expected, sort_keys=True)
    assert sun_light(d, style=None).to_dict() == sun_light(d).to_dict()
    styled = sun_light(d, kind="sun-bare", style=SunStyle(tint=(1.2, 0.95, 0.8)))
    sun = styled.to_dict()["sun"]
    assert sun["tint"] == [1.2, 0.95, 0.8] and "area" not in sun
