"""A scene's own file I/O and private files (issue 19): every povray povsky starts may write
only inside the bake directory, ``inspect`` names every ``#fopen ... write/append``, a scene
that writes elsewhere is refused before any render, copies keep the source's permission bits,
a scene that does not parse leaves no copy, and a bake's manifest scene is named when it is
run and compared before composing (real POV-Ray, 16x12 draft renders)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from povsky.cli import main
from povsky.pov import confine
from povsky.pov.farm import render_task
from povsky.pov.parsecheck import original_parse_error

pytestmark = pytest.mark.povray
CONFINED = pytest.mark.skipif(not confine.available(),
                              reason="the kernel has no Landlock: povray cannot be confined")
TINY = ["--size", "16x12", "--quality", "draft", "--quiet"]

BODY = """camera { location <0, 1.2, -3> look_at <0, 0.6, 0> angle 70 }
light_source { <2, 4, -3> rgb 1 }
plane { y, 0 pigment { rgb 0.6 } }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb <0.9, 0.3, 0.2> } }
"""


def scene(path: Path, *lines: str) -> Path:
    """A tiny scene with ``lines`` after its header (line 3 on)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\n"
                    + "".join(f"{line}\n" for line in lines) + BODY)
    return path


def povsky(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args], prog_name="povsky")


def errors(result) -> list[str]:
    return [ln for ln in (result.stdout + result.stderr).splitlines()
            if ln.startswith("povsky: error:")]


