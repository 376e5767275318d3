"""The scene's up axis: --up, then the ground plane's normal, then the camera's sky.  A top
view (camera straight down, ``sky <0,0,1>`` in a y-up scene) must not make +z up."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from povsky.cli import main
from povsky.pov.scene import analyze, content_warnings

TOP = """#version 3.7;
camera { location <0, 10, 0> look_at <0, 0, 0> sky <0, 0, 1> angle 40 }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 } }
"""
SIDE = TOP.replace("location <0, 10, 0>", "location <0, 10, -10>").replace("sky <0, 0, 1>",
                                                                           "sky <0, 1, 0>")


def _scene(tmp_path: Path, text: str, name: str = "s.pov") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_top_view_takes_the_ground_normal_over_the_camera_sky(tmp_path):
    a = analyze(_scene(tmp_path, TOP))
    assert a.up == pytest.approx((0.0, 1.0, 0.0))
    assert "ground plane at s.pov:3" in a.up_source and "overruled" in a.up_source
    notes = content_warnings(a)
    assert len(notes) == 1 and "is overruled" in notes[0] and "--up" in notes[0]
    assert content_warnings(a, up_given=True) == []


@pytest.mark.parametrize("text, up", [
    ("camera { location <0,-4,1> look_at 0 sky z }\nplane { z, 0 }", (0, 0, 1)),
    ("camera { location <0,4,-4> look_at 0 }\nplane { y, -1 }", (0, 1, 0)),
    ("camera { location <0,0,9> look_at 0 }\nplane { z, 0 }", (0, 0, 1)),  # default sky y
])
def test_the_ground_decides_and_agreeing_evidence_says_nothing(tmp_path, text, up):
    a = analyze(_scene(tmp_path, text))
    assert a.up == pytest.approx(up)
    assert all("ambiguous" not in w for w in a.warnings)


def test_ground_planes_along_several_axes_leave_the_camera_sky(tmp_path):
    a = analyze(_scene(tmp_path, "camera { location <0,4,-4> look_at 0 sky z }\n"
                                 "plane { y, 0 }\nplane { x, 5 }"))
    assert a.up == pytest.approx((0, 0, 1))
    assert "several axes" in a.up_source


def test_a_camera_looking_along_its_sky_without_ground_is_ambiguous(tmp_path):
    a = analyze(_scene(tmp_path, "camera { location <0,10,0> look_at 0 sky y }\n"
                                 "sphere { 0, 1 }"))
    assert a.up == pytest.approx((0, 1, 0))
    notes = content_warnings(a)
    assert len(notes) == 1 and "ambiguous" in notes[0] and "--up" in notes[0]


def test_inspect_says_which_axis_and_why_and_takes_up(tmp_path):
    scene = _scene(tmp_path, TOP)
    out = CliRunner().invoke(main, ["inspect", str(scene)], catch_exceptions=False)
    assert out.exit_code == 0, out.output
    line = next(x for x in out.output.splitlines() if x.startswith("Up axis:"))
    assert line.startswith("Up axis: +y") and "ground plane" in line
    out = CliRunner().invoke(main, ["inspect", str(scene), "--up", "+z"],
                             catch_exceptions=False)
    assert out.exit_code == 0, out.output
    assert "Up axis: +z <0, 0, 1>, given (--up)" in out.output
    assert "overruled" not in out.output
    bad = CliRunner().invoke(main, ["inspect", str(scene), "--up", "sideways"])
    assert bad.exit_code == 2 and bad.stderr.startswith("povsky: error: --up:")
    assert "Traceback" not in bad.output


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_a_top_view_lights_the_ground_as_a_side_view_does(tmp_path):
    """The white ground under the same sky seen from above (sky <0,0,1>) and from the side
    (sky y): the same luminance (up +z gave 36 % of it)."""
    from povsky import api
    from povsky.images import read_exr

    lum = {}
    for name, text in (("top", TOP), ("side", SIDE)):
        out = tmp_path / f"{name}.exr"
        api.render(_scene(tmp_path, text, f"{name}.pov"), sun="180,40", output=out,
                   size="48x36")
        img = read_exr(out)
        lum[name] = float(img[18:36].mean() if name == "side" else img.mean())
    assert lum["top"] == pytest.approx(lum["side"], rel=0.03)
    assert np.isfinite(lum["top"]) and lum["top"] > 0
