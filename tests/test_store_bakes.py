"""A bake directory is a store of layer sets (:mod:`povsky.bake.manifest`): key times for June,
then December, then a steerable request for March, all baked into one directory, and each
still composes afterwards with nothing rendered; a steerable December request into a June
steerable bake keeps June's images (the union).  Tiny real bakes (48x36 draft, a frame every
two hours), one per module."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from povsky import api
from povsky.bake import manifest
from povsky.bake.bakedir import holds, load_bake
from povsky.bake.keyrecord import read_days, read_keytimes
from povsky.cli import main
from povsky.compose.keybake import load_keytime_bake
from povsky.images import read_exr

REPO = Path(__file__).resolve().parents[1]
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
JUNE, DECEMBER, MARCH = "2026-06-21", "2026-12-21", "2026-03-20"
TINY = {"size": "48x36", "quality": "draft", "sky_colour": "none"}
CLI_PLACE = ["--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


def _exr_count(bake: Path) -> int:
    """Finished images in the bake directory."""
    return len(list((bake / "images").glob("*.exr")))


def _renders(bake: Path) -> int:
    """POV-Ray runs so far in the bake directory (one log each)."""
    return len(list((bake / "logs").glob("*.log")))


def _still(bake: Path, out: Path, date: str) -> tuple[dict, np.ndarray]:
    info = api.still(bake, output=out.with_suffix(".png"), exr=out.with_suffix(".exr"),
                     time="12:00", date=date, sky_colour="none", **PLACE)
    return info, read_exr(out.with_suffix(".exr"))


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """June and December key times, then a steerable March request, into one directory; the
    June and December stills composed right after their bakes (before the others)."""
    root = tmp_path_factory.mktemp("store")
    shutil.copy(REPO / "scenes" / "interior.pov", root / "interior.pov")
    scene = root / "interior.pov"
    bake = api.bake(scene, step=120, basis="keytimes", date=JUNE, **PLACE, **TINY).directory
    _, june = _still(bake, root / "june-first", JUNE)
    api.bake(scene, step=120, basis="keytimes", date=DECEMBER, **PLACE, **TINY)
    _, december = _still(bake, root / "december-first", DECEMBER)
    api.bake(scene, step=120, basis="steerable", date=MARCH, **PLACE, **TINY)
    return {"bake": bake, "root": root, "june": june, "december": december}


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_key_times_and_a_steerable_request_all_compose_with_nothing_rendered(store, tmp_path):
    bake = store["bake"]
    held = holds(bake)
    assert held["steerable"] and held["planned"] and held["images"] > 0
    assert held["keytime_days"] == [JUNE, DECEMBER] and held["size"] == [48, 36]
    assert [p["basis"] for p in held["requests"]] == ["keytimes", "keytimes", "steerable"]
    assert load_bake(bake).n_images == held["images"]  # the steerable basis loads
    assert load_keytime_bake(bake) is not None  # and so do the key times
    exrs, renders = _exr_count(bake), _renders(bake)
    info, june = _still(bake, tmp_path / "june", JUNE)
    assert info["sun_render"] is None and np.array_equal(june, store["june"])
    info, december = _still(bake, tmp_path / "december", DECEMBER)
    assert info["sun_render"] is None and np.array_equal(december, store["december"])
    info, march = _still(bake, tmp_path / "march", MARCH)
    assert info["sun_render"] is None and float(march.max()) > 0
    assert not np.array_equal(march, june) and not np.array_equal(march, december)
    assert (_exr_count(bake), _renders(bake)) == (exrs, renders)  # nothing rendered


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_key_times_baked_again_keep_the_steerable_basis(store, tmp_path):
    """June's key times baked again into the store: nothing rendered, the steerable images
    and sun stay listed, and March still composes from them."""
    bake = tmp_path / "bake"
    shutil.copytree(store["bake"], bake)
    before = manifest.read(bake)[1]
    exrs = _exr_count(bake)
    api.bake(store["root"] / "interior.pov", step=120, basis="keytimes", date=JUNE, out=bake,
             **PLACE, **TINY)
    after = manifest.read(bake)[1]
    for name in manifest.STEERABLE_SECTIONS:
        if name != "scene":
            assert after.get(name) == before.get(name), name
    assert len(read_days(bake)) == 2 and _exr_count(bake) == exrs
    info, _ = _still(bake, tmp_path / "march", MARCH)
    assert info["sun_render"] is None and _exr_count(bake) == exrs


def _refused(bake: Path, date: str, out: Path) -> str:
    result = CliRunner().invoke(main, ["still", str(bake), "--date", date, "--time", "12:00",
                                       *CLI_PLACE, "--sky-colour", "none", "-o", str(out)])
    assert result.exit_code != 0 and "Traceback" not in result.output
    assert not out.exists()
    return result.output


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_an_edited_key_image_of_the_store_is_refused_naming_it(store, tmp_path):
    bake = tmp_path / "bake"
    shutil.copytree(store["bake"], bake)
    day = read_keytimes(bake, None)[0]  # the newest day: December's
    edited = bake / day["keys"][0]["total"]["file"]
    shutil.copy(bake / day["keys"][-1]["total"]["file"], edited)  # another valid EXR
    text = _refused(bake, DECEMBER, tmp_path / "s.png")
    assert str(edited) in text and "pixel hash" in text


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_an_edited_steerable_image_of_the_store_is_refused_naming_it(store, tmp_path):
    bake = tmp_path / "bake"
    shutil.copytree(store["bake"], bake)
    images = [im for im in manifest.read(bake)[1]["images"] if im["kind"] == "sky"]
    assert len(images) >= 2
    edited = bake / images[0]["file"]
    shutil.copy(bake / images[-1]["file"], edited)  # another valid EXR of the same size
    text = _refused(bake, MARCH, tmp_path / "s.png")
    assert str(edited) in text


# --- the union: steerable December and overcast March requests into a June steerable bake


@pytest.fixture(scope="module")
def union(tmp_path_factory):
    root = tmp_path_factory.mktemp("union")
    shutil.copy(REPO / "scenes" / "interior.pov", root / "interior.pov")
    scene = root / "interior.pov"
    bake = api.bake(scene, step=120, basis="steerable", date=JUNE, **PLACE, **TINY).directory
    june_images = {im["key"] for im in manifest.read(bake)[1]["images"]}
    _, june = _still(bake, root / "june-first", JUNE)
    api.bake(scene, step=120, basis="steerable", date=DECEMBER, **PLACE, **TINY)
    # an overcast day (b = 0) plans no sky image at all: the earlier ones stay listed
    api.bake(scene, step=120, basis="steerable", date=MARCH, cloudiness=0.0, **PLACE, **TINY)
    return {"bake": bake, "june_images": june_images, "june": june}


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_a_second_steerable_request_keeps_the_first_ones_images(union, tmp_path):
    bake = union["bake"]
    data = manifest.read(bake)[1]
    assert union["june_images"] <= {im["key"] for im in data["images"]}
    assert [p["request"]["first"][:10] for p in manifest.plans(data)] == [JUNE, DECEMBER,
                                                                           MARCH]
    assert "overcast" in {im["kind"] for im in data["images"]}
    exrs = _exr_count(bake)
    info, june = _still(bake, tmp_path / "june", JUNE)
    assert info["sun_render"] is None
    info, december = _still(bake, tmp_path / "december", DECEMBER)
    assert info["sun_render"] is None and float(december.max()) > 0
    assert _exr_count(bake) == exrs  # nothing rendered for either
    # June's frame composes from a larger basis now: the same to the basis's tolerance
    err = float(np.linalg.norm(june - union["june"]) / np.linalg.norm(union["june"]))
    print(f"june still before/after the december request: {err:.2g} relative RMS")
    assert err <= 0.02, err
    json.dumps(holds(bake))  # what other commands read of the store is plain JSON
