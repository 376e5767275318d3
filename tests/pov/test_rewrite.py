"""The rewriter: every corpus scene is rewritten and rendered with the real povray.

A test driver plays povsky's render driver (see the contract in ``povsky.pov.rewrite``):
``#version 3.7``, ``POVSKY_LAMPS``, the rewritten main file, then a trivial sky include with
its own radiosity and ``background { rgb 0 }``; povray runs in the output directory with the
scene's directory (and the library paths) as ``+L``. All renders of the module are done
once, in parallel (povray spends most of a tiny render waiting), by the ``renders`` fixture.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from povsky.errors import PovskyError
from povsky.pov.inspect_report import format_inspection, inspection_json
from povsky.pov.rewrite import _apply, _Edit, plan, rewrite
from povsky.pov.scene import analyze

SCENES = Path(__file__).resolve().parents[1] / "scenes"
LIB = SCENES / "lib"
# a scene named _*.pov is one povsky refuses on purpose (its sky cannot reach the camera)
CORPUS = sorted(p.relative_to(SCENES).as_posix() for p in SCENES.glob("*/*.pov")
                if p.parent.name != "fail" and not p.name.startswith("_"))
FAILING = sorted(p.relative_to(SCENES).as_posix() for p in (SCENES / "fail").glob("*.pov"))
needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")

TEST_SKY = """// test sky: radiosity, black background, an optional flat blue sky
#declare POVSKY_TEST_SAVED_VERSION = version;
#version 3.7;
global_settings { radiosity { count 12 recursion_limit 1 pretrace_start 0.08 pretrace_end 0.04
                              nearest_count 5 } }
