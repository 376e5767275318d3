"""Hostile input to every command: a non-zero exit, one line naming the option or file, no
traceback, no render (the cases: ``tests/bad_inputs_cases.py``, also ``docs/bad-inputs.md``).
Also: full disks and too-large files become clear errors, and odd scenes (empty, no SDL, no
camera, binary) get a warning from ``inspect`` and ``bake``."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bad_inputs_cases import CASES, make_workspace, no_renders, problems, run_case
from click.testing import CliRunner

from povsky import atomic
from povsky.cli import main
from povsky.errors import PovskyError

REPO = Path(__file__).resolve().parents[1]
COMMANDS = ("inspect", "render", "bake", "plan", "weights", "still", "animate", "report",
            "basis", "view")


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict[str, str]:
    return make_workspace(tmp_path_factory.mktemp("bad-inputs"))


#: Cases refused only once the scene is prepared (which asks POV-Ray its version): their
#: memory is known from the scene's images, after ``povray --version`` and before any render.
_ASKS_POVRAY = ("memory",)


@pytest.mark.parametrize("case", [
    pytest.param(c, marks=pytest.mark.povray) if any(w in c.id for w in _ASKS_POVRAY) else c
    for c in CASES], ids=[c.id for c in CASES])
def test_bad_input_fails_in_one_line_naming_it(case, paths):
    result = run_case(case, paths)
    assert problems(case, result) == [], result.output


def test_the_cases_cover_every_command():
    assert len(CASES) >= 60
    assert len({c.id for c in CASES}) == len(CASES)
    for command in COMMANDS:
        assert sum(c.line.split()[0] == command for c in CASES) >= 5, command
    assert {c.fault for c in CASES} >= {"enospc", "efbig", "efbig-scene", "erofs", "eacces"}


def test_the_table_lists_every_case():
    table = (REPO / "docs" / "bad-inputs.md").read_text()
    missing = [c.name for c in CASES if f" | {c.name}" not in table]
    assert missing == [], "run scripts/bad_inputs_table.py"


@pytest.mark.parametrize("args, names", [(["basis", "--order", "nan"], "'--order'"),
                                         (["weights", "x", "--lat", "nan"], "'--lat'"),
                                         (["basis", "--sky-model", ""], "--sky-model")])
def test_the_installed_command_prints_one_line(args, names):
    """The real entry point (not CliRunner): one line on stderr, exit status 2."""
    script = Path(sys.executable).with_name("povsky")
    if not script.exists():
        pytest.skip("the povsky script is not installed beside this Python")
    proc = subprocess.run([str(script), *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith("povsky: error: ")
    assert names in proc.stderr


def test_max_order_matches_the_fit():
    from povsky import cli
    from povsky.sky.fit import MAX_ORDER

    assert cli.MAX_ORDER == MAX_ORDER


# --------------------------------------------------------------------------------------------
# full disks and too-large files


@pytest.mark.parametrize("code, words", [(errno.ENOSPC, "the disk is full"),
                                         (errno.EFBIG, "too large"),
                                         (errno.EDQUOT, "quota")])
def test_a_full_disk_while_writing_names_the_file(tmp_path, code, words):
    target = tmp_path / "manifest.json"
    target.write_text("old")

    def write(tmp: Path) -> None:
        tmp.write_text("partial")
        raise OSError(code, os.strerror(code))

    with pytest.raises(PovskyError, match=words) as info:
        atomic.atomic_write(target, write)
    assert str(target) in str(info.value)
    assert target.read_text() == "old"  # the old file is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["manifest.json"]  # no temp file left


def test_other_write_errors_still_propagate(tmp_path):
    def write(tmp: Path) -> None:
        raise OSError(errno.EINVAL, "bug")

    with pytest.raises(OSError) as info:
        atomic.atomic_write(tmp_path / "x.txt", write)
    assert not isinstance(info.value, PovskyError) and info.value.errno == errno.EINVAL


def test_a_full_disk_at_the_rename_names_the_file(tmp_path, monkeypatch):
    def replace(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic.os, "replace", replace)
    with pytest.raises(PovskyError, match="out.png: the disk is full"):
        atomic.write_bytes(tmp_path / "out.png", b"x")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# odd scenes: warnings from inspect and bake


ODD = {
    "empty.pov": (b"", "is empty"),
    "blank.pov": (b"\n  \n\t\n", "is empty"),
    "comments.pov": (b"// a comment\n/* another /* nested */ one */\n", "has no SDL"),
    "nocamera.pov": (b"#version 3.7;\nsphere { 0, 1 pigment { rgb 1 } }\n",
                     "has no camera statement"),
    "binary.pov": (bytes(range(256)) * 4, "is not a text file"),
}


@pytest.mark.parametrize("name", sorted(ODD))
def test_inspect_warns_about_an_odd_scene(tmp_path, name):
    data, words = ODD[name]
    (tmp_path / name).write_bytes(data)
    result = CliRunner().invoke(main, ["inspect", str(tmp_path / name)])
    assert result.exit_code == 0, result.output
    warnings = result.output.split("Warnings:")[1]
    assert f"- {name} {words}" in warnings
    as_json = CliRunner().invoke(main, ["inspect", str(tmp_path / name), "--json"])
    assert words in as_json.output


def test_inspect_does_not_warn_about_an_ordinary_scene(tmp_path):
    (tmp_path / "ok.pov").write_text("#version 3.7;\ncamera { location <0, 1, -3> "
                                     "look_at 0 }\nsphere { 0, 1 pigment { rgb 1 } }\n")
    result = CliRunner().invoke(main, ["inspect", str(tmp_path / "ok.pov")])
    assert result.exit_code == 0
    assert "is empty" not in result.output and "no camera statement" not in result.output


def test_a_binary_file_that_does_not_tokenize_is_named_as_binary(tmp_path):
    # a quote that never closes: the tokenizer gives up, the message says why
    (tmp_path / "photo.pov").write_bytes(b'\x89PNG\r\n\x1a\n\x00\x00"IHDR\x00\x10')
    result = CliRunner().invoke(main, ["inspect", str(tmp_path / "photo.pov")])
    assert result.exit_code == 2
    assert "photo.pov is not a text scene file" in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize("name", ["empty.pov", "comments.pov", "nocamera.pov"])
@pytest.mark.parametrize("request_args", [[], ["--date", "2026-06-21"]])
def test_bake_warns_before_it_renders(tmp_path, monkeypatch, name, request_args):
    data, words = ODD[name]
    (tmp_path / name).write_bytes(data)

    def stop(*args, **kwargs):
        raise PovskyError("stopped before rendering")

    monkeypatch.setattr("povsky.bake.execute.bake", stop)
    monkeypatch.setattr("povsky.bake.execute.plan_and_bake", stop)
    monkeypatch.setattr("povsky.bake.keyplan.plan_request", stop)  # what the API's jobs call
    with no_renders():
        result = CliRunner().invoke(main, ["bake", str(tmp_path / name), "--size", "8x6",
                                           "--quiet", *request_args])
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"povsky: warning: {name} {words}"), result.output
    assert lines[-1] == "povsky: error: stopped before rendering"
