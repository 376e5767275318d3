"""Scene analysis on the corpus in tests/scenes, plus POV-Ray checks of the rules it follows."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from povsky.errors import PovskyError
from povsky.pov.includes import include_candidates, resolve_include, system_include_dirs
from povsky.pov.scene import analyze

SCENES = Path(__file__).resolve().parents[1] / "scenes"
LIB = SCENES / "lib"
needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")


def kinds(analysis, kind):
    return [(analysis.rel(f.file), f.line) for f in analysis.of_kind(kind)]


def write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def render_mean(scene: Path, cwd: Path, *extra: str) -> float:
    """Render a tiny image with the real povray; the mean pixel value."""
    import OpenImageIO as oiio  # noqa: N813

    out = cwd / (scene.stem + "_out.exr")
    proc = subprocess.run(
        ["povray", f"+I{scene}", f"+O{out}", "+FE", "+W8", "+H6", "-D", "Work_Threads=1",
         *extra],
        cwd=cwd, capture_output=True, text=True, timeout=60,
    )
    assert "POV-Ray finished" in proc.stdout + proc.stderr, proc.stderr[-2000:]
    return float(np.mean(oiio.ImageBuf(str(out)).get_pixels()))


# --- the corpus ----------------------------------------------------------------------------


def test_basic_scene():
    a = analyze(SCENES / "basic/room.pov")
    assert kinds(a, "sky_sphere") == [("room.pov", 9)]
    assert kinds(a, "background") == [("room.pov", 10)]
    assert kinds(a, "radiosity") == [("room.pov", 6)]
    assert kinds(a, "light_source") == [("room.pov", 11)]
    assert kinds(a, "camera") == [("room.pov", 8)]
    assert a.version == 3.7 and not a.legacy_ambient
    assert a.assumed_gamma == 1.0
    assert a.up == (0.0, 1.0, 0.0) and "default +y" in a.up_source
    assert a.has_lamps and a.warnings == []
    std = [i for i in a.includes if i.status == "standard"]
    assert [i.name for i in std] == ["colors.inc"]
    assert list(a.files) == [(SCENES / "basic/room.pov").resolve()]
    for f in a.findings:
        assert f.file.name == "room.pov" and f.line > 0 and f.text


def test_nested_includes_in_subdirectories():
    a = analyze(SCENES / "includes/main.pov")
    rels = [a.rel(p) for p in a.files]
    assert rels == ["main.pov", "inc/lamps.inc", "inc/deeper/shades.inc"]
    assert kinds(a, "light_source") == [("inc/lamps.inc", 3)]
    assert kinds(a, "sky_sphere") == [("inc/lamps.inc", 4)]
    assert kinds(a, "radiosity") == [("inc/deeper/shades.inc", 3)]
    assert {i.name: i.status for i in a.includes} == {
        "colors.inc": "standard", "inc/lamps.inc": "local", "inc/deeper/shades.inc": "local"}
    for path, digest in a.files.items():
        assert len(digest) == 64 and path.is_file()


def test_include_cycle_is_followed_once():
    a = analyze(SCENES / "cycle/a.pov")
    assert [a.rel(p) for p in a.files] == ["a.pov", "b.inc", "c.inc"]
    assert kinds(a, "light_source") == [("c.inc", 4)]
    assert len(a.includes) == 3


def test_macro_declared_and_looks_like_lights():
    a = analyze(SCENES / "macros/macro_lights.pov")
    lights = a.blocks_of("light_source")
    assert [(b.line, b.declared, b.macro) for b in lights] == [
        (5, None, "Lamp"), (7, "Key_Light", None), (8, "Bulb", None), (15, None, None)]
    assert [b.looks_like for b in lights] == [False, False, True, False]
    assert kinds(a, "looks_like") == [("macro_lights.pov", 10)]
    assert any("looks_like" in w for w in a.warnings)


def test_multiple_global_settings_and_object_radiosity():
    a = analyze(SCENES / "multi_gs/multi_global.pov")
    assert len(a.of_kind("global_settings")) == 3
    # only the global one; the sphere's radiosity { importance } is not povsky's business
    assert kinds(a, "radiosity") == [("multi_global.pov", 5)]


def test_sky_inside_if_and_declared_sky():
    a = analyze(SCENES / "conditional/sky_in_if.pov")
    skies = a.blocks_of("sky_sphere")
    assert [(b.line, b.declared, b.conditional) for b in skies] == [
        (5, "Day_Sky", False), (7, None, True), (12, None, True)]
    assert [(b.line, b.conditional) for b in a.blocks_of("background")] == [(9, True)]


def test_keywords_in_strings_and_comments_are_not_found():
    for scene in ("strings/braces_in_strings.pov", "comments/keywords_in_comments.pov"):
        a = analyze(SCENES / scene)
        assert a.of_kind("sky_sphere") == [] and a.of_kind("background") == []
        assert a.of_kind("radiosity") == []
        assert len(a.of_kind("light_source")) == 1, scene
        assert a.warnings == [], a.warnings


def test_z_up_camera():
    a = analyze(SCENES / "zup/zup.pov")
    assert a.up == pytest.approx((0.0, 0.0, 1.0))
    assert a.up_source == "camera sky at zup.pov:5"
    assert kinds(a, "camera_sky") == [("zup.pov", 5)]


@pytest.mark.parametrize(
    "camera, up, source",
    [("camera { sky z location <0,-4,1> look_at 0 }", (0, 0, 1), "camera sky at s.pov:2"),
     ("camera { sky y location -4 look_at 0 }", (0, 1, 0), "camera sky at s.pov:2"),
     ("camera { location -4 sky <0, 0, 5> look_at 0 }", (0, 0, 1), "camera sky at s.pov:2"),
     ("camera { location -4 look_at 0 }", (0, 1, 0), "default +y (the camera at s.pov:2 has "
                                                     "no sky vector)"),
     ("#declare Up = z;\ncamera { sky Up location -4 look_at 0 }", (0, 1, 0),
      "default +y (camera sky at s.pov:3 is not a literal)"),
     ("#declare C = camera { sky z location -4 look_at 0 }\ncamera { C }", (0, 0, 1),
      "camera sky at s.pov:2 (declared camera C, used at s.pov:3)"),
     ("", (0, 1, 0), "default +y (the scene has no camera statement)")],
)
def test_up_axis_from_the_camera(tmp_path, camera, up, source):
    write(tmp_path, {"s.pov": f"#version 3.7;\n{camera}\n"})
    a = analyze(tmp_path / "s.pov")
    assert a.up == pytest.approx(up)
    assert a.up_source == source


def test_last_camera_wins_and_transforms_warn(tmp_path):
    write(tmp_path, {"s.pov": "camera { sky z location -4 look_at 0 }\n"
                              "camera { sky x location -4 look_at 0 rotate <0, 0, 30> }\n"})
    a = analyze(tmp_path / "s.pov")
    assert a.up == (1.0, 0.0, 0.0)
    assert any("2 camera statements" in w for w in a.warnings)
    assert any("rotate" in w for w in a.warnings)


def test_rotation_about_the_up_axis_is_fine(tmp_path):
    write(tmp_path, {"s.pov": "#version 3.7;\n"
                              "camera { location -4 look_at 0 rotate y*30 rotate <0, -20, 0> }\n"})
    assert analyze(tmp_path / "s.pov").warnings == []


def test_skies_inc_clouds_and_sky_sphere_emission(tmp_path):
    write(tmp_path, {"s.pov": '#version 3.7;\n#include "skies.inc"\nobject { O_Cloud1 }\n'
                              "sky_sphere { pigment { rgb 1 } emission rgb 2 }\n"})
    a = analyze(tmp_path / "s.pov")
    assert [f.text for f in a.of_kind("sky_dome")] == [
        "O_Cloud1 (a cloud layer object from skies.inc)"]
    assert not a.has_lamps  # a sky_sphere's own emission is not a lamp


def test_emission_scene_has_lamps_without_light_sources():
    a = analyze(SCENES / "emission/glow.pov")
    assert a.of_kind("light_source") == []
    assert [f.text for f in a.of_kind("emission")] == ["emission 2", "emission 0"]
    assert a.has_lamps and a.lamp_reasons == ["emission at glow.pov:5"]


@pytest.mark.parametrize(
    "body, lamps",
    [("finish { emission 0 }", False), ("finish { emission rgb <0,0,0> }", False),
     ("finish { emission 0.5 }", True), ("finish { emission Glow }", True),
     ("finish { ambient 0.6 }", False),  # ignored under radiosity in #version 3.7 (measured)
     # media glow is the constant layer (povsky.bake.constant), not a lamp
     ("interior { media { emission 0.3 } }", False)],
)
def test_has_lamps(tmp_path, body, lamps):
    write(tmp_path, {"s.pov": f"#version 3.7;\nsphere {{ 0, 1 pigment {{ rgb 1 }} {body} }}\n"})
    assert analyze(tmp_path / "s.pov").has_lamps is lamps


def test_legacy_versions_count_ambient_as_a_lamp():
    a = analyze(SCENES / "legacy/v36.pov")
    assert a.version == 3.6 and a.legacy_ambient
    assert any("legacy" in r for r in a.lamp_reasons)
    assert any("assumed_gamma is not set" in w for w in a.warnings)
    b = analyze(SCENES / "noversion/noversion.pov")
    assert b.version is None and b.legacy_ambient and b.has_lamps
    assert any("no #version" in w for w in b.warnings)


def test_legacy_ambient_light_zero_means_no_ambient_lamp(tmp_path):
    write(tmp_path, {"s.pov": "#version 3.6;\nglobal_settings { ambient_light 0 }\n"
                              "sphere { 0, 1 pigment { rgb 1 } }\n"})
    assert not analyze(tmp_path / "s.pov").has_lamps


def test_assumed_gamma_other_than_one_warns(tmp_path):
    write(tmp_path, {"s.pov": "#version 3.7;\nglobal_settings { assumed_gamma 2.2 }\n"})
    a = analyze(tmp_path / "s.pov")
    assert a.assumed_gamma == 2.2
    assert any("assumed_gamma 2.2" in w for w in a.warnings)


def test_fog_media_and_sky_dome():
    fog = analyze(SCENES / "fog/foggy.pov")
    assert kinds(fog, "fog") == [("foggy.pov", 6)]
    assert [f.text for f in fog.of_kind("media")] == [
        "media with emission (its glow is rendered once, as the constant layer)"]
    assert [b.kind for b in fog.blocks if b.kind == "fog"] == ["fog"]
    assert not any("fog adds" in w for w in fog.warnings)  # handled: no longer a warning
    dome = analyze(SCENES / "dome/skydome.pov")
    assert kinds(dome, "sky_dome") == [("skydome.pov", 6)]
    assert any("sky dome" in w for w in dome.warnings)


def test_ordinary_big_plane_is_not_a_dome(tmp_path):
    write(tmp_path, {"s.pov": "plane { y, 0 pigment { rgb 1 } }\nsphere { 0, 50 }\n"
                              "object { sphere { 0, 1 } bounded_by { sphere { 0, 5000 } } }\n"})
    assert analyze(tmp_path / "s.pov").of_kind("sky_dome") == []


def test_includes_outside_the_scene_dir_and_on_library_paths():
    a = analyze(SCENES / "ext/scene.pov", [LIB])
    assert list(a.files)[1:] == [(SCENES / "shared/common.inc").resolve(),
                                  (LIB / "libthing.inc").resolve()]
    assert [i.status for i in a.includes] == ["local", "local"]
    with pytest.raises(PovskyError, match=r'scene.pov:4: #include "libthing" not found'):
        analyze(SCENES / "ext/scene.pov")


def test_computed_include_warns():
    a = analyze(SCENES / "computed/computed.pov")
    assert [i.status for i in a.includes] == ["computed"]
    assert any("computed file name" in w and "computed.pov:5" in w for w in a.warnings)


@pytest.mark.parametrize(
    "scene, message",
    [("fail/unterminated_comment.pov", r"unterminated_comment\.pov:3: unterminated block"),
     ("fail/unterminated_string.pov", r"unterminated_string\.pov:3: unterminated string"),
     ("fail/missing_include.pov", r'missing_include\.pov:2: #include "no_such_file\.inc" not '
                                  r"found \(searched: .*tests/scenes/fail")],
)
def test_failing_scenes_raise_clear_errors(scene, message):
    with pytest.raises(PovskyError, match=message):
        analyze(SCENES / scene)


def test_missing_scene_and_conditional_missing_include(tmp_path):
    with pytest.raises(PovskyError, match="scene file not found"):
        analyze(tmp_path / "nope.pov")
    write(tmp_path, {"s.pov": '#ifdef (HQ)\n  #include "hq_only.inc"\n#end\n'})
    a = analyze(tmp_path / "s.pov")
    assert [i.status for i in a.includes] == ["missing"]
    assert any("may never be included" in w for w in a.warnings)


def test_unbalanced_braces_warn(tmp_path):
    write(tmp_path, {"s.pov": "#if (1) sphere { 0, 1\n#else box { 0, 1\n#end\n"
                              "pigment { rgb 1 } }\nlight_source { <0, 1, 0> rgb 1 }\n"})
    a = analyze(tmp_path / "s.pov")
    assert any("unbalanced" in w for w in a.warnings)


def test_big_data_files_take_the_fast_path(tmp_path):
    mesh = "#declare M = mesh2 { vertex_vectors { 100000, " + ", ".join(
        ["<1.5,2.5,3.5>"] * 100000) + " } }\n"
    write(tmp_path, {"s.pov": '#version 3.7;\n#include "mesh.inc"\n', "mesh.inc": mesh})
    a = analyze(tmp_path / "s.pov")
    assert (tmp_path / "mesh.inc").resolve() in a.files


# --- include resolution --------------------------------------------------------------------


def test_include_candidates():
    assert include_candidates("a.inc") == ["a.inc"]
    assert include_candidates("a.INC") == ["a.INC"]
    assert include_candidates("a") == ["a.inc", "a"]
    assert include_candidates("a.mcr") == ["a.mcr.inc", "a.mcr"]


def test_resolve_tries_dot_inc_in_every_directory_first(tmp_path):
    write(tmp_path, {"cwd/y": "", "lib/y.inc": ""})
    got = resolve_include("y", [tmp_path / "cwd", tmp_path / "lib"])
    assert got == tmp_path / "lib/y.inc"


def test_nested_includes_resolve_relative_to_the_scene_dir(tmp_path):
    write(tmp_path, {"s.pov": '#include "sub/x.inc"\n', "sub/x.inc": '#include "y.inc"\n',
                     "y.inc": "light_source { 0 rgb 1 }\n", "sub/y.inc": "\n"})
    a = analyze(tmp_path / "s.pov")
    assert [a.rel(p) for p in a.files] == ["s.pov", "sub/x.inc", "y.inc"]


def test_standard_includes_are_not_followed():
    dirs = system_include_dirs()
    if not any((d / "colors.inc").is_file() for d in dirs):
        pytest.skip("POV-Ray's standard includes are not installed")
    a = analyze(SCENES / "basic/room.pov")
    assert all(p.name != "colors.inc" for p in a.files)


# --- POV-Ray itself agrees (tiny renders) ---------------------------------------------------


def _glow(value: float) -> str:
    return f"#declare G = {value};\n"


def _probe(include: str) -> str:
    """A scene whose image is a flat G (emission), G set by what ``include`` does."""
    return ("#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
            f"camera {{ location <0, 0, -3> look_at 0 }}\n{include}\n"
            "plane { z, 1 pigment { rgb 1 } finish { emission G ambient 0 diffuse 0 } }\n")


@pytest.mark.povray
@needs_povray
def test_povray_resolves_nested_includes_from_the_current_directory(tmp_path):
    write(tmp_path, {
        "s.pov": _probe('#include "sub/x.inc"'),
        "sub/x.inc": '#include "y.inc"\n',
        "y.inc": _glow(0.25),  # relative to the current directory: POV-Ray picks this one
        "sub/y.inc": _glow(0.75),  # relative to the including file
    })
    assert render_mean(tmp_path / "s.pov", tmp_path) == pytest.approx(0.25, abs=1e-3)
    a = analyze(tmp_path / "s.pov")
    assert (tmp_path / "y.inc").resolve() in a.files


@pytest.mark.povray
@needs_povray
def test_povray_tries_dot_inc_on_every_path_before_the_bare_name(tmp_path):
    write(tmp_path, {
        "scene/s.pov": _probe('#include "y"'),
        "scene/y": _glow(0.25),
        "lib/y.inc": _glow(0.75),
    })
    mean = render_mean(tmp_path / "scene/s.pov", tmp_path / "scene", f"+L{tmp_path / 'lib'}")
    assert mean == pytest.approx(0.75, abs=1e-3)
    a = analyze(tmp_path / "scene/s.pov", [tmp_path / "lib"])
    assert (tmp_path / "lib/y.inc").resolve() in a.files


@pytest.mark.povray
@needs_povray
def test_povray_block_comments_nest(tmp_path):
    # if comments did not nest, the comment would end after "inner */" and G would be 0.25
    write(tmp_path, {"s.pov": _probe("#declare G = 0.5;\n"
                                     "/* outer /* inner */ #declare G = 0.25; */")})
    assert render_mean(tmp_path / "s.pov", tmp_path) == pytest.approx(0.5, abs=1e-3)
