"""Issue 30's extending test: one bake directory grows request by request.

June's key times, then December's, into one directory: June and December stills both compose
with nothing rendered again.  Then a steerable request (the spring equinox, which no key-time
day covers) is baked into the same directory: the key-time days stay (both stills render
nothing and give the same pixels as before) and the equinox composes from the steerable basis
with nothing rendered.  An edited key image is refused like an edited steerable image: the
command exits non-zero, naming the file, with no traceback.

Real POV-Ray on the bundled interior at 48x36 draft, a frame every two hours.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from matrix_fixtures import DECEMBER, JUNE, NOON, PLACE, TINY, UNHELD, renders, scene_copy

from povsky import api
from povsky.bake.keyrecord import read_days
from povsky.cli import main
from povsky.images import read_exr

pytestmark = pytest.mark.povray

GREY = {"sky_colour": "none"}


def _still(bake: Path, out: Path, date: str) -> tuple[dict, np.ndarray]:
    info = api.still(bake, output=out.with_suffix(".png"), exr=out.with_suffix(".exr"),
                     time=NOON, date=date, **PLACE, **GREY)
    return info, read_exr(out.with_suffix(".exr"))


@pytest.fixture(scope="module")
def grown(tmp_path_factory):
    """June's key times, then December's, then June and December stills (the pixels the
    later steps must keep), then a steerable bake for the equinox: all in one directory."""
    root = tmp_path_factory.mktemp("extending")
    scene = scene_copy(root)
    day = {"step": 120, **PLACE, **TINY, **GREY}
    bake = Path(api.bake(scene, basis="keytimes", date=JUNE, **day).directory)
    assert Path(api.bake(scene, basis="keytimes", date=DECEMBER, **day).directory) == bake
    keytimes_only = renders(bake)
    stills = {d: _still(bake, root / f"before-{d}", d) for d in (JUNE, DECEMBER)}
    after_stills = renders(bake)
    steerable = Path(api.bake(scene, basis="steerable", date=UNHELD, **day).directory)
    return {"root": root, "scene": scene, "bake": bake, "steerable": steerable,
            "keytimes_only": keytimes_only, "after_stills": after_stills, "stills": stills}


@pytest.mark.timeout(300)
def test_june_then_december_key_times_both_compose_with_nothing_rendered(grown):
    assert grown["after_stills"] == grown["keytimes_only"]  # neither still rendered
    for date in (JUNE, DECEMBER):
        info, image = grown["stills"][date]
        assert info["sun_render"] is None, date
        assert np.isfinite(image).all() and float(image.max()) > 0
    assert not np.array_equal(grown["stills"][JUNE][1], grown["stills"][DECEMBER][1])


@pytest.mark.timeout(300)
def test_a_steerable_request_in_the_same_directory_keeps_the_key_times(grown, tmp_path):
    bake = grown["bake"]
    assert grown["steerable"] == bake
    assert len(read_days(bake)) == 2  # June's and December's days are still there
    manifest = json.loads((bake / "manifest.json").read_text())
    assert any(image["kind"] == "sky" for image in manifest["images"])
    rendered = renders(bake)
    for date in (JUNE, DECEMBER):  # the key-time stills: nothing rendered, the same pixels
        info, image = _still(bake, tmp_path / date, date)
        assert info["sun_render"] is None, date
        assert np.array_equal(image, grown["stills"][date][1]), date
    info, image = _still(bake, tmp_path / "equinox", UNHELD)  # the steerable basis's day
    assert info["sun_render"] is None and float(image.max()) > 0
    assert renders(bake) == rendered


def _cli_still(bake: Path, date: str, out: Path):
    return CliRunner().invoke(main, ["still", str(bake), "--date", date, "--time", NOON,
                                     "--lat", str(PLACE["lat"]), "--lon", str(PLACE["lon"]),
                                     "--tz", PLACE["tz"], "--sky-colour", "none",
                                     "-o", str(out)])


@pytest.mark.timeout(300)
@pytest.mark.parametrize("which", ["key", "steerable"])
def test_an_edited_image_is_refused_naming_the_file(grown, tmp_path, which):
    """A key image of December's day and a sky image of the steerable basis, each replaced
    by another valid EXR of the bake: the still that reads it exits non-zero naming it and
    saying to bake again (a key image by its pixel hash, a steerable one by its key)."""
    copy = tmp_path / "bake"
    shutil.copytree(grown["bake"], copy, ignore=shutil.ignore_patterns("lock"))
    if which == "key":
        keys = read_days(copy)[-1]["keys"]  # December's day, baked last
        edited, other = copy / keys[0]["total"]["file"], copy / keys[-1]["total"]["file"]
        date = DECEMBER
    else:
        sky = [i for i in json.loads((copy / "manifest.json").read_text())["images"]
               if i["kind"] == "sky"]
        edited, other, date = copy / sky[0]["file"], copy / sky[-1]["file"], UNHELD
    assert edited != other
    shutil.copy(other, edited)  # another valid EXR of the same size
    out = tmp_path / "s.png"
    result = _cli_still(copy, date, out)
    assert result.exit_code != 0, result.output
    assert "Traceback" not in result.output and str(edited) in result.output, result.output
    assert "bake" in result.output.split(str(edited))[-1], result.output  # what to do
    assert not out.exists()