background { rgb 0 }
#if (POVSKY_TEST_SKY) sky_sphere { pigment { rgb <0.3, 0.5, 1> } } #end
#version POVSKY_TEST_SAVED_VERSION;
"""

#: (lights, POVSKY_LAMPS, sky on): the renders made for every corpus scene
VARIANTS = [("keep", 0, 0), ("keep", 1, 0), ("keep", 0, 1), ("drop", 0, 0), ("drop", 1, 0)]
#: scenes where the layers are checked to add up: (lamps, sky) = lamps-only + sky-only
ADDITIVE = ["basic/room.pov", "emission/glow.pov", "legacy/v36.pov", "noversion/noversion.pov"]


def library_for(scene: str) -> list[Path]:
    return [LIB] if scene.startswith("ext/") else []


def tree_hashes(root: Path) -> dict[str, tuple[str, int]]:
    return {p.relative_to(root).as_posix(): (hashlib.sha256(p.read_bytes()).hexdigest(),
                                             p.stat().st_mtime_ns)
            for p in sorted(root.rglob("*")) if p.is_file()}


@dataclass
class Job:
    cwd: Path
    scene: Path
    out: Path
    library: list[Path]


def run_povray(job: Job) -> tuple[np.ndarray | None, str]:
    import OpenImageIO as oiio  # noqa: N813

    proc = subprocess.run(
        ["povray", f"+I{job.scene.name}", f"+O{job.out}", "+FE", "+W32", "+H24", "-D",
         "Work_Threads=1", *(f"+L{p}" for p in job.library)],
        cwd=job.cwd, capture_output=True, text=True, timeout=120,
    )
    log = proc.stdout + proc.stderr
    if "POV-Ray finished" not in log or not job.out.is_file():
        return None, log
    return np.asarray(oiio.ImageBuf(str(job.out)).get_pixels()), log


def layer_for(lamps: int, sky: int) -> str:
    """The copy a (lamps, sky) variant renders: the sky layer's, the lamps layer's, or the
    scene as written (lamps and sky together: the sum of those two)."""
    return "sky" if not lamps else ("full" if sky else "lamps")


def write_driver(out_dir: Path, main: Path, lamps: int, sky: int) -> Path:
    (out_dir / "test_sky.inc").write_text(TEST_SKY)
    driver = out_dir / f"driver_l{lamps}_s{sky}.pov"
    driver.write_text("#version 3.7;\n"
                      f"#declare POVSKY_TEST_SKY = {sky};\n"
                      f'#include "{main.relative_to(out_dir).as_posix()}"\n'
                      '#include "test_sky.inc"\n')
    return driver


@dataclass
class Renders:
    images: dict[tuple, np.ndarray | None]
    logs: dict[tuple, str]
    rewritten: dict[tuple[str, str], object]
    before: dict[str, tuple[str, int]]
    after: dict[str, tuple[str, int]]

    def image(self, *key) -> np.ndarray:
        img = self.images[key]
        assert img is not None, self.logs[key][-3000:]
        return img


@pytest.fixture(scope="module")
def renders(tmp_path_factory) -> Renders:
    if shutil.which("povray") is None:
        pytest.skip("povray not installed")
    root = tmp_path_factory.mktemp("rewrite")
    before = tree_hashes(SCENES)
    jobs: dict[tuple, Job] = {}
    rewritten = {}
    for scene in CORPUS:
        analysis = analyze(SCENES / scene, library_for(scene))
        for lights in ("keep", "drop"):
            base = root / scene.replace("/", "_").removesuffix(".pov") / lights
            copies = {layer: rewrite(analysis, base / layer, lights, layer=layer)
                      for layer in ("sky", "lamps", "full", "constant")}
            rewritten[(scene, lights)] = copies["sky"]
            rewritten[(scene, lights, "constant")] = copies["constant"]
            variants = [(lamps, sky) for lt, lamps, sky in VARIANTS if lt == lights]
            if lights == "keep" and scene in ADDITIVE:
                variants.append((1, 1))
            for lamps, sky in variants:
                rw = copies[layer_for(lamps, sky)]
                driver = write_driver(rw.out_dir, rw.main, lamps, sky)
                jobs[(scene, lights, lamps, sky)] = Job(
                    rw.out_dir, driver, driver.with_suffix(".exr"), list(rw.library_paths))
            if scene == "fog/foggy.pov":
                rw = copies["constant"]
                driver = write_driver(rw.out_dir, rw.main, 0, 0)
                jobs[(scene, lights, "constant")] = Job(
                    rw.out_dir, driver, driver.with_suffix(".exr"), list(rw.library_paths))
    for scene in ("skyonly/sky_only.pov", "basic/room.pov"):  # the originals, for reference
        src = SCENES / scene
        jobs[(scene, "original")] = Job(src.parent, src, root / (src.stem + "_orig.exr"), [])
    with ThreadPoolExecutor(max_workers=8) as pool:
        results = dict(zip(jobs, pool.map(run_povray, jobs.values()), strict=True))
    after = tree_hashes(SCENES)
    return Renders({k: v[0] for k, v in results.items()}, {k: v[1] for k, v in results.items()},
                   rewritten, before, after)


# --- every corpus scene ---------------------------------------------------------------------


@pytest.mark.povray
@pytest.mark.parametrize("scene", CORPUS)
@pytest.mark.parametrize("lights", ["keep", "drop"])
def test_rewritten_scene_renders(renders, scene, lights):
    for key in renders.images:
        if key[:2] == (scene, lights):
            img = renders.image(*key)
            assert img.shape == (24, 32, 3) and np.all(np.isfinite(img))
            log = renders.logs[key]
            assert not re.search(r"(?<!Possible )Parse Error", log), log[-3000:]
            assert "New instance of assumed_gamma" not in log


@pytest.mark.povray
@pytest.mark.parametrize("scene", [s for s in CORPUS if s != "fog/foggy.pov"])
def test_sky_layer_with_black_sky_is_black(renders, scene):
    """POVSKY_LAMPS = 0 and no sky: the scene's own sky, background, lights, emission and
    (legacy) ambient are all gone, so nothing lights anything."""
    for lights in ("keep", "drop"):
        assert renders.image(scene, lights, 0, 0).max() == 0.0, (scene, lights)


@pytest.mark.povray
def test_fog_glow_is_in_the_constant_layer_only(renders):
    # fog would add its colour to every basis image: the sky copy's fog is black (it only
    # attenuates), its glow renders once, in the constant layer's copy
    assert renders.image("fog/foggy.pov", "keep", 0, 0).max() == 0.0
    assert renders.image("fog/foggy.pov", "keep", "constant").mean() > 0.05


@pytest.mark.povray
@pytest.mark.parametrize("scene", [s for s in CORPUS if analyze(SCENES / s, library_for(s))
                                   .has_lamps and s not in ("fog/foggy.pov",)])
def test_lamps_on_only_when_povsky_lamps(renders, scene):
    on = renders.image(scene, "keep", 1, 0)
    assert on.mean() > 0.005, scene
    assert renders.image(scene, "keep", 0, 0).max() == 0.0
    assert renders.image(scene, "drop", 1, 0).max() == 0.0  # drop: off even with lamps on


@pytest.mark.povray
@pytest.mark.parametrize("scene", [s for s in CORPUS if s != "dome/skydome.pov"])
def test_povsky_sky_lights_the_rewritten_scene(renders, scene):
    # the skylight room sees its sky through a deep shaft only: dim at recursion_limit 1
    assert renders.image(scene, "keep", 0, 1).mean() > (0.002 if "skylight" in scene else 0.02)


@pytest.mark.povray
def test_a_sky_dome_hides_the_sky(renders):
    assert renders.image("dome/skydome.pov", "keep", 0, 1).max() == 0.0


@pytest.mark.povray
@pytest.mark.parametrize("scene", ADDITIVE)
def test_layers_add_up(renders, scene):
    """lamps + sky in one render == the lamps layer + the sky layer (single-threaded)."""
    both = renders.image(scene, "keep", 1, 1)
    parts = renders.image(scene, "keep", 1, 0) + renders.image(scene, "keep", 0, 1)
    assert np.abs(both - parts).max() < 2e-3 * max(1.0, both.max())


@pytest.mark.povray
def test_sky_sphere_only_scene_comes_out_black(renders):
    assert renders.image("skyonly/sky_only.pov", "original").mean() > 0.1  # its own sky
    assert renders.image("skyonly/sky_only.pov", "keep", 1, 0).max() == 0.0


@pytest.mark.povray
def test_declared_light_in_a_union_parses_with_lights_drop(renders):
    # Key_Light is #declared and used as object { Key_Light } inside a union
    assert renders.image("macros/macro_lights.pov", "drop", 1, 0).max() == 0.0
    assert renders.image("macros/macro_lights.pov", "keep", 1, 0).mean() > 0.05


@pytest.mark.povray
def test_source_files_are_never_modified(renders):
    assert renders.after == renders.before


# --- specific changes ------------------------------------------------------------------------


def rewritten_text(tmp_path: Path, scene: str, lights: str = "keep", name: str | None = None,
                   layer: str = "sky"):
    a = analyze(SCENES / scene, library_for(scene))
    rw = rewrite(a, tmp_path / lights / layer, lights, layer=layer)
    path = rw.main if name is None else rw.out_dir / name
    return a, rw, path.read_text(encoding="latin-1")


def test_sky_background_and_radiosity_are_gone(tmp_path):
    a, rw, text = rewritten_text(tmp_path, "basic/room.pov")
    again = analyze(rw.main)
    assert again.of_kind("sky_sphere") == [] and again.of_kind("background") == []
    assert again.of_kind("radiosity") == []
    assert "/* povsky: removed sky_sphere */" in text
    assert len(again.of_kind("light_source")) == 1
    original = (SCENES / "basic/room.pov").read_text().splitlines()
    lines = text.splitlines()
    # line numbers are kept: every untouched line is still where it was
    for n, line in enumerate(original):
        if "sky_sphere" not in line and "background" not in line and "radiosity" not in line \
                and "light_source" not in line and "finish" not in line and n > 1 \
                and "assumed_gamma" not in line:
            assert lines[n] == line


def test_declared_sky_sphere_is_kept_and_its_use_removed(tmp_path):
    _, _, text = rewritten_text(tmp_path, "conditional/sky_in_if.pov")
    assert "#declare Day_Sky = sky_sphere { pigment { rgb <0.3, 0.5, 1> } }" in text
    assert "sky_sphere { Day_Sky }" not in text
    assert text.count("/* povsky: removed sky_sphere */") == 2
    assert text.count("/* povsky: removed background */") == 1


def test_object_radiosity_block_is_kept(tmp_path):
    _, _, text = rewritten_text(tmp_path, "multi_gs/multi_global.pov")
    assert "radiosity { importance 0.5 }" in text
    assert "count 20" not in text


def test_radiosity_in_an_include_inside_global_settings_is_removed(tmp_path):
    a, rw, text = rewritten_text(tmp_path, "radinc/scene.pov")
    assert [(a.rel(f.file), f.line) for f in a.of_kind("radiosity")] == [("rad.inc", 2)]
    assert "/* povsky: removed radiosity */" in (rw.out_dir / "rad.inc").read_text()
    assert "radiosity { importance 1 }" in text
    # the prologue goes right after the leading '#version 3.7' (no semicolon)
    assert text.splitlines()[2].startswith("#version 3.7 global_settings { assumed_gamma 1 }")


def test_light_source_forms(tmp_path):
    _, _, lamps = rewritten_text(tmp_path, "macros/macro_lights.pov", "keep", layer="lamps")
    assert "light_source { P color C fade_distance 3 fade_power 1 }" in lamps  # as written
    _, _, keep = rewritten_text(tmp_path, "macros/macro_lights.pov", "keep")
    assert "light_source { <0,0,0> color rgb 0 }" in keep  # the sky layer: black, no #if
    assert "POVSKY_LAMPS" not in keep  # no switch: each layer has its own copy
    _, _, drop = rewritten_text(tmp_path, "macros/macro_lights.pov", "drop")
    assert "#declare Key_Light = light_source { <0,0,0> color rgb 0 }" in drop
    assert "looks_like {" not in drop
    assert "object { Key_Light }" in drop  # a declared light used in a union still parses
    assert drop.count("\n") == keep.count("\n")


def test_finish_and_media_get_emission_zero(tmp_path):
    _, _, text = rewritten_text(tmp_path, "emission/glow.pov")
    assert "finish { emission 2 diffuse 0  emission 0 }" in text  # literal: no directive
    _, _, lamps = rewritten_text(tmp_path, "emission/glow.pov", layer="lamps")
    assert "finish { emission 2 diffuse 0 }" in lamps  # the lamps layer glows as written
    _, _, drop = rewritten_text(tmp_path, "fog/foggy.pov", "drop")
    assert "emission 0.2  emission 0 }" in drop
    # fog: black (no glow), still attenuates
    assert "color rgb <0.6, 0.6, 0.7>  color rgbft <0, 0, 0, 0, 0> }" in drop
    _, _, constant = rewritten_text(tmp_path, "fog/foggy.pov", layer="constant")
    assert "emission 0.2 }" in constant and "color rgb <0.6, 0.6, 0.7> }" in constant


def test_prologue_and_epilogue(tmp_path):
    _, _, text = rewritten_text(tmp_path, "basic/room.pov")
    second = text.splitlines()[1]
    assert second.startswith("#version 3.7; global_settings { assumed_gamma 1 }")
    assert "/* povsky: assumed_gamma 1.0 */" in text
    assert text.rstrip().endswith("global_settings { ambient_light 0 }")
    _, _, lamps = rewritten_text(tmp_path, "basic/room.pov", layer="lamps")
    assert "ambient_light" not in lamps  # the lamps layer keeps the scene's ambient
    _, _, legacy = rewritten_text(tmp_path, "noversion/noversion.pov")
    assert legacy.startswith("#version 3.62; global_settings { assumed_gamma 1 }")


def test_include_paths_are_rewritten_only_when_needed(tmp_path):
    a, rw, text = rewritten_text(tmp_path, "ext/scene.pov")
    assert '#include "povsky_ext/0/common.inc"' in text
    assert '#include "povsky_ext/1/libthing.inc"' in text
    assert (rw.out_dir / "povsky_ext/0/common.inc").is_file()
    assert rw.library_paths == (a.scene_dir, LIB.resolve())
    _, rw2, text2 = rewritten_text(tmp_path / "b", "includes/main.pov")
    assert '#include "inc/lamps.inc"' in text2
    assert sorted(p.relative_to(rw2.out_dir).as_posix() for p in rw2.files) == [
        "inc/deeper/shades.inc", "inc/lamps.inc", "main.pov"]


@pytest.mark.povray
@needs_povray
def test_rewritten_main_renders_standalone_and_with_awkward_ends(tmp_path):
    scene = tmp_path / "src/s.pov"
    scene.parent.mkdir()
    scene.write_bytes(b"\xef\xbb\xbf#version 3.7;\ncamera { location -4 look_at 0 }\n"
                      b"light_source { <2, 4, -3> rgb 1 }\nsphere { 0, 1 pigment { rgb 1 } }\n"
                      b"// ends in a comment without a newline")
    rw = rewrite(analyze(scene), tmp_path / "out", "keep", layer="lamps")
    img, log = run_povray(Job(rw.out_dir, rw.main, tmp_path / "o.exr", []))
    assert img is not None, log[-2000:]
    assert img.max() > 0.3  # the lamps layer's copy renders on its own, lit


@pytest.mark.povray
@needs_povray
def test_appended_emission_zero_overrides_and_ambient_is_measured(tmp_path):
    """The measurements the rewrite relies on (item 5 of the issue)."""
    def scene(version: str, finish: str, extra: str = "") -> str:
        return (f"{version}\nglobal_settings {{ assumed_gamma 1 radiosity {{ count 12 }} "
                f"{extra} }}\ncamera {{ location <0, 1, -4> look_at <0, 0.5, 0> }}\n"
                f"background {{ rgb 0 }}\nsphere {{ <0, 0.7, 0>, 0.7 pigment {{ rgb 1 }} "
                f"finish {{ {finish} }} }}\n")

    cases = {
        "emission override": scene("#version 3.7;", "emission 2 emission 0"),
        "3.7 ambient": scene("#version 3.7;", "ambient 0.5"),
        "3.6 ambient": scene("#version 3.6;", "ambient 0.5"),
        "3.6 ambient + emission 0": scene("#version 3.6;", "ambient 0.5 emission 0"),
        "3.6 ambient_light 0": scene("#version 3.6;", "ambient 0.5", "ambient_light 0"),
        "no version default ambient": scene("", ""),
    }
    jobs = []
    for n, text in enumerate(cases.values()):
        (tmp_path / f"m{n}.pov").write_text(text)
        jobs.append(Job(tmp_path, tmp_path / f"m{n}.pov", tmp_path / f"m{n}.exr", []))
    with ThreadPoolExecutor(max_workers=8) as pool:
        results = list(pool.map(run_povray, jobs))
    means = {name: img.mean() for name, (img, _) in zip(cases, results, strict=True)}
    assert means["emission override"] == 0.0
    assert means["3.7 ambient"] == 0.0  # ignored under radiosity
    assert means["3.6 ambient"] > 0.02  # legacy: lights the scene
    assert means["3.6 ambient + emission 0"] > 0.02  # emission 0 does not stop it
    assert means["3.6 ambient_light 0"] == 0.0
    assert means["no version default ambient"] > 0.005  # default ambient 0.1, 3.62 mode


# --- safety and errors -----------------------------------------------------------------------


def test_refuses_to_overwrite_the_scene(tmp_path):
    src = tmp_path / "scene"
    shutil.copytree(SCENES / "basic", src)
    before = tree_hashes(src)
    with pytest.raises(PovskyError, match="refusing to write"):
        rewrite(analyze(src / "room.pov"), src, "keep")
    assert tree_hashes(src) == before


def test_scene_changed_after_analysis(tmp_path):
    src = tmp_path / "scene"
    shutil.copytree(SCENES / "basic", src)
    a = analyze(src / "room.pov")
    (src / "room.pov").write_text("// edited\n")
    with pytest.raises(PovskyError, match="changed since it was analysed"):
        rewrite(a, tmp_path / "out", "keep")


def test_bad_lights_value():
    with pytest.raises(PovskyError, match="--lights"):
        plan(analyze(SCENES / "basic/room.pov"), "maybe")  # type: ignore[arg-type]


@pytest.mark.parametrize("scene", FAILING)
def test_failing_corpus_scenes_fail_clearly(scene):
    with pytest.raises(PovskyError, match=r"\.pov:\d+: "):
        analyze(SCENES / scene)


def test_apply_drops_edits_inside_replaced_spans():
    data = b"0123456789"
    edits = [_Edit(2, 8, "X"), _Edit(4, 4, "inner"), _Edit(8, 8, "after"), _Edit(0, 0, "A",
                                                                              order=-1)]
    assert _apply(data, edits) == b"A01Xafter89"


# --- inspect ---------------------------------------------------------------------------------


def test_inspection_text():
    a = analyze(SCENES / "includes/main.pov")
    text = format_inspection(a, "keep")
    assert "Up axis: +y <0, 1, 0>, default +y" in text
    assert "inc/lamps.inc:4" in text and "remove sky_sphere" in text
    assert "inc/deeper/shades.inc:3" in text and "remove radiosity" in text
    assert "light_source replaced by a black light in the sky renders" in text
    assert "Standard includes, used as they are: colors.inc" in text
    z = format_inspection(analyze(SCENES / "zup/zup.pov"), "drop")
    assert "Up axis: +z <0, 0, 1>, camera sky at zup.pov:5" in z
    assert "black light (lights=drop)" in z and "dropped (--lights drop)" in z
    fog = format_inspection(analyze(SCENES / "fog/foggy.pov"), "keep")
    assert "its glow is rendered once, as the constant layer" in fog
    assert "fog: colour black in the sky renders" in fog


def test_inspection_json_matches_the_rewrite(tmp_path):
    a = analyze(SCENES / "conditional/sky_in_if.pov")
    data = inspection_json(a, "keep")
    json.dumps(data)
    assert data["up"] == [0.0, 1.0, 0.0] and data["has_lamps"] is True
    removed = [(c["file"], c["line"]) for c in data["changes"] if c["text"].startswith(
        "remove sky_sphere")]
    assert removed == [("sky_in_if.pov", 7), ("sky_in_if.pov", 12)]
    rw = rewrite(a, tmp_path, "keep")
    assert [(c.file.name, c.line) for c in rw.changes if c.text == "remove sky_sphere"] == removed
