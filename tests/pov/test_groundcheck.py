"""Does the scene have a ground of its own (``povsky.pov.groundcheck``, said by inspect)?"""

from __future__ import annotations

from pathlib import Path

import pytest

from povsky.pov.groundcheck import find_ground
from povsky.pov.inspect_report import format_inspection, inspection_json
from povsky.pov.scene import analyze

CAMERA = "camera { location <0, 1.7, -4> look_at <0, 1, 0> }\n"
NONE = ("none: povsky daylight adds a ground glow of reflectance 0.2 below the horizon "
        "(--ground-reflectance)")


def _ground(tmp_path: Path, body: str, camera: str = CAMERA):
    scene = tmp_path / "s.pov"
    scene.write_text("#version 3.7;\n" + camera + body)
    return find_ground(analyze(scene))


@pytest.mark.parametrize("body, line", [
    ("plane { y, 0 pigment { rgb 0.3 } }\n", 3),
    ("plane { y, 5 }\nplane { y, -1 }\n", 4),  # the first one below the camera
    ("#declare G = box { <-1, -1, -1>, <1, 0, 1> }\nobject { G scale <1000, 1, 1000> }\n", 4),
    ("disc { <0, 0, 0>, y, 500 }\n", 3),
    ("union { plane { y, 0 } sphere { 0, 1 } translate 0.5*y }\n", 3),
    ('height_field { png "t.png" translate <-0.5, -1, -0.5> scale <2000, 1, 2000> }\n', 3),
])
def test_a_ground_of_its_own(tmp_path, body, line):
    g = _ground(tmp_path, body)
    assert g.found and g.where == f"s.pov:{line}"
    assert g.line().startswith(f"the {g.shape.split()[0]} at s.pov:{line} (")
    assert g.line().endswith("povsky daylight adds no ground glow")


@pytest.mark.parametrize("body", [
    "",
    "plane { y, 2 }\n",  # above the camera: a ceiling
    "plane { x, 0 }\n",  # a wall
    "box { <-3, -0.1, -5>, <3, 0, 5> }\n",  # a room's floor slab: windows look past it
    "disc { <0, 0, 0>, y, 10 }\n",  # too small
    "plane { y, 0 translate Height*y }\n",  # not a literal
    "difference { plane { y, 0 } sphere { 0, 1 } }\n",
    'height_field { png "t.png" translate <-0.5, 0, -0.5> scale <2000, 2, 2000> }\n',  # hills
    'height_field { png "t.png" translate <-0.5, -1, -0.5> scale <20, 1, 20> }\n',  # small
    '#declare T = height_field { png "t.png" scale <9000, 1, 9000> translate -y }\n',
])
def test_no_ground_of_its_own(tmp_path, body):
    g = _ground(tmp_path, "#declare Height = 1;\n" + body)
    assert not g.found
    assert g.line() == NONE


def test_a_plane_facing_down_is_a_ground_too(tmp_path):
    """Either side of a surface hides the ground.  (Alone, such a plane makes the analysis
    take -y as up, overruling the camera's default +y: the up axis is given here.)"""
    scene = tmp_path / "s.pov"
    scene.write_text("#version 3.7;\n" + CAMERA + "plane { <0, -1, 0>, 0.2 }\n")
    g = find_ground(analyze(scene), up=(0.0, 1.0, 0.0))
    assert g.where == "s.pov:3" and "1.9 below the camera" in g.why


def test_a_z_up_scene_and_a_rotated_plane(tmp_path):
    g = _ground(tmp_path, "plane { z, 10 }\nplane { y, 0.5 rotate 90*x }\n",
                camera="camera { location <0, -4, 1.7> look_at <0, 0, 1> sky z }\n")
    assert g.where == "s.pov:4" and "1.2 below the camera at <0, -4, 1.7>" in g.why


def test_inspect_says_the_ground(tmp_path):
    scene = tmp_path / "s.pov"
    scene.write_text("#version 3.7;\n" + CAMERA + "box { <-3, -0.1, -5>, <3, 0, 5> }\n")
    analysis = analyze(scene)
    assert f"Ground: {NONE}\n" in format_inspection(analysis, "keep")
    assert inspection_json(analysis, "keep")["ground"]["found"] is False
    scene.write_text("#version 3.7;\n" + CAMERA + "plane { y, 0 }\n")
    text = format_inspection(analyze(scene), "keep")
    assert "Ground: the plane at s.pov:3 (plane <0, 1, 0>, 0; 1.7 below the camera at " in text


def test_the_bundled_scenes_have_their_own_ground():
    root = Path(__file__).resolve().parents[2] / "scenes"
    for name in ("interior.pov", "outdoor.pov"):
        assert find_ground(analyze(root / name)).found, name
