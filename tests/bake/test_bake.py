"""The bake pipeline with the real povray: linearity, determinism, incremental, errors."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from filelock import FileLock
from records import finished_records
from synthetic import OPEN_SCENE

from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import bake
from povsky.daylight.frames import compass_to_math
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.sky.weights import image_weights

pytestmark = pytest.mark.povray

REPO = Path(__file__).resolve().parents[2]
TINY = (48, 36)



def tiny_options(tmp: Path, **changes) -> BakeOptions:
    base = dict(size=TINY, quality=get_quality("draft"), out=tmp / "bake", quiet=True)
    base.update(changes)
    return BakeOptions(**base)


@pytest.fixture
def open_scene(tmp_path: Path) -> Path:
    scene = tmp_path / "open.pov"
    scene.write_text(OPEN_SCENE)
    return scene


def rel_rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


def composite(result, weights: np.ndarray) -> np.ndarray:
    stack = np.stack([read_exr(result.directory / im["file"]) for im in result.manifest["images"]])
    return np.tensordot(weights, stack, axes=1)


@pytest.fixture(scope="module")
def interior_bake(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("interior")
    options = tiny_options(tmp)
    return bake(REPO / "scenes" / "interior.pov", options), options


def _spec(result):
    from povsky.bake.bakedir import load_bake

    return load_bake(result.directory).spec


def test_composite_equals_direct_render_of_polynomial_sky(interior_bake):
    """Linearity: weighted basis images == a direct render of the poly:2 sky (<= 1e-3)."""
    result, options = interior_bake
    spec = _spec(result)
    rng = np.random.default_rng(7)
    errors = []
    for _ in range(5):
        azimuth, elevation = rng.uniform(0, 360), rng.uniform(5, 85)
        sun = compass_to_math(azimuth, elevation)[None]
        weights = image_weights(spec, sun, np.ones(1))[0]
        light = direct_sky_light(options, "poly:2", (azimuth, elevation), 1.0)
        path, _ = render_light(REPO / "scenes" / "interior.pov", options, light)
        errors.append(rel_rms(composite(result, weights), read_exr(path)))
    assert max(errors) <= 1e-3, errors


def test_bake_is_deterministic_and_incremental(open_scene, tmp_path):
    first = bake(open_scene, tiny_options(tmp_path, out=tmp_path / "a"))
    second = bake(open_scene, tiny_options(tmp_path, out=tmp_path / "b"))
    # Pixels are bit-identical (the EXR header's DateTime is not, so compare pixel hashes).
    hashes_a = [im["pixel_sha256"] for im in first.manifest["images"]]
    assert hashes_a == [im["pixel_sha256"] for im in second.manifest["images"]]
    for a, b in zip(first.manifest["images"], second.manifest["images"], strict=True):
        assert np.array_equal(read_exr(first.directory / a["file"]),
                              read_exr(second.directory / b["file"]))
    # the sky-visibility probe + 9 sky lights + overcast + the escape pass's 2; no lamps
    assert first.timings["rendered"] == 13
    assert first.manifest["escape"]["direction"]["pixel_sha256"] == \
        second.manifest["escape"]["direction"]["pixel_sha256"]
    again = bake(open_scene, tiny_options(tmp_path, out=tmp_path / "a"))
    assert again.timings["rendered"] == 0 and again.timings["reused"] == 13
    bigger = bake(open_scene, tiny_options(tmp_path, out=tmp_path / "a", size=(40, 30)))
    # every image again at the new size; the tiny probe may be the same as before
    assert bigger.timings["rendered"] >= 12
    assert bigger.timings["rendered"] + bigger.timings["reused"] == 13


def test_truncated_or_missing_image_is_rendered_again(open_scene, tmp_path):
    options = tiny_options(tmp_path)
    result = bake(open_scene, options)
    images = result.manifest["images"]
    truncated = result.directory / images[3]["file"]
    truncated.write_bytes(truncated.read_bytes()[:200])
    (result.directory / images[5]["file"]).unlink()
    again = bake(open_scene, options)
    assert again.timings["rendered"] == 2
    assert [im["pixel_sha256"] for im in again.manifest["images"]] == [
        im["pixel_sha256"] for im in images]


def test_manifest_points_only_at_complete_images(open_scene, tmp_path):
    result = bake(open_scene, tiny_options(tmp_path))
    manifest = json.loads((result.directory / "manifest.json").read_text())
    assert manifest["complete"] is True
    for image in manifest["images"]:
        assert read_exr(result.directory / image["file"]).shape == (TINY[1], TINY[0], 3)
    assert not list(result.directory.glob("images/*.partial.exr"))


def test_a_lock_this_thread_holds_otherwise_fails_clearly(open_scene, tmp_path):
    """A bake waits for another process's lock (tests/bake/test_integrity.py); one this very
    thread holds through another lock object would be waited on forever: a clear error."""
    options = tiny_options(tmp_path)
    (tmp_path / "bake").mkdir()
    with FileLock(str(tmp_path / "bake" / "lock")), \
            pytest.raises(PovskyError, match="already holds the bake's lock"):
        bake(open_scene, options)


def test_user_scene_is_never_modified(open_scene, tmp_path):
    before = open_scene.read_bytes()
    bake(open_scene, tiny_options(tmp_path))
    assert open_scene.read_bytes() == before


def test_parse_error_names_file_and_line(tmp_path):
    scene = tmp_path / "broken.pov"
    scene.write_text(OPEN_SCENE + "sphere { <0,0,0>, 1 pigment { rgb nonsense_id } }\n")
    with pytest.raises(PovskyError) as info:
        bake(scene, tiny_options(tmp_path))
    assert "broken.pov:9" in str(info.value)


def test_missing_povray_says_how_to_install(open_scene, tmp_path, monkeypatch):
    monkeypatch.setenv("POVSKY_POVRAY", str(tmp_path / "no-povray-here"))
    with pytest.raises(PovskyError, match="apt-get install povray"):
        bake(open_scene, tiny_options(tmp_path))


def test_ctrl_c_stops_children_and_keeps_finished_images(open_scene, tmp_path):
    out = tmp_path / "bake"
    cmd = [sys.executable, "-m", "povsky.cli", "bake", str(open_scene), "--size", "240x180",
           "--jobs", "1", "--out", str(out), "--quiet", "--radiosity", "count=80"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and len(finished_records(out)) < 1:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    finished = finished_records(out)
    assert len(finished) >= 1
    assert not (out / "manifest.json").exists()
    time.sleep(0.2)
    leftover = []  # povray runs inside the bake's sdl/ with relative names: find it by cwd
    for proc_dir in Path("/proc").glob("[0-9]*"):
        try:
            if Path(os.readlink(proc_dir / "cwd")).is_relative_to(out):
                leftover.append(proc_dir.name)
        except OSError:
            continue
    assert leftover == [], "povray children still running"
    resumed = subprocess.run(cmd, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    reused = re.search(r"(\d+) reused", resumed.stderr)  # + the sky probe, when kept
    assert reused and len(finished) <= int(reused.group(1)) <= len(finished) + 1


COMPASS_SCENE = """#version 3.7;
global_settings {{ assumed_gamma 1.0 }}
camera {{ orthographic location {eye}*5 direction -{eye} up {north}*2.4 right {east}*2.4 }}
sphere {{ <0,0,0>, 1 pigment {{ rgb 1 }} finish {{ diffuse 1 }} }}
"""


@pytest.mark.parametrize("up,north,east,north_option", [
    ("y", "z", "x", None),      # POV-Ray's usual frame: north +z, east +x
    ("y", "x", "-z", "+x"),     # --north +x: east = up x north = -z
    ("z", "y", "-x", None),     # a z-up scene (camera sky z): north +y by default
])
def test_sun_side_of_a_sphere_seen_from_above(tmp_path, up, north, east, north_option):
    """The lit side of a sphere seen from above, north at the top, follows the sun's azimuth.

    The camera is POV-Ray's usual left-handed one ((up x direction) . right > 0), looking
    down, so a map view: north at the top of the image and east on the right.
    """
    axis = {"x": "x", "-x": "-x", "y": "y", "z": "z", "-z": "-z"}
    scene = tmp_path / "compass.pov"
    scene.write_text(COMPASS_SCENE.format(eye=f"{axis[up]}", north=axis[north],
                                          east=axis[east]))
    options = tiny_options(tmp_path, size=(32, 32), north=north_option, up=up)
    for azimuth, (row_sign, col_sign) in {0: (-1, 0), 90: (0, 1), 180: (1, 0),
                                           270: (0, -1)}.items():
        light = direct_sky_light(options, "clear", (azimuth, 10.0), 1.0)
        path, _ = render_light(scene, options, light)
        img = read_exr(path).mean(axis=2)
        rows, cols = np.mgrid[0:32, 0:32] - 15.5
        lit = img > 0.5 * img.max()
        centre_row, centre_col = rows[lit].mean(), cols[lit].mean()
        if row_sign:
            assert np.sign(centre_row) == row_sign and abs(centre_row) > 2 * abs(centre_col)
        else:
            assert np.sign(centre_col) == col_sign and abs(centre_col) > 2 * abs(centre_row)


def test_mirrored_camera_puts_east_on_the_right_of_the_image(tmp_path):
    """A CAD-style right-handed camera (z up, right +x): east is +x, seen on the right."""
    scene = tmp_path / "cad.pov"
    scene.write_text("""#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { orthographic location z*5 direction -z up y*2.4 right x*2.4 }
