"""A bake never overwrites what is not its own, and never trusts a manifest or record that
does not match its images (issue 19).

Real povray, tiny renders: one clean bake of the small room (module-scoped), copied for each
test that changes it.  A folder of the user's is refused naming it and left as it was; the
clean-up removes only povsky's partial names; a finished bake of another scene is replaced
only with ``--force``; a manifest whose entries were swapped (files, directions, kinds) or
point out of the bake is refused; a record pointed at another image, or out of the bake, is
rendered again instead of reused.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from povsky.bake.bakedir import load_bake
from povsky.images import read_exr

pytestmark = pytest.mark.povray
SCENES = Path(__file__).resolve().parents[1] / "scenes"
ROOM = SCENES / "basic" / "room.pov"


def _povsky(*args, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "povsky.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _bake(scene: Path, out: Path, *extra) -> subprocess.CompletedProcess:
    return _povsky("bake", scene, "--size", "32x24", "--quality", "draft", "--jobs", "1",
                   "--out", out, "--quiet", *extra)


def _one_error_line(result: subprocess.CompletedProcess) -> str:
    lines = [ln for ln in result.stderr.splitlines()
             if ln.strip() and not ln.startswith("povsky: warning:")]
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1 and lines[0].startswith("povsky: error: "), result.stderr
    return lines[0]


def _snapshot(root: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("owner") / "clean"
    result = _bake(ROOM, out)
    assert result.returncode == 0, result.stderr
    return out


@pytest.fixture
def bake(clean, tmp_path) -> Path:
    """A copy of the clean bake to change (its scene is the same room)."""
    out = tmp_path / "bake"
    shutil.copytree(clean, out)
    return out


def _manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def _write_manifest(out: Path, manifest: dict) -> None:
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))


def _rendered(result: subprocess.CompletedProcess) -> int:
    line = next(ln for ln in result.stderr.splitlines() if ln.startswith("baked "))
    return int(line.split("(")[1].split(" rendered")[0])


# -- a folder that is not povsky's -------------------------------------------------------------

def test_a_users_folder_is_refused_naming_it_and_left_as_it_was(tmp_path):
    user = tmp_path / "DIR"
    (user / "Documents").mkdir(parents=True)
    (user / "sdl").mkdir()
    (user / "images").mkdir()
    (user / "notes.txt").write_text("my notes\n")
    (user / "Documents" / "cv.txt").write_text("cv\n")
    (user / "manifest.json").write_text('{"mine": true}\n')
    (user / "sdl" / "room.pov").write_text("// my own scene\n")
    (user / "images" / "thesis.partial.docx").write_text("three years of work\n")
    before = _snapshot(user)
    line = _one_error_line(_bake(ROOM, user))
    assert str(user) in line and "not a povsky bake directory" in line
    assert _snapshot(user) == before  # nothing written, nothing deleted


def test_the_clean_up_removes_only_povskys_partial_names(bake):
    mine = bake / "images" / "thesis.partial.docx"
    mine.write_text("three years of work\n")
    partial = bake / "images" / "0123456789abcdef.partial.exr"
    partial.write_bytes(b"half a render")
    result = _bake(ROOM, bake)
    assert result.returncode == 0, result.stderr
    assert mine.read_text() == "three years of work\n"
    assert not partial.exists()


@pytest.mark.parametrize("name", ["images", "logs", "sdl"])
def test_a_file_where_povsky_keeps_a_folder_is_one_clear_error(bake, name):
    shutil.rmtree(bake / name)
    (bake / name).write_text("a file of the user's\n")
    line = _one_error_line(_bake(ROOM, bake))
    assert str(bake / name) in line and "a file" in line
    assert (bake / name).read_text() == "a file of the user's\n"


def test_a_symlinked_images_folder_is_refused_and_nothing_written_there(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "bake"
    out.mkdir()
    (out / "images").symlink_to(elsewhere)
    line = _one_error_line(_bake(ROOM, out))
    assert "symbolic link" in line and str(out / "images") in line
    assert list(elsewhere.iterdir()) == []


def test_a_finished_bake_of_another_scene_is_replaced_only_with_force(bake, tmp_path):
    other = tmp_path / "b" / "b.pov"
    other.parent.mkdir()
    other.write_text(ROOM.read_text().replace("pigment { color White * 0.7 }",
                                              "pigment { rgb <0.9, 0, 0> }"))
    before = _snapshot(bake)
    line = _one_error_line(_bake(other, bake))
    assert str(ROOM.resolve()) in line and "--force" in line
    assert _snapshot(bake) == before
    forced = _bake(other, bake, "--force")
    assert forced.returncode == 0, forced.stderr
    assert _manifest(bake)["scene"]["path"] == str(other.resolve())


# -- outputs into the bake's own files --------------------------------------------------------

def test_a_still_never_replaces_a_basis_image(bake):
    image = bake / _manifest(bake)["images"][0]["file"]
    before = image.read_bytes()
    line = _one_error_line(_povsky("still", bake, "--sun", "180,40", "--no-sun", "-o", image))
    assert str(image) in line
    assert image.read_bytes() == before
    load_bake(bake)


def test_a_render_never_writes_into_its_bake_directory(bake, tmp_path):
    target = bake / _manifest(bake)["images"][0]["file"]
    before = target.read_bytes()
    line = _one_error_line(_povsky("render", ROOM, "--sun", "180,40", "--size", "32x24",
                                   "--out", bake, "-o", target, "--quiet"))
    assert str(target) in line and target.read_bytes() == before


# -- the manifest and the records are checked, not trusted ----------------------------------

def _sky(manifest: dict) -> list[dict]:
    return [im for im in manifest["images"] if im["kind"] == "sky"]


def test_swapped_image_files_in_the_manifest_are_refused(bake):
    manifest = _manifest(bake)
    a, b = _sky(manifest)[:2]
    for field in ("file", "sha256", "pixel_sha256"):
        a[field], b[field] = b[field], a[field]
    _write_manifest(bake, manifest)
    line = _one_error_line(_povsky("still", bake, "--sun", "180,40", "--no-sun", "-o",
                                   bake.parent / "s.png"))
    assert "manifest.json" in line
    assert not (bake.parent / "s.png").exists()


def test_swapped_entries_keys_and_all_are_refused(bake):
    """Every field swapped but the direction: the images' own headers tell."""
    manifest = _manifest(bake)
    a, b = _sky(manifest)[:2]
    for field in ("key", "file", "sha256", "pixel_sha256"):
        a[field], b[field] = b[field], a[field]
    _write_manifest(bake, manifest)
    line = _one_error_line(_povsky("still", bake, "--sun", "180,40", "--no-sun", "-o",
                                   bake.parent / "s.png"))
    assert "direction" in line and "manifest.json" in line


