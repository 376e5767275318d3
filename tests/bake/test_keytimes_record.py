"""The key times' record (``keytimes.json``, :mod:`povsky.bake.keyrecord`): one reader that
checks every field, so an edited or damaged record is one line naming the file and the field,
never an AttributeError, KeyError or TypeError from deep inside the compositor."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from povsky import api
from povsky.bake.keyrecord import KEYTIMES_FILE, read_keytimes, read_record
from povsky.errors import PovskyError

REPO = Path(__file__).resolve().parents[2]
PLACE = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}


def _entry(key: str) -> dict:
    return {"key": key, "file": f"images/{key}.exr"}


def _record() -> dict:
    """A small record with every field as :func:`povsky.bake.keytimes.bake_keytimes` writes
    it (grey: two candidates, one key, one tile)."""
    return {"version": 1, "size": [4, 3], "quality": {}, "key_quality": {}, "sky": "cie:12",
            "tolerance": 0.015, "reach_deg": 5.0,
            "candidate_suns": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "tiles": [1, 1],
            "key_weights": [[[[1.0]]], [[[0.5]]]],
            "keys": [{"direction": [1.0, 0.0, 0.0], "beam": 2.0, "total": _entry("a" * 16),
                      "direct": _entry("b" * 16)}],
            "direct": [{"direction": [1.0, 0.0, 0.0], **_entry("b" * 16)}], "dark": [],
            "overcast": None, "lamps": None, "escape": None, "pilot": {}}


def _edit(record: dict, path: str, value) -> dict:
    """``record`` with the field at ``path`` (``"keys.0.beam"``) set to ``value`` (``...``:
    removed)."""
    *parents, last = path.split(".")
    node = record
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    if value is ...:
        del node[last]
    else:
        node[int(last) if isinstance(node, list) else last] = value
    return record


#: (edit, the field the message names): each a way a hand edit or a damaged disk breaks it.
EDITS = [
    (lambda r: _edit(r, "keys", {"0": r["keys"][0]}), "'keys' must be a list of objects"),
    (lambda r: _edit(r, "keys", [[1, 2, 3]]), "'keys' must be a list of objects"),
    (lambda r: _edit(r, "candidate_suns", ...), "'candidate_suns' must be a list"),
    (lambda r: _edit(r, "candidate_suns", []), "'candidate_suns' must be a list"),
    (lambda r: _edit(r, "candidate_suns.1", [0, 1]), "'candidate_suns[1]' must be a list of 3"),
    (lambda r: _edit(r, "tiles", "1x1"), "'tiles' must be a list of two whole numbers"),
    (lambda r: _edit(r, "size", [4.5, 3]), "'size' must be a list of two whole numbers"),
    (lambda r: _edit(r, "sky", 12), "'sky' must be"),
    (lambda r: _edit(r, "reach_deg", "5"), "'reach_deg' must be a number"),
    (lambda r: _edit(r, "tolerance", None), "'tolerance' must be a number"),
    (lambda r: _edit(r, "keys.0.beam", "bright"), "'keys[0].beam' must be a list of 3"),
    (lambda r: _edit(r, "keys.0.total", ...), "'keys[0].total' must be an image record"),
    (lambda r: _edit(r, "keys.0.direct", {"key": "b"}), "'keys[0].direct' must be an image"),
    (lambda r: _edit(r, "direct", [[1.0, 0.0, 0.0]]), "'direct' must be a list of objects"),
    (lambda r: _edit(r, "direct.0.direction", ...), "'direct[0].direction' must be a list"),
    (lambda r: _edit(r, "dark", {"a": 1}), "'dark' must be a list"),
    (lambda r: _edit(r, "overcast", "yes"), "'overcast' must be an image record"),
    (lambda r: _edit(r, "escape", [1]), "'escape' must be an object"),
    (lambda r: _edit(r, "escape", {"sees_sky": True}), "'escape.direction' must be an image"),
    (lambda r: _edit(r, "pilot", []), "'pilot' must be an object"),
    (lambda r: _edit(r, "key_weights", [[[[1.0]]]]), "'key_weights' must be 2 finite numbers"),
    (lambda r: _edit(r, "key_weights", [["x"]]), "'key_weights' must be nested lists"),
    (lambda r: _edit(r, "sky_colour", 3), "'sky_colour' must be a text"),
    (lambda r: [r], "must hold one JSON object (it holds a list)"),
    (lambda r: "keytimes", "must hold one JSON object (it holds a str)"),
]


def test_the_small_record_is_read(tmp_path):
    (tmp_path / KEYTIMES_FILE).write_text(json.dumps(_record()))
    data, kt = read_keytimes(tmp_path)
    assert data["sky"] == "cie:12" and kt.key_weights.shape == (2, 1, 1, 1)
    assert kt.candidate_suns.shape == (2, 3) and kt.suns.shape == (1, 3)


@pytest.mark.parametrize(("edit", "said"), EDITS)
def test_an_edited_record_is_one_line_naming_the_file_and_field(edit, said, tmp_path):
    path = tmp_path / KEYTIMES_FILE
    path.write_text(json.dumps(edit(_record())))
    with pytest.raises(PovskyError) as info:
        read_keytimes(tmp_path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and said in text and "\n" not in text
    assert "bake the scene again" in text


@pytest.mark.parametrize(("content", "said"), [
    (b'{"version": 1, "size": [4, 3], "sky": "cie', "not valid JSON (line 1"),
    (b"", "not valid JSON"),
    (b"\xff\xfe{}", "not UTF-8 text"),
    (b"[1, 2", "not valid JSON"),
])
def test_a_truncated_or_garbled_record_is_named(content, said, tmp_path):
    path = tmp_path / KEYTIMES_FILE
    path.write_bytes(content)
    with pytest.raises(PovskyError) as info:
        read_record(tmp_path)
    assert str(info.value).startswith(f"{path}: ") and said in str(info.value)


def test_a_missing_record_names_what_to_run_not_a_function(tmp_path):
    with pytest.raises(PovskyError) as info:
        read_record(tmp_path)
    path = f"{tmp_path / KEYTIMES_FILE}: "
    text = str(info.value)
    assert text.startswith(path) and "--basis keytimes" in text
    assert "bake_keytimes" not in text.removeprefix(path)


# --- a real key-time bake (48x36 draft), edited, composed through the library -------------


@pytest.fixture(scope="module")
def keytime_bake(tmp_path_factory):
    root = tmp_path_factory.mktemp("keyrecord")
    shutil.copy(REPO / "scenes" / "interior.pov", root / "interior.pov")
    job = api.bake(root / "interior.pov", size="48x36", quality="draft", step=120,
                   basis="keytimes", **PLACE)
    assert (job.directory / KEYTIMES_FILE).is_file()
    return job.directory


def _edited_copy(bake: Path, tmp_path: Path, change) -> Path:
    copy = tmp_path / "bake"
    shutil.copytree(bake, copy)
    path = copy / KEYTIMES_FILE
    text = path.read_text()
    path.write_text(change(text))
    return copy


def _json_edit(fn):
    """Edit the record's (first) day section, as a hand edit of the file would."""
    def change(text: str) -> str:
        data = json.loads(text)
        data["days"][0] = fn(data["days"][0])
        return json.dumps(data)
    return change


