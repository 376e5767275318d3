"""Sky domes (povsky.pov.domes): found with file:line and why, cut from the rewritten copies
so that povsky's sky shows (real POV-Ray, 16x12), kept by --keep-dome, and a sky that stays
hidden stops the bake naming the object."""

from __future__ import annotations

import json
import shutil
import subprocess
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from povsky.cli import main as cli
from povsky.errors import PovskyError
from povsky.pov.domes import check_sky_reachable, domes_to_cut, find_domes
from povsky.pov.inspect_report import format_inspection, inspection_json
from povsky.pov.rewrite import rewrite
from povsky.pov.scene import analyze

SCENES = Path(__file__).resolve().parents[1] / "scenes"
BUNDLED = Path(__file__).resolve().parents[2] / "scenes"
SKYDOME = SCENES / "dome/skydome.pov"

HEAD = """#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 1, -4> look_at <0, 1, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } }
plane { y, 0 pigment { rgb 0.6 } }
"""
GRADIENT = "pigment { gradient y color_map { [0 rgb <0.8, 0.9, 1>] [1 rgb <0.2, 0.4, 0.9>] } }"
DOME_SPHERE = f"sphere {{ 0, 10000 hollow {GRADIENT} finish {{ emission 1 diffuse 0 }} }}"
SCALED_DOME = ("sphere { 0, 1 scale 5000 hollow texture { pigment { rgb <0.4, 0.6, 1> } "
               "finish { emission 1 } } no_shadow }")
SKY_RGB = (0.3, 0.5, 1.0)  # the test driver's sky_sphere


def write(tmp_path: Path, body: str, head: str = HEAD, name: str = "s.pov") -> Path:
    path = tmp_path / name
    path.write_text(head + body)
    return path


