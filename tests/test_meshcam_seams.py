"""A scene that only shows a glowing Screen_Plane (screen.inc) in front of the camera, like
POV-Ray's mesh_camera/baking_repair_seams.pov, is refused at the Screen_Plane's file:line
after the small sky-visibility probe, before any full-size render."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from povsky.bake.context import BakeOptions
from povsky.bake.execute import bake
from povsky.errors import PovskyError
from povsky.pov.quality import get_quality
from povsky.pov.scene import analyze

SCENE = Path(__file__).resolve().parent / "scenes" / "meshcam_seams" / "_seams.pov"
LINE = next(n for n, row in enumerate(SCENE.read_text().splitlines(), 1)
            if row.startswith("object { Screen_Plane"))


def test_the_analysis_names_the_screen_plane_call() -> None:
    found = analyze(SCENE).of_kind("screen")
    assert [(f.file.name, f.line) for f in found] == [(SCENE.name, LINE)]
    assert "Screen_Plane" in found[0].text


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_glowing_screen_plane_is_refused_at_its_line(tmp_path: Path) -> None:
    options = BakeOptions(size=(48, 36), quality=get_quality("draft"), order=1,
                          out=tmp_path / "bake", quiet=True)
    with pytest.raises(PovskyError) as info:
        bake(SCENE, options)
    message = str(info.value)
    assert "\n" not in message
    assert f"{SCENE.name}:{LINE}: " in message
    assert "Screen_Plane" in message and "Nothing was rendered at full size" in message
    records = [json.loads(p.read_text()) for p in (tmp_path / "bake" / "images").glob("*.json")]
    assert records and all(r["size"] != [48, 36] for r in records)  # only the small probe