sphere { <0,0,0>, 1 pigment { rgb 1 } finish { diffuse 1 } }
""")
    from povsky.pov.scene import analyze

    assert analyze(scene).handedness == -1
    options = tiny_options(tmp_path, size=(32, 32), up="z")
    light = direct_sky_light(options, "clear", (90.0, 10.0), 1.0)
    path, _ = render_light(scene, options, light)
    img = read_exr(path).mean(axis=2)
    cols = np.mgrid[0:32, 0:32][1] - 15.5
    assert cols[img > 0.5 * img.max()].mean() > 3


def test_still_exr_equals_direct_render_of_polynomial_sky(interior_bake, tmp_path):
    """`povsky still` (library) for a sun: without the exact sky seen directly the linear
    EXR equals the direct poly:2 render; with it (the default) it moves towards the direct
    render of the exact sky, and in the pixels that see only sky it equals it."""
    from povsky.bake.bakedir import load_bake
    from povsky.compose.outputs import still

    result, options = interior_bake
    bake_dir = load_bake(result.directory)
    out, exact_out = tmp_path / "still.exr", tmp_path / "exact.exr"
    still(bake_dir, compass_to_math(215.0, 38.0), 1.0, out_path=out, exact_sky=False)
    info = still(bake_dir, compass_to_math(215.0, 38.0), 1.0, out_path=exact_out)
    assert info["exact_sky"] and 0 < info["exact_sky_pixels"] < 0.5
    scene = REPO / "scenes" / "interior.pov"
    path, _ = render_light(scene, options, direct_sky_light(options, "poly:2", (215.0, 38.0),
                                                            1.0))
    assert rel_rms(read_exr(out), read_exr(path)) <= 1e-3
    exact_path, _ = render_light(scene, options, direct_sky_light(options, "clear",
                                                                  (215.0, 38.0), 1.0))
    exact, poly_still, exact_still = (read_exr(p) for p in (exact_path, out, exact_out))
    assert rel_rms(exact_still, exact) < 0.5 * rel_rms(poly_still, exact)
    _, throughput = bake_dir.load_escape()
    sky_only = (throughput.min(axis=1) > 0.999).reshape(exact.shape[:2])
    assert sky_only.sum() > 10
    assert rel_rms(exact_still[sky_only], exact[sky_only]) < 5e-3
    assert rel_rms(poly_still[sky_only], exact[sky_only]) > 0.05


@pytest.mark.parametrize("kind", ["clear", "poly:3", "overcast"])
def test_sky_seen_directly_equals_the_model(tmp_path, kind):
    """The SDL sky function, seen through a narrow camera, equals the Python sky model."""
    from povsky.daylight.frames import SceneFrame

    rng = np.random.default_rng(3)
    sun = (rng.uniform(0, 360), 30.0)
    options = tiny_options(tmp_path, size=(4, 4))
    light = direct_sky_light(options, kind, sun, 1.0 if kind != "overcast" else 0.0)
    frame = SceneFrame.make([0, 1, 0])
    for view_az, view_el in [(sun[0], 31.0), (sun[0] + 90, 10.0), (sun[0] + 180, 60.0),
                             (0.0, 89.0)]:
        u = compass_to_math(view_az, view_el)
        look = frame.to_scene(u)
        scene = tmp_path / f"look_{view_az:.0f}_{view_el:.0f}.pov"
        scene.write_text(f"#version 3.7;\nglobal_settings {{ assumed_gamma 1 }}\n"
                         f"camera {{ location 0 look_at <{look[0]},{look[1]},{look[2]}> "
                         f"angle 0.2 }}\n")
        path, _ = render_light(scene, options, light)
        seen = read_exr(path).mean()
        expected = float(sum(term.evaluate(u[None])[0] for term in light.terms))
        assert seen == pytest.approx(expected, rel=2e-3), (view_az, view_el)
