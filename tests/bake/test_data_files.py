"""Data files resolve as POV-Ray resolves them, from the copy in the bake directory.

Real povray, tiny renders.  ``image_map``, ``bump_map``, ``height_field`` and ``#fopen`` /
``#read`` files named relative to the scene's folder (also in subfolders and ``..``) or found
on a ``-L`` path are read by the bake's renders (which run in the bake directory's ``sdl/``);
a file POV-Ray itself cannot find is reported as the user's error, naming the scene's line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from povsky.bake.bakedir import load_bake
from povsky.bake.context import BakeOptions
from povsky.bake.execute import bake
from povsky.errors import PovskyError
from povsky.pov.quality import get_quality

pytestmark = pytest.mark.povray
PPM = "P3\n2 2\n255\n255 0 0 0 255 0 0 0 255 255 255 255\n"
PGM = "P2\n4 4\n255\n0 64 128 255\n64 128 255 128\n128 255 128 64\n255 128 64 0\n"

SCENE = """#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 2, -4> look_at <0, 0.3, 0> }
#fopen Data "data/heights.txt" read
#read (Data, H)
#fclose Data
plane { y, 0 pigment { image_map { ppm "maps/floor.ppm" } rotate x*90 scale 2 }
        normal { bump_map { pgm "../shared/bumps.pgm" } rotate x*90 } }
height_field { pgm "terrain.pgm" smooth translate <-0.5, 0, -0.5> scale <2, H, 2>
               pigment { rgb 0.8 } }
sphere { <1, 0.4, 0>, 0.4 pigment { image_map { ppm "libtex.ppm" } } }
"""


def _write(root: Path) -> tuple[Path, Path]:
    scene_dir, lib = root / "scene", root / "lib"
    for folder in (scene_dir / "maps", scene_dir / "data", root / "shared", lib):
        folder.mkdir(parents=True, exist_ok=True)
    (scene_dir / "maps" / "floor.ppm").write_text(PPM)
    (root / "shared" / "bumps.pgm").write_text(PGM)
    (scene_dir / "terrain.pgm").write_text(PGM)
    (scene_dir / "data" / "heights.txt").write_text("0.5,\n")
    (lib / "libtex.ppm").write_text(PPM)
    scene = scene_dir / "scene.pov"
    scene.write_text(SCENE)
    return scene, lib


def _options(out: Path, lib: Path) -> BakeOptions:
    return BakeOptions(size=(24, 18), quality=get_quality("draft"), order=1, out=out,
                       quiet=True, library_paths=(lib,))


def test_data_files_resolve_from_the_scene_folder_and_library_paths(tmp_path):
    scene, lib = _write(tmp_path)
    bake(scene, _options(tmp_path / "bake", lib))
    baked = load_bake(tmp_path / "bake")
    assert np.all(np.isfinite(baked.load_basis())) and baked.load_basis().max() > 0
    # the data really reach the renders: another height file changes the images
    (scene.parent / "data" / "heights.txt").write_text("1.5,\n")
    bake(scene, _options(tmp_path / "bake2", lib))
    other = load_bake(tmp_path / "bake2").load_basis()
    assert not np.array_equal(other, baked.load_basis())


@pytest.mark.parametrize("missing, what", [
    ("maps/floor.ppm", "floor.ppm"), ("terrain.pgm", "terrain.pgm"),
    ("data/heights.txt", "heights.txt")])
def test_a_data_file_povray_cannot_find_is_the_users_error(tmp_path, missing, what):
    scene, lib = _write(tmp_path)
    (scene.parent / missing).unlink()
    with pytest.raises(PovskyError) as exc:
        bake(scene, _options(tmp_path / "bake", lib))
    message = str(exc.value)
    assert str(scene) in message and what in message, message
    assert "does not parse in POV-Ray itself" in message
    assert "sdl/" not in message.splitlines()[0]
