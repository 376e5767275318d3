"""Any path a user has: spaces, quotes, non-ASCII and ``$(…)`` in folder and file names.

Real povray, tiny renders.  POV-Ray's command line and ini parser cannot take such paths, so
povray runs inside the bake's ``sdl/`` folder with relative ASCII names and linked library
folders (:mod:`povsky.pov.safepaths`); errors name the user's file and line, not povsky's copy.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from povsky.pov.safepaths import is_safe, library_links

pytestmark = pytest.mark.povray
SCENES = Path(__file__).resolve().parents[1] / "scenes"
ROOM = (SCENES / "basic" / "room.pov").read_text()
NASTY = ["My Scenes", "it's", "intérieur", "$(touch pwned)", 'say "hi"; ok']


def _povsky(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "povsky.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file() or p.is_symlink()}


@pytest.mark.parametrize("name", NASTY)
def test_bake_and_still_in_a_folder_named(tmp_path, name):
    folder = tmp_path / name / "scènes"
    folder.mkdir(parents=True)
    # a data file beside the scene, found through the scene's folder (Library_Path)
    (folder / "tex.ppm").write_text("P3\n2 2\n255\n255 0 0 0 255 0 0 0 255 255 255 255\n")
    scene = folder / "salle à manger.pov"
    scene.write_text(ROOM.replace("pigment { color White * 0.7 }",
                                  'pigment { image_map { ppm "tex.ppm" } rotate x*90 }'))
    out = tmp_path / f"bäke {name}"
    outside = _files(tmp_path)
    baked = _povsky("bake", str(scene), "--size", "16x12", "--quality", "draft", "--order", "1",
                    "--full", "--out", str(out), "--quiet", cwd=folder)
    assert baked.returncode == 0, baked.stderr
    still = _povsky("still", str(out), "--sun", "180,40", "-o", str(out / "still é.png"))
    assert still.returncode == 0, still.stderr
    assert (out / "still é.png").stat().st_size > 0
    stray = {p for p in _files(tmp_path) - outside if not p.is_relative_to(out)}
    assert stray == set()  # nothing written outside the bake directory
    assert not (folder / "pwned").exists() and not Path("pwned").exists()


def test_an_error_names_the_users_file_and_line(tmp_path):
    folder = tmp_path / "My Scenes" / "intérieur"
    folder.mkdir(parents=True)
    scene = folder / "pièce.pov"
    lines = ROOM.splitlines()
    lines.insert(8, "box { 0, 1 pigment { rgb 1 } } }  // one brace too many")
    scene.write_text("\n".join(lines) + "\n")
    result = _povsky("bake", str(scene), "--size", "16x12", "--quality", "draft", "--order",
                     "1", "--out", str(tmp_path / "b"), "--quiet")
    assert result.returncode != 0
    first = result.stderr.splitlines()[0]
    assert f"{scene}:9:" in first, result.stderr
    assert "render_" not in result.stderr and "sdl/" not in first
    assert "Traceback" not in result.stderr


def test_a_broken_rewrite_is_povskys_fault_not_the_users(tmp_path, monkeypatch):
    """When only povsky's copy fails to parse, the message says so (not the user's error)."""
    from povsky.bake.baker import render_failure
    from povsky.bake.context import BakeOptions, prepare
    from povsky.pov.quality import get_quality
    from povsky.pov.runner import LocalRunner, RenderJob

    scene = tmp_path / "room.pov"
    scene.write_text(ROOM)
    ctx = prepare(scene, BakeOptions(size=(8, 6), quality=get_quality("draft"), order=1,
                                     out=tmp_path / "b", quiet=True))
    ctx.rewritten_main.write_text(ctx.rewritten_main.read_text() + "\nsphere { 0, 1 \n")
    wrapper = ctx.sdl_dir / "broken.pov"
    wrapper.write_text(f'#version 3.7;\n#include "{ctx.rewritten_main.name}"\n')
    ini = ctx.sdl_dir / "broken.ini"
    ini.write_text('Input_File_Name="broken.pov"\nOutput_File_Name="../broken.exr"\n'
                   "Width=8\nHeight=6\nDisplay=off\nOutput_File_Type=E\n")
    job = RenderJob(key="broken", label="test", ini=Path(ini.name), cwd=ctx.sdl_dir,
                    output=ctx.directory / "broken.exr", log=ctx.directory / "broken.log")
    (result,) = list(LocalRunner(1).run([job]))
    assert not result.ok
    message = render_failure(ctx, result)
    assert "povsky bug" in message and "the scene itself does" in message


def test_library_links_only_for_names_povray_cannot_take(tmp_path):
    plain, odd = tmp_path / "plain_dir", tmp_path / "it's é"
    plain.mkdir()
    odd.mkdir()
    names = library_links(tmp_path / "sdl", [plain, odd])
    assert names[0] == str(plain.resolve()) and names[1] == "povsky_lib/1"
    assert os.path.samefile(tmp_path / "sdl" / names[1], odd)
    assert all(is_safe(n) for n in names)
    # a moved folder re-points the link
    odd2 = tmp_path / "ünder"
    odd2.mkdir()
    assert library_links(tmp_path / "sdl", [plain, odd2])[1] == "povsky_lib/1"
    assert os.path.samefile(tmp_path / "sdl" / "povsky_lib" / "1", odd2)


def test_a_scene_that_parses_only_as_the_main_file_bakes(tmp_path):
    """A top-level ``#local`` in a ``#while`` parses in the main file but not when the file
    is #included (as povsky's renders include the copy): the rewrite writes it as
    ``#declare`` (what it means in a main file), so the scene bakes."""
    scene = tmp_path / "loc.pov"
    scene.write_text("#version 3.7;\ncamera { location <0,1,-3> look_at 0 }\n"
                     "#declare i=0; #while(i<2) #local i=i+1; #end\n"
                     "sphere { 0, 1 pigment { rgb 1 } }\n")
    result = _povsky("bake", str(scene), "--size", "16x12", "--order", "1", "--full",
                     "--out", str(tmp_path / "b"), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
