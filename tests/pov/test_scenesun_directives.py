"""The scene's own sun when its light_source holds directives (``#if (AreaLight=on)
area_light ... #end``): POV-Ray's parse-only probe decides the branches, so the sun is read and
replaced (never two suns); a block povsky cannot resolve is refused naming its line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from povsky.bake.context import BakeOptions, prepare
from povsky.errors import PovskyError
from povsky.pov.quality import get_quality
from povsky.pov.rewrite import rewrite
from povsky.pov.scene import analyze
from povsky.pov.scenesun import find_scene_suns

pytestmark = pytest.mark.povray
SCENE = Path(__file__).resolve().parents[1] / "scenes" / "sun_directives" / "directives.pov"
HEAD = """#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 6, -6> look_at <0, 0, 0> angle 60 }
plane { y, 0 pigment { rgb 1 } }
"""


def _scene(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "s.pov"
    path.write_text(HEAD + body)
    return path


def test_a_sun_with_directives_is_read_in_the_branches_povray_takes(tmp_path):
    analysis = analyze(SCENE)
    search = find_scene_suns(analysis, cache_dir=tmp_path)
    sun = search.sun
    assert sun is not None and sun.where == "directives.pov:8", search.lights
    assert sun.area is not None and sun.area.samples == (3, 3)  # the #if branch
    assert sun.area.circular and sun.area.orient and sun.area.adaptive == 1
    assert sun.colour == pytest.approx((1.0, 0.9, 0.8))  # the #ifdef branch
    style = search.style("replace")
    assert style.area is not None and style.tint is not None
    # the lamps layer has no light left: the scene's sun is black there, povsky's replaces it
    out = rewrite(analysis, tmp_path / "out", "keep", removed=search.removed("replace"),
                  layer="lamps")
    text = out.main.read_text()
    assert "light_source { <0,0,0> color rgb 0" in text and "area_light" not in text


def test_the_other_branches(tmp_path):
    scene = tmp_path / "off.pov"
    scene.write_text(SCENE.read_text().replace("#declare AreaLight = on;",
                                               "#declare AreaLight = off;")
                     .replace("#declare Warm = 1;", ""))
    sun = find_scene_suns(analyze(scene)).sun
    assert sun is not None and sun.area is None
    assert sun.colour == pytest.approx((1.0, 1.0, 1.0))


def test_a_bake_of_it_has_one_sun_povskys(tmp_path):
    """Before, the sun stayed in the lamps layer as written and povsky added its own: two
    suns.  Now there is no lamps layer (its only light is the scene's sun, replaced)."""
    out = tmp_path / "bake"
    result = subprocess.run([sys.executable, "-m", "povsky.cli", "bake", str(SCENE), "--size",
                             "16x12", "--quality", "draft", "--order", "1", "--full", "--out",
                             str(out), "--quiet"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    kinds = [image["kind"] for image in json.loads((out / "manifest.json").read_text())["images"]]
    assert "lamps" not in kinds and "sky" in kinds


@pytest.mark.parametrize("body, words", [
    ("light_source { <0, 0, -10000> color rgb 1\n #declare Q = 1;\n rotate <50, 30, 0> }\n",
     "#declare at line 6"),
    ("#macro Sun(A) light_source { <0, 0, -10000> color rgb 1\n"
     " #if (A) area_light x * 100, y * 100, 2, 2 #end rotate <50, 30, 0> } #end\n"
     "Sun(0)\nSun(1)\n", "different branches"),
])
def test_a_block_povsky_cannot_resolve_is_refused_naming_its_line(tmp_path, body, words):
    scene = _scene(tmp_path, body)
    options = BakeOptions(size=(8, 6), quality=get_quality("draft"), order=1, quiet=True,
                          out=tmp_path / "b")
    with pytest.raises(PovskyError, match=rf"^s\.pov:5: povsky cannot read this light_source"
                                          rf" .*{words}.*--scene-sun keep"):
        prepare(scene, options)
    kept = prepare(scene, BakeOptions(**{**options.__dict__, "scene_sun": "keep"}))
    assert kept.scene_suns.sun is None  # kept as written: the user's choice, named by them