@pytest.mark.povray
@pytest.mark.timeout(300)
@pytest.mark.parametrize(("change", "said"), [
    (_json_edit(lambda d: list(d.items())), "must hold one JSON object"),
    (_json_edit(lambda d: {**d, "keys": {"a": 1}}), "'keys' must be a list of objects"),
    (_json_edit(lambda d: {k: v for k, v in d.items() if k != "tiles"}), "'tiles' must be"),
    (_json_edit(lambda d: {**d, "reach_deg": "far"}), "'reach_deg' must be a number"),
    (_json_edit(lambda d: {**d, "direct": [e["direction"] for e in d["direct"]]}),
     "'direct' must be a list of objects"),
    (lambda text: text[: len(text) // 2], "not valid JSON"),
])
def test_an_edited_bake_record_stops_the_library_with_one_line(keytime_bake, tmp_path,
                                                              change, said):
    copy = _edited_copy(keytime_bake, tmp_path, change)
    for call in (lambda: api.still(copy, output=tmp_path / "s.png", time="12:00", **PLACE),
                 lambda: api.animate(copy, output=tmp_path / "d.mp4", step=120, **PLACE)):
        with pytest.raises(PovskyError) as info:
            call()
        assert str(info.value).startswith(f"{copy / KEYTIMES_FILE}: ") and said in str(
            info.value)
    assert not (tmp_path / "s.png").exists() and not (tmp_path / "d.mp4").exists()


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_the_report_reads_the_record_through_the_reader(keytime_bake, tmp_path):
    from povsky.report.day import _image_keys

    manifest = {"basis": "keytimes"}
    keys = _image_keys(manifest, keytime_bake)
    record = read_record(keytime_bake)
    assert len(keys) >= 2 * len(record["keys"])
    copy = _edited_copy(keytime_bake, tmp_path, _json_edit(lambda d: {**d, "keys": 3}))
    with pytest.raises(PovskyError, match="'keys' must be a list of objects"):
        _image_keys(manifest, copy)