def line_of(path: Path, text: str) -> int:
    return next(n for n, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def search(path: Path, keep=()):
    analysis = analyze(path)
    return analysis, find_domes(analysis, keep)


# --- recognising domes ------------------------------------------------------------------------


def test_dome_sphere(tmp_path):
    path = write(tmp_path, DOME_SPHERE + "\n")
    analysis, found = search(path)
    (dome,) = found.items
    assert (dome.where, dome.action, dome.status) == (f"s.pov:{line_of(path, 'hollow')}",
                                                       "remove", "dome")
    assert dome.shape == "sphere radius 10000"
    assert dome.why == "hollow, emission 1: encloses the camera at <0, 1, -4>"
    (cut,) = found.cuts()
    assert path.read_bytes()[cut.start:cut.end].decode() == DOME_SPHERE
    check_sky_reachable(analysis, found)


def test_scaled_sphere_dome(tmp_path):
    path = write(tmp_path, SCALED_DOME + "\n")
    analysis, found = search(path)
    (dome,) = found.domes
    assert dome.shape == "sphere radius 1 scaled to 5000"
    assert "no_shadow" in dome.why and "hollow" in dome.why and "encloses the camera" in dome.why
    assert path.read_bytes()[dome.start:dome.end].decode() == SCALED_DOME
    # the same sphere without its scale is a small glowing ball in the scene, not a sky
    small = write(tmp_path, SCALED_DOME.replace("scale 5000 ", "") + "\n", name="small.pov")
    assert search(small)[1].items == []


def test_corpus_dome_scene_names_its_line():
    analysis, found = search(SKYDOME)
    assert [(d.where, d.action) for d in found.items] == [("skydome.pov:6", "remove")]
    assert domes_to_cut(analysis) == found.cuts()
    assert found.cuts()[0].what == "sky dome (sphere radius 1 scaled to 5000)"


def test_object_wrapped_dome_is_cut_whole(tmp_path):
    body = ("object {\n  sphere { 0, 1 }\n  hollow no_shadow\n  pigment { rgb 1 } "
            "finish { ambient 1 diffuse 0 }\n  scale <8000, 6000, 8000>\n}\n")
    path = write(tmp_path, body)
    (dome,) = search(path)[1].domes
    assert dome.where == f"s.pov:{line_of(path, 'object {')}"
    assert dome.shape == "sphere radius 1 scaled to 6000" and "ambient 1" in dome.why
    assert path.read_bytes()[dome.start:dome.end].decode() == body.strip()


def test_declared_dome_is_cut_where_it_is_used(tmp_path):
    body = (f"#declare SkyDome = {DOME_SPHERE}\n"
            "#declare Sky2 = object { SkyDome rotate y*30 }\n"
            "object { Sky2 }\n")
    path = write(tmp_path, body)
    analysis, found = search(path)
    (dome,) = found.items
    use = line_of(path, "object { Sky2 }")
    assert dome.where == f"s.pov:{use}" and dome.action == "remove"
    assert dome.defined == f"declared as SkyDome at s.pov:{line_of(path, 'SkyDome =')}"
    assert path.read_bytes()[dome.start:dome.end] == b"object { Sky2 }"  # declarations stay
    # a declared dome that is never used places nothing
    unused = write(tmp_path, f"#declare SkyDome = {DOME_SPHERE}\n", name="unused.pov")
    assert search(unused)[1].items == []


def test_in_a_union_only_the_dome_goes(tmp_path):
    body = f"union {{\n  {DOME_SPHERE}\n  box {{ -1, 1 pigment {{ rgb 1 }} translate x*3 }}\n}}\n"
    path = write(tmp_path, body)
    (dome,) = search(path)[1].domes
    assert path.read_bytes()[dome.start:dome.end].decode() == DOME_SPHERE


def test_sky_planes_and_discs(tmp_path):
    body = ("plane { y, 1000 hollow pigment { bozo } finish { emission 0.8 } }\n"  # a sky
            "plane { -y, -500 no_shadow pigment { rgb 1 } }\n"  # the same, normal down
            "plane { y, -2000 hollow finish { emission 1 } }\n"  # below the camera
            "plane { x, 3000 hollow finish { emission 1 } }\n"  # a wall, not a sky
            "plane { y, 50 hollow finish { emission 1 } }\n"  # a ceiling
            "disc { <0, 800, 0>, y, 5000 no_shadow pigment { rgb 1 } }\n"  # a sky
            "disc { <0, 800, 0>, y, 300 no_shadow pigment { rgb 1 } }\n")  # too small
    path = write(tmp_path, body)
    found = search(path)[1]
    assert [(d.line, d.shape) for d in found.domes] == [
        (7, "plane 999 above the camera"), (8, "plane 499 above the camera"),
        (12, "disc radius 5000, 799 above the camera")]
    assert all("hangs over the camera at <0, 1, -4>" in d.why for d in found.domes)
    assert line_of(path, "plane { y, 0 ") == 6 and len(found.items) == 3  # the floor stays


def test_skies_inc_cloud_objects(tmp_path):
    body = '#include "colors.inc"\n#include "skies.inc"\nobject { O_Cloud1 }\n' \
           "object {\n  O_Cloud2 rotate y*10\n}\n"
    path = write(tmp_path, body)
    analysis, found = search(path)
    assert [(d.line, d.shape) for d in found.domes] == [
        (9, "sphere radius 10000"), (10, "plane 499 above the camera")]
    assert [d.why.split(":")[0] for d in found.domes] == [
        "O_Cloud1 from skies.inc", "O_Cloud2 from skies.inc"]
    assert [d.opaque for d in found.domes] == [False, False]  # clouds: the sky shows through
    # --keep-dome may name the identifier's line as well as the statement's
    kept = find_domes(analysis, ["s.pov:11"])
    assert [d.action for d in kept.domes] == ["remove", "keep"]
    check_sky_reachable(analysis, kept)  # see-through clouds do not stop the bake


def test_dome_made_by_a_macro_is_cut_from_its_body(tmp_path):
    body = f"#macro MakeSky()\n  {DOME_SPHERE}\n#end\nMakeSky()\n"
    path = write(tmp_path, body)
    (dome,) = search(path)[1].domes
    assert dome.action == "remove" and dome.line == 8
    unsafe = write(tmp_path, body.replace("\nMakeSky()\n", "\nobject { MakeSky() }\n"),
                   name="unsafe.pov")
    analysis, found = search(unsafe)
    (dome,) = found.domes
    assert dome.action == "stays" and "called at unsafe.pov:10" in dome.uncut
    with pytest.raises(PovskyError, match=r"unsafe.pov:8: .*povsky cannot remove it"):
        check_sky_reachable(analysis, found)


def test_camera_transforms_and_declared_cameras(tmp_path):
    head = HEAD.replace("camera { location <0, 1, -4> look_at <0, 1, 0> }",
                        "#declare Cam = camera { location <0, 1, -4> look_at <0, 1, 0> }\n"
                        "camera { Cam translate <0, 0, 20000> }")
    path = write(tmp_path, DOME_SPHERE + "\n", head=head)
    (item,) = search(path)[1].items
    assert item.action == "ignore"
    assert "does not enclose the camera at <0, 1, 19996>" in item.why
    computed = write(tmp_path, DOME_SPHERE + "\n", name="c.pov",
                     head=HEAD.replace("location <0, 1, -4>", "location Where"))
    (dome,) = search(computed)[1].domes
    assert "encloses the origin (the camera's location is not a literal)" in dome.why


# --- what is not a dome -------------------------------------------------------------------------


def test_no_false_positives(tmp_path):
    body = ("plane { y, 0 pigment { rgb 1 } }\n"  # a floor
            "sphere { <0, -6000, 0>, 6000 pigment { rgb 0.5 } }\n"  # a planet under the camera
            "sphere { 0, 2000 hollow pigment { rgbt 1 } interior { media { scattering "
            "{ 1, 0.001 } } } }\n"  # an atmosphere: a media container
            "object { sphere { 0, 1 } bounded_by { sphere { 0, 5000 } } }\n"
            "difference { sphere { 0, 9000 hollow finish { emission 1 } } box { -1, 1 } }\n"
            "sphere { 0, 50 hollow finish { emission 1 } }\n")
    path = write(tmp_path, body)
    analysis, found = search(path)
    assert found.cuts() == []
    assert [(d.line, d.action) for d in found.items] == [(8, "ignore"), (9, "ignore")]
    assert "does not enclose the camera" in found.items[0].why
    assert "media" in found.items[1].why
    check_sky_reachable(analysis, found)


@pytest.mark.parametrize("scene", sorted(
    [p for p in SCENES.glob("*/*.pov") if p.parent.name not in ("fail", "dome")]
    + list(BUNDLED.glob("*.pov")), key=str), ids=lambda p: p.parent.name + "/" + p.name)
def test_no_dome_in_the_other_scenes(scene):
    analysis = analyze(scene, [SCENES / "lib"] if scene.parent.name == "ext" else [])
    found = find_domes(analysis)
    assert found.items == []
    check_sky_reachable(analysis, found)


# --- --keep-dome and a hidden sky -----------------------------------------------------------------


def test_keep_dome_opts_out_and_the_bake_would_stop(tmp_path, monkeypatch):
    analysis = analyze(SKYDOME)
    monkeypatch.chdir(tmp_path)
    for spec in ("skydome.pov:6", str(SKYDOME) + ":6", "dome/skydome.pov:6"):
        if spec.startswith("dome/"):
            monkeypatch.chdir(SCENES)
        found = find_domes(analysis, [spec])
        assert [d.action for d in found.items] == ["keep"] and found.cuts() == []
    with pytest.raises(PovskyError) as info:
        check_sky_reachable(analysis, found)
    text = str(info.value)
    assert "povsky's sky cannot reach the camera" in text
    assert "skydome.pov:6: sphere radius 1 scaled to 5000" in text
    assert "drop --keep-dome skydome.pov:6" in text


@pytest.mark.parametrize(("spec", "needle"), [
    ("skydome.pov:7", "--keep-dome skydome.pov:7: no sky dome there; the sky domes povsky "
                      "found: skydome.pov:6"),
    ("other.pov:6", "no sky dome there"),
    ("skydome.pov", "keep_dome: expected FILE:LINE"),
    ("skydome.pov:six", "keep_dome: expected FILE:LINE"),
])
def test_unknown_keep_dome(spec, needle):
    with pytest.raises(PovskyError, match=needle.replace(".", r"\.")):
        find_domes(analyze(SKYDOME), [spec])


def test_keep_dome_in_a_scene_without_domes(tmp_path):
    path = write(tmp_path, "")
    with pytest.raises(PovskyError, match=r"s.pov:3: no sky dome there; .*: none in s.pov"):
        find_domes(analyze(path), ["s.pov:3"])


def test_a_closed_sphere_that_is_not_a_dome_stops_the_bake(tmp_path):
    path = write(tmp_path, "sphere { 0, 500 pigment { rgb 1 } }\n")
    analysis, found = search(path)
    (item,) = found.items
    assert (item.status, item.action, item.opaque) == ("stays", "stays", True)
    with pytest.raises(PovskyError, match=r"s.pov:7: sphere radius 500, encloses the camera .*"
                                          r"mark it hollow or no_shadow"):
        check_sky_reachable(analysis, found)
    # see-through: no stop; a declared texture: a warning, no stop
    for body, warned in (("sphere { 0, 500 pigment { rgbt <1, 1, 1, 0.5> } }\n", False),
                         ("sphere { 0, 500 texture { T_Shell } }\n", True)):
        other = write(tmp_path, body, name="o.pov")
        analysis, found = search(other)
        check_sky_reachable(analysis, found)
        assert bool(found.warnings()) is warned


def test_a_dome_that_cannot_be_removed_stops_the_bake(tmp_path):
    path = write(tmp_path, f"#declare Skies = array[1]\n#declare Skies[0] = {DOME_SPHERE}\n"
                           "object { Skies[0] }\n")
    analysis, found = search(path)
    (dome,) = found.domes
    assert dome.action == "stays" and dome.uncut == "it is an array element"
    with pytest.raises(PovskyError, match="an array element"):
        check_sky_reachable(analysis, found)


def test_for_bake_drops_the_glow_of_a_removed_dome(tmp_path):
    path = write(tmp_path, DOME_SPHERE + "\nsphere { 0, 0.2 finish { emission 2 } }\n")
    analysis, found = search(path)
    assert analysis.lamp_reasons[-2:] == ["emission at s.pov:7", "emission at s.pov:8"]
    view = found.for_bake(analysis)
    assert view.lamp_reasons[-1:] == ["emission at s.pov:8"]
    assert "emission at s.pov:7" not in view.lamp_reasons
    # the dome's finish is gone with it: nothing to edit there
    assert [b.line for b in analysis.blocks_of("finish")] == [7, 8]
    assert [b.line for b in view.blocks_of("finish")] == [8]
    only_glow = write(tmp_path, DOME_SPHERE + "\n", head=HEAD.replace(
        "light_source { <2, 4, -3> color rgb 1 }", ""), name="glow.pov")
    analysis, found = search(only_glow)
    assert analysis.has_lamps and not found.for_bake(analysis).has_lamps


# --- inspect ----------------------------------------------------------------------------------


def test_inspect_lists_domes_and_the_cut():
    analysis = analyze(SKYDOME)
    text = format_inspection(analysis, "keep")
    assert ("skydome.pov:6                removed: sphere radius 1 scaled to 5000, hollow, "
            "emission 1: encloses the camera at <0, 1, -4>") in text
    assert "remove sky dome (sphere radius 1 scaled to 5000)" in text
    assert "skydome.pov:6                finish: emission 0" not in text  # cut with the dome
    assert "bake will stop" not in text
    kept = format_inspection(analysis, "keep", keep_dome=["skydome.pov:6"])
    assert "skydome.pov:6                kept (--keep-dome): sphere radius 1" in kept
    assert "remove sky dome" not in kept and "bake will stop: " in kept
    data = inspection_json(analysis, "keep")
    (dome,) = data["sky_domes"]
    assert (dome["where"], dome["action"], dome["shape"]) == (
        "skydome.pov:6", "remove", "sphere radius 1 scaled to 5000")
    assert data["sky_hidden"] is None
    assert any(c["text"].startswith("remove sky dome") for c in data["changes"])
    assert inspection_json(analysis, "keep", keep_dome=["skydome.pov:6"])["sky_hidden"]


def test_inspect_command_line_keep_dome():
    runner = CliRunner()
    out = runner.invoke(cli, ["inspect", "--json", "--keep-dome", "skydome.pov:6",
                              str(SKYDOME)])
    assert out.exit_code == 0, out.output
    assert json.loads(out.output)["sky_domes"][0]["action"] == "keep"
    bad = runner.invoke(cli, ["inspect", "--keep-dome", "skydome.pov:1", str(SKYDOME)])
    assert bad.exit_code == 2
    assert "--keep-dome skydome.pov:1: no sky dome there" in bad.output


# --- the rewritten copies render without their domes (real POV-Ray) -----------------------------

TEST_SKY = """#declare POVSKY_TEST_SAVED_VERSION = version;
#version 3.7;
global_settings { radiosity { count 12 recursion_limit 1 pretrace_start 0.08 pretrace_end 0.04
                              nearest_count 5 } }
background { rgb 0 }
sky_sphere { pigment { rgb <0.3, 0.5, 1> } }
#version POVSKY_TEST_SAVED_VERSION;
"""

RENDERED = {
    "corpus": None,  # tests/scenes/dome/skydome.pov
    "sphere": DOME_SPHERE + "\n",
    "declared": f"#declare SkyDome = {DOME_SPHERE}\nobject {{ SkyDome }}\n",
    "union": f"union {{ {DOME_SPHERE} box {{ -0.2, 0.2 translate <1, 0.2, 0> }} }}\n",
    "wrapped": "object { sphere { 0, 1 } hollow no_shadow pigment { rgb 1 } "
               "finish { ambient 1 diffuse 0 } scale 8000 }\n",
    "macro": f"#macro MakeSky()\n  {DOME_SPHERE}\n#end\nMakeSky()\n",
    "clouds": '#include "colors.inc"\n#include "skies.inc"\nobject { O_Cloud1 }\n'
              "object { O_Cloud2 }\n",
    "plane": "plane { y, 1000 hollow no_shadow pigment { rgb 1 } finish { emission 1 } }\n",
}


def _render(cwd: Path, driver: Path, library: Sequence[Path]) -> tuple[np.ndarray | None, str]:
    import OpenImageIO as oiio  # noqa: N813

    out = driver.with_suffix(".exr")
    proc = subprocess.run(["povray", f"+I{driver.name}", f"+O{out}", "+FE", "+W16", "+H12",
                           "-D", "Work_Threads=1", *(f"+L{p}" for p in library)],
                          cwd=cwd, capture_output=True, text=True, timeout=120)
    log = proc.stdout + proc.stderr
    if "POV-Ray finished" not in log or not out.is_file():
        return None, log
    return np.asarray(oiio.ImageBuf(str(out)).get_pixels()), log


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    if shutil.which("povray") is None:
        pytest.skip("povray not installed")
    root = tmp_path_factory.mktemp("domes")
    jobs = {}
    for name, body in RENDERED.items():
        if body is None:
            scene = SKYDOME
        else:
            (root / name).mkdir()
            scene = write(root / name, body)
        analysis = analyze(scene)
        for cut in (False, True):
            out = root / f"{name}_{'cut' if cut else 'kept'}"
            rw = rewrite(analysis, out, "keep", cuts=find_domes(analysis).cuts() if cut else ())
            (out / "test_sky.inc").write_text(TEST_SKY)
            driver = out / "driver.pov"
            driver.write_text(f'#version 3.7;\n#include "{rw.main.name}"\n'
                              '#include "test_sky.inc"\n')
            jobs[(name, cut)] = (out, driver, rw.library_paths)
    with ThreadPoolExecutor(max_workers=8) as pool:
        results = dict(zip(jobs, pool.map(lambda job: _render(*job), jobs.values()),
                           strict=True))
    return results


@pytest.mark.povray
@pytest.mark.parametrize("name", list(RENDERED))
def test_the_dome_is_gone_from_the_renders(renders, name):
    kept, log = renders[(name, False)]
    cut, cut_log = renders[(name, True)]
    assert kept is not None, log[-2000:]
    assert cut is not None, cut_log[-2000:]
    assert "Parse Error" not in cut_log.replace("Possible Parse Error", "")
    # behind the dome (emission zeroed in the sky renders) the camera saw no sky at all;
    # without it, the top row is povsky's sky itself and the scene is lit by it
    if name != "clouds":  # skies.inc's clouds are partly see-through
        assert kept[:3].max() < 0.05
    assert cut[0, 0] == pytest.approx(SKY_RGB, abs=2e-3)
    assert cut.mean() > kept.mean() + 0.05
