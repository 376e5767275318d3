"""The ground glow: a sky term of radiance ``weight`` below the horizon (issue 31).

Plain data (the term's radiance, bound and canonical dict, the SDL it writes) and real
POV-Ray renders (tiny): rays of a ``mesh_camera`` read the sky where they leave it, so a ray
pointing down reads the ground's ``weight``, a ray up the sky, and a vertical sensor's
cosine-weighted hemisphere (N = 4096 rays, ``E = pi * mean``) under a uniform sky of luminance
L plus the glow of a ground of reflectance rho (``rho E_h / pi = rho L``) gives
``(pi / 2)(1 + rho) L`` (1.885 L at rho = 0.2, Radiance's default).
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from povsky.daylight.frames import SceneFrame
from povsky.pov.lights import (
    direct_light,
    ground_light,
    ground_term,
    overcast_light,
    with_ground,
)
from povsky.pov.quality import get_quality
from povsky.pov.skysdl import light_include_sdl, sky_sphere_sdl
from povsky.sky.models import parse_sky_model

FRAME = SceneFrame.make(np.array([0.0, 1.0, 0.0]))  # POV-Ray's usual +y up
UNIFORM = parse_sky_model("cie:5")
#: the sky's luminance in the renders (kcd/m^2); 2.5 * 0.2 = 0.5 is exact in half floats
L = 2.5


def _uniform(ground: float = 0.0):
    """A uniform sky of luminance L (CIE 5 at clear scale L: gradation and indicatrix 1)."""
    return direct_light(UNIFORM, None, (0.0, 0.0, 1.0), L, 0.0, ground=ground)


# -- plain data ---------------------------------------------------------------------------

def test_the_ground_term_is_its_weight_below_the_horizon_and_zero_above():
    u = np.array([[0.0, 0.0, -1.0], [0.6, 0.0, -0.8], [0.0, 0.6, 0.8], [0.0, 0.0, 1.0]])
    term = ground_term(0.75)
    assert term.evaluate(u).tolist() == [0.75, 0.75, 0.0, 0.0]
    assert term.bound() == 0.75
    light = ground_light()
    assert light.kind == "ground" and light.radiosity and light.sun is None
    assert light.to_dict() == {"kind": "ground", "lamps": False, "terms": [
        {"weight": 1.0, "shape": "ground", "coefficients": [], "direction": None,
         "gradation": None}]}


def test_a_ground_term_refuses_a_negative_or_infinite_radiance():
    for bad in (-0.1, math.inf, math.nan):
        with pytest.raises(ValueError, match="ground glow"):
            ground_term(bad)


def test_a_direct_light_without_ground_keeps_its_key_and_sdl():
    plain = _uniform()
    assert _uniform(ground=0.0).to_dict() == plain.to_dict()
    assert with_ground(plain, 0.0) is plain
    sdl = sky_sphere_sdl(plain, FRAME)
    assert "select(povsky_up(x, y, z), 0, 0," in sdl


def test_a_direct_light_with_ground_adds_one_term_and_bounds_both_halves():
    glow = _uniform(ground=0.5)
    assert glow.to_dict()["terms"][:-1] == _uniform().to_dict()["terms"]
    assert glow.to_dict()["terms"][-1]["shape"] == "ground"
    assert glow.bound() == pytest.approx(L + 0.5)
    sdl = sky_sphere_sdl(glow, FRAME)
    assert "select(povsky_up(x, y, z), 0.5, 0," in sdl
    # the function is divided by the bound of both halves: never above 1, never wrapped
    assert f"/ {1.0001 * (L + 0.5)!r}" in sdl


def test_the_ground_goes_below_the_horizon_of_a_coloured_sky_too():
    sky = parse_sky_model("cie:12")
    sun = (0.0, 0.6, 0.8)
    light = direct_light(sky, None, sun, 1.0, 0.3, sky_colour=3.0, ground=0.4)
    sdl = sky_sphere_sdl(light, FRAME)
    grey = sdl[sdl.index("#declare povsky_grey"):]
    clear = sdl[sdl.index("#declare povsky_clear"):sdl.index("#declare povsky_grey")]
    assert "select(povsky_up(x, y, z), 0.4, 0," in grey
    assert "select(povsky_up(x, y, z), 0, 0," in clear


def test_a_ground_only_light_has_a_sky_function():
    sdl = sky_sphere_sdl(ground_light(), FRAME)
    assert "select(povsky_up(x, y, z), 1.0, 0,\n    0\n  )" in sdl


def test_other_lights_keep_a_zero_ground():
    assert "select(povsky_up(x, y, z), 0, 0," in sky_sphere_sdl(overcast_light(), FRAME)


# -- real POV-Ray ------------------------------------------------------------------------

def _render(tmp_path: Path, light, normals: np.ndarray, n_rays: int) -> np.ndarray:
    """(S, n_rays, 3): each sensor's (at the origin, scene ``normals``) cosine-weighted rays
    (:func:`povsky.pov.sensorcam.hemisphere_camera_sdl`) under ``light``, no objects."""
    from povsky.images import read_exr
    from povsky.pov.sensorcam import hemisphere_camera_sdl, hemisphere_size, sensor_rows

    points = np.zeros_like(normals)
    scene = tmp_path / "glow.pov"
    scene.write_text("#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
                     + hemisphere_camera_sdl(points, normals, n_rays) + "\n"
                     + light_include_sdl(light, FRAME, get_quality("draft"), "test") + "\n")
    out = tmp_path / "glow.exr"
    width, height = hemisphere_size(len(normals), n_rays)
    subprocess.run(["povray", "-D", f"+I{scene}", f"+O{out}", "+FE", f"+W{width}",
                    f"+H{height}", "-A", "Work_Threads=1", "-GA"], check=True,
                   capture_output=True, timeout=120, cwd=tmp_path)
    return sensor_rows(np.asarray(read_exr(out), dtype=np.float64))


def _scene_normals(math_normals) -> np.ndarray:
    return FRAME.to_scene(np.asarray(math_normals, dtype=float))


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_rays_down_read_the_ground_weight_and_rays_up_the_sky(tmp_path):
    from povsky.sensors.rays import hemisphere_rays

    sky = parse_sky_model("cie:12")
    light = direct_light(sky, None, (0.0, 0.6, 0.8), 1.5, 0.25, ground=0.375)
    math_normals = np.array([[0, 0, -1.0], [0, 0, 1.0]])  # a sensor facing down, one up
    img = _render(tmp_path, light, _scene_normals(math_normals), 64)
    assert np.allclose(img, img.mean(axis=2, keepdims=True), rtol=1e-6)  # grey
    assert np.abs(img[0] - 0.375).max() <= 0.375 * 5e-4  # every ray down: the ground
    up_rays = FRAME.to_math(hemisphere_rays(_scene_normals(math_normals[1:]), 64)[0])
    expected = sum(t.evaluate(up_rays) for t in light.terms)
    assert img[1, :, 1] == pytest.approx(expected, rel=1e-3)  # every ray up: the sky


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_the_ground_layer_is_one_below_and_black_above(tmp_path):
    img = _render(tmp_path, ground_light(), _scene_normals([[0, 0, -1.0], [0, 0, 1.0]]), 64)
    assert np.abs(img[0] - 1.0).max() <= 5e-4
    assert np.abs(img[1]).max() == 0.0


@pytest.mark.povray
@pytest.mark.timeout(180)
@pytest.mark.parametrize("rho", [0.0, 0.2])
def test_a_vertical_sensor_receives_half_the_sky_and_the_ground_glow(tmp_path, rho):
    """E = (pi/2)(1 + rho) L under a uniform sky of luminance L (E_h = pi L) and its ground
    glow rho E_h / pi = rho L; 1.885 L at Radiance's default rho = 0.2 (issue 31)."""
    normals = _scene_normals([[1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]])  # east, south, up
    img = _render(tmp_path, _uniform(ground=rho * L), normals, 4096)
    e = math.pi * img.mean(axis=(1, 2))
    vertical = 0.5 * math.pi * (1.0 + rho) * L
    assert e[0] == pytest.approx(vertical, rel=5e-3)
    assert e[1] == pytest.approx(vertical, rel=5e-3)
    assert e[2] == pytest.approx(math.pi * L, rel=5e-3)  # horizontal: the sky alone
    if rho == 0.2:
        assert e[0] / L == pytest.approx(1.885, abs=0.005)