@pytest.mark.parametrize("swap", ["direction", "kind"])
def test_swapped_direction_or_kind_fields_are_refused(bake, swap):
    manifest = _manifest(bake)
    if swap == "direction":
        a, b = _sky(manifest)[:2]
    else:
        a = next(im for im in manifest["images"] if im["kind"] == "overcast")
        b = next(im for im in manifest["images"] if im["kind"] == "lamps")
    a[swap], b[swap] = b[swap], a[swap]
    _write_manifest(bake, manifest)
    line = _one_error_line(_povsky("weights", bake, "--date", "2026-06-21"))
    assert "manifest.json" in line and swap in line


def test_an_entry_pointing_out_of_the_bake_is_refused(bake, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    manifest = _manifest(bake)
    entry = _sky(manifest)[0]
    shutil.copyfile(bake / entry["file"], outside / "foreign.exr")
    entry["file"] = "../outside/foreign.exr"
    _write_manifest(bake, manifest)
    line = _one_error_line(_povsky("still", bake, "--sun", "180,40", "--no-sun", "-o",
                                   tmp_path / "s.png"))
    assert "../outside/foreign.exr" in line and f"images/{entry['key']}.exr" in line


def _record(bake: Path, key: str) -> Path:
    return bake / "images" / f"{key}.json"


@pytest.mark.parametrize("change", ["another image", "outside", "direction"])
def test_a_record_that_is_not_its_images_own_is_rendered_again(bake, clean, tmp_path, change):
    """images/<key>.json pointed at another valid image of the bake (its file and hash), at
    a file outside the bake, or with another direction: not reused (the re-bake renders it),
    and the new manifest names only images/<key>.exr files; the still equals a clean one."""
    manifest = _manifest(bake)
    a, b = _sky(manifest)[:2]
    path = _record(bake, a["key"])
    record = json.loads(path.read_text())
    other = json.loads(_record(bake, b["key"]).read_text())
    if change == "another image":
        record["file"], record["sha256"] = other["file"], other["sha256"]
    elif change == "outside":
        (tmp_path / "outside").mkdir()
        shutil.copyfile(bake / b["file"], tmp_path / "outside" / "foreign.exr")
        record["file"] = "../outside/foreign.exr"
        record["sha256"] = other["sha256"]
    else:
        record["direction"] = other["direction"]
    path.write_text(json.dumps(record))
    result = _bake(ROOM, bake)
    assert result.returncode == 0, result.stderr
    assert _rendered(result) >= 1, result.stderr  # today: "0 rendered, 14 reused"
    after = _manifest(bake)
    assert all(im["file"] == f"images/{im['key']}.exr" for im in after["images"])
    assert json.loads(path.read_text())["file"] == f"images/{a['key']}.exr"
    stills = []
    for source in (bake, clean):
        out = tmp_path / f"{source.name}.exr"
        ok = _povsky("still", source, "--sun", "180,40", "--no-sun", "-o", out)
        assert ok.returncode == 0, ok.stderr
        stills.append(read_exr(out))
    assert np.array_equal(stills[0], stills[1])