def files_under(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    """One bake of a scene that writes a bare file name and includes a private file."""
    root = tmp_path_factory.mktemp("scene-io")
    private = root / "private"
    private.mkdir(mode=0o700)
    os.chmod(private, 0o700)
    secret = private / "secret.inc"
    secret.write_text("#declare Secret = 0.5;\n")
    os.chmod(secret, 0o600)
    room = scene(root / "s" / "room.pov", f'#include "{secret}"',
                 '#fopen Log "log.txt" write', '#write (Log, "rendered\\n")', "#fclose Log")
    bake_dir = root / "room.povsky"
    result = povsky("bake", room, "--out", bake_dir, *TINY)
    assert result.exit_code == 0, result.output
    return {"root": root, "scene": room, "bake": bake_dir, "secret": secret}


# -- POV-Ray's own restrictions do nothing; povsky's confinement does ------------------------

def test_povray_conf_restrictions_are_not_enforced_by_povray_itself(tmp_path):
    """The measurement behind povsky.pov.confine: a private HOME whose povray.conf is
    ``restricted`` with one read+write folder does not stop a write elsewhere."""
    home = tmp_path / "home"
    (home / ".povray/3.7").mkdir(parents=True)
    (home / ".povray/3.7/povray.conf").write_text(
        "[File I/O Security]\nrestricted\n[Shellout Security]\nforbidden\n"
        f"[Permitted Paths]\nread* = /usr/share/povray-3.7\nread+write* = {tmp_path / 'run'}\n")
    (tmp_path / "run").mkdir()
    target = tmp_path / "elsewhere.txt"
    scene(tmp_path / "run" / "s.pov", f'#fopen F "{target}" write', '#write (F, "x")',
          "#fclose F")
    subprocess.run(["povray", "+Is.pov", "-D", "+W4", "+H3", "-F"], cwd=tmp_path / "run",
                   env={**os.environ, "HOME": str(home)}, capture_output=True, check=False,
                   timeout=60)
    assert target.exists(), "POV-Ray now enforces povray.conf: update povsky.pov.confine"


@CONFINED
def test_a_confined_povray_writes_only_into_its_folders(tmp_path):
    run = tmp_path / "run"
    outside = tmp_path / "tmp-like"  # stands for /tmp, which the system povray.conf permits
    outside.mkdir()
    scene(run / "s.pov", f'#fopen F concat("{outside}", "/x.txt") append', '#write (F, "x")',
          "#fclose F")
    proc = subprocess.run(["povray", "+Is.pov", "-D", "+W4", "+H3", "-F"], cwd=run,
                          capture_output=True, text=True, check=False, timeout=60,
                          preexec_fn=confine.child_setup([run]))
    assert not (outside / "x.txt").exists()
    assert "Cannot open user file" in proc.stderr
    scene(run / "ok.pov", '#fopen F "x.txt" append', '#write (F, "x")', "#fclose F")
    proc = subprocess.run(["povray", "+Iok.pov", "-D", "+W4", "+H3", "-F"], cwd=run,
                          capture_output=True, text=True, check=False, timeout=60,
                          preexec_fn=confine.child_setup([run]))
    assert "POV-Ray finished" in proc.stderr and (run / "x.txt").read_text() == "x"


@CONFINED
def test_writing_to_tmp_is_refused_although_the_system_conf_permits_it(tmp_path):
    target = Path("/tmp") / f"povsky-test-{os.getpid()}-{tmp_path.name}.txt"
    target.unlink(missing_ok=True)
    room = scene(tmp_path / "s" / "room.pov", f'#declare N = "{target}";',
                 "#fopen F N append", '#write (F, "x")', "#fclose F")
    result = povsky("bake", room, "--out", tmp_path / "b", *TINY)
    try:
        assert result.exit_code != 0
        assert not target.exists()
    finally:
        target.unlink(missing_ok=True)
    (line,) = errors(result)
    assert f"{room}:4:" in line and str(target) in line and "outside the bake" in line


@CONFINED
def test_a_computed_write_outside_fails_the_bake_and_writes_nothing(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    room = scene(tmp_path / "s" / "room.pov",
                 f'#declare Where = concat("{outside}", "/computed.txt");',
                 "#fopen F Where append", '#write (F, "hello\\n")', "#fclose F")
    result = povsky("bake", room, "--out", tmp_path / "b", *TINY)
    assert result.exit_code != 0
    assert not list(outside.iterdir())
    (line,) = errors(result)
    assert f"{room}:4:" in line and "outside the bake directory" in line
    assert "does not parse" not in result.output
    assert "Traceback" not in result.output


@CONFINED
def test_the_parse_check_runs_confined(tmp_path):
    target = tmp_path / "outside.txt"
    room = scene(tmp_path / "s" / "room.pov", f'#fopen F concat("{target}", "") write',
                 '#write (F, "x")', "#fclose F")
    error = original_parse_error(room, [])
    assert error is not None and "Cannot open user file" in error
    assert not target.exists()


@CONFINED
def test_a_farm_task_runs_confined(tmp_path):
    """pov.farm's worker side, called directly (it runs povray the same way on a worker)."""
    run = tmp_path / "bake" / "sdl"
    target = tmp_path / "outside.txt"
    scene(run / "s.pov", f'#fopen F concat("{target}", "") write', '#write (F, "x")',
          "#fclose F")
    (run / "job.ini").write_text("Input_File_Name=s.pov\nOutput_File_Name=../images/o.png\n"
                                 "Width=4\nHeight=3\nDisplay=off\n")
    (tmp_path / "bake" / "images").mkdir()
    reply = render_task({"shared": True, "ini": "job.ini", "cwd": str(run),
                         "writable": [str(run), str(tmp_path / "bake" / "images")]}, {})
    assert "Cannot open user file" in reply["log"]
    assert not target.exists()


# -- inspect and the refusals before any render ---------------------------------------------

def test_inspect_names_every_write_and_append(tmp_path):
    room = scene(tmp_path / "room.pov", '#fopen A "/elsewhere/a.txt" append',
                 '#fopen R "data.txt" read', '#fopen W "log.txt" write',
                 '#fopen C concat("x", ".txt") write')
    result = povsky("inspect", room)
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert "Files the scene writes (3" in text
    assert 'room.pov:3' in text and '"/elsewhere/a.txt" append: refused' in text
    assert 'room.pov:5' in text and '"log.txt" write: allowed' in text
    assert 'room.pov:6' in text and "(a computed name) write" in text
    assert "data.txt" not in text.split("Files the scene writes")[1].split("Found:")[0]
    assert "Warnings: none" not in text and "bake will refuse the scene" in text
    data = json.loads(povsky("inspect", room, "--json").stdout)
    assert [(w["line"], w["mode"], w["allowed"]) for w in data["writes"]] == [
        (3, "append", False), (5, "write", True), (6, "write", confine.available())]


def test_a_relative_write_above_the_scene_is_refused_with_a_clear_message(tmp_path):
    (tmp_path / "outside").mkdir()
    room = scene(tmp_path / "s" / "rel.pov", '#fopen F "../outside/rel.txt" append',
                 '#write (F, "x")', "#fclose F")
    result = povsky("bake", room, "--out", tmp_path / "b", *TINY)
    assert result.exit_code != 0
    (line,) = errors(result)
    assert f"{room}:3:" in line and '"../outside/rel.txt"' in line
    assert "outside the bake directory" in line and '"rel.txt"' in line
    assert "does not parse" not in result.output
    assert not (tmp_path / "b").exists() or not list((tmp_path / "b" / "images").glob("*.exr"))


# -- the shared bake: bare-name writes, private files, the manifest's scene ----------------------

def test_a_bare_name_write_lands_in_the_bakes_sdl_folder(baked):
    assert (baked["bake"] / "sdl" / "log.txt").read_text() == "rendered\n"
    assert not (baked["scene"].parent / "log.txt").exists()


def test_copies_keep_the_permission_bits_of_private_files(baked):
    copies = sorted((baked["bake"] / "sdl").rglob("secret.inc"))
    assert len(copies) >= 1
    for copy in copies:
        assert stat.S_IMODE(copy.stat().st_mode) == 0o600, copy
        assert stat.S_IMODE(copy.parent.stat().st_mode) & 0o077 == 0, copy.parent


def test_a_scene_that_does_not_parse_leaves_no_copy(tmp_path):
    room = scene(tmp_path / "s" / "room.pov", '#include "/etc/passwd"')
    result = povsky("bake", room, "--out", tmp_path / "b", *TINY)
    assert result.exit_code != 0
    (line,) = errors(result)
    assert "/etc/passwd:1" in line
    left = files_under(tmp_path / "b")
    assert not [f for f in left if f.endswith("passwd")], left
    assert not [f for f in left if f.endswith("room.pov")], left


def _copy_bake(baked, bake_dir: Path) -> Path:
    shutil.copytree(baked["bake"], bake_dir, symlinks=True)
    (bake_dir / "lock").unlink(missing_ok=True)
    return bake_dir


def _point(bake_dir: Path, scene_path: Path) -> Path:
    """Make the bake's manifest name ``scene_path`` (with its hash), as a sender could."""
    mpath = bake_dir / "manifest.json"
    manifest = json.loads(mpath.read_text())
    manifest["scene"]["path"] = str(scene_path)
    manifest["scene"]["sha256"] = hashlib.sha256(scene_path.read_bytes()).hexdigest()
    mpath.write_text(json.dumps(manifest))
    return bake_dir


def _received(baked, tmp_path: Path, scene_path: Path) -> Path:
    """A copy of the bake whose manifest names ``scene_path``."""
    return _point(_copy_bake(baked, tmp_path / "received.povsky"), scene_path)


def test_a_received_bake_says_which_scene_it_runs(baked, tmp_path):
    bake_dir = _received(baked, tmp_path, baked["scene"])
    result = povsky("still", bake_dir, "--sun", "170,35", "-o", tmp_path / "o.png")
    assert result.exit_code == 0, result.output
    assert (f"rendering with the scene {baked['scene']}, as named in "
            f"{bake_dir / 'manifest.json'}") in result.stderr


def test_a_received_bake_with_a_scene_writing_outside_is_refused_before_any_render(
        baked, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    bake_dir = _copy_bake(baked, tmp_path / "received.povsky")
    shipped = scene(bake_dir / "shipped.pov", f'#fopen F "{outside}/foreign.txt" append',
                    '#write (F, "x")', "#fclose F")
    _point(bake_dir, shipped)
    result = povsky("still", bake_dir, "--sun", "160,40", "-o", tmp_path / "o.png")
    assert result.exit_code != 0
    assert not list(outside.iterdir())
    assert (f"rendering with the scene {shipped} (a scene shipped inside the bake directory)"
            in result.stderr)
    (line,) = errors(result)
    assert f"{shipped}:3:" in line and "outside the bake directory" in line
    assert not (tmp_path / "o.png").exists()


def test_a_still_of_an_edited_scene_says_the_images_are_the_old_scenes(baked, tmp_path):
    edited = tmp_path / "s" / "room.pov"
    edited.parent.mkdir()
    shutil.copy(baked["scene"], edited)
    bake_dir = _received(baked, tmp_path, edited)
    result = povsky("still", bake_dir, "--sun", "180,30", "--no-sun", "-o", tmp_path / "a.png")
    assert result.exit_code == 0 and "changed since" not in result.stderr, result.output
    with edited.open("a") as f:
        f.write("sphere { <1, 0.3, 0>, 0.3 pigment { rgb 1 } }\n")
    result = povsky("still", bake_dir, "--sun", "180,30", "--no-sun", "-o", tmp_path / "b.png")
    assert result.exit_code == 0, result.output
    warning = [ln for ln in result.stderr.splitlines() if ln.startswith("povsky: warning:")]
    assert len(warning) == 1 and f"{edited} changed since {bake_dir} was baked" in warning[0]
    assert f"povsky bake {edited} --out {bake_dir}" in warning[0]
    # and a sun the bake has not rendered is refused, not rendered from the edited scene
    result = povsky("still", bake_dir, "--sun", "150,45", "-o", tmp_path / "c.png")
    assert result.exit_code != 0
    (line,) = errors(result)
    assert f"{edited}: the scene changed" in line
