"""A key-time bake keeps every day it has rendered (``keytimes.json`` holds a list of day
sections, :mod:`povsky.bake.keyrecord`), reads its images through the hash-checked path of
steerable images, and renders its overcast image for a still at b < 1.

The record's logic is tested on small hand-written sections; one tiny real bake (48x36
draft, a frame every two hours) bakes June, then December, into one directory and composes
both with nothing rendered."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky import api
from povsky.bake.keyrecord import (
    KEYTIMES_FILE,
    add_day,
    pick_day,
    read_days,
    read_keytimes,
    read_record,
)
from povsky.cli import main
from povsky.compose.keytimes import KeyTimeComposer
from povsky.errors import PovskyError
from povsky.images import read_exr

REPO = Path(__file__).resolve().parents[2]
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
JUNE, DECEMBER = "2026-06-21", "2026-12-21"
TINY = {"size": "48x36", "quality": "draft", "sky_colour": "none"}


def _unit(az: float, el: float) -> list[float]:
    a, e = np.radians(az), np.radians(el)
    return [float(np.cos(e) * np.sin(a)), float(np.cos(e) * np.cos(a)), float(np.sin(e))]


def _section(el: float, key: str) -> dict:
    """A small day section whose two candidate suns run along elevation ``el`` (one key,
    one tile), as :func:`povsky.bake.keytimes.bake_keytimes` writes it."""
    a, b = _unit(120.0, el), _unit(130.0, el)
    entry = {"key": key, "file": f"images/{key}.exr"}
    return {"version": 1, "size": [4, 3], "quality": {}, "key_quality": {}, "sky": "cie:12",
            "tolerance": 0.015, "reach_deg": 6.0, "candidate_suns": [a, b], "tiles": [1, 1],
            "key_weights": [[[[1.0]]], [[[1.0]]]],
            "keys": [{"direction": a, "beam": 2.0, "total": entry, "direct": entry}],
            "direct": [{"direction": a, **entry}, {"direction": b, **entry}], "dark": [],
            "overcast": None, "lamps": None, "escape": None, "pilot": {}}


HIGH, LOW, MID = _section(60.0, "a" * 16), _section(20.0, "b" * 16), _section(40.0, "c" * 16)


def test_an_old_single_day_record_reads_as_a_list_of_one(tmp_path):
    (tmp_path / KEYTIMES_FILE).write_text(json.dumps(HIGH))
    days = read_days(tmp_path)
    assert len(days) == 1 and days[0]["candidate_suns"] == HIGH["candidate_suns"]
    assert read_record(tmp_path) == days[0]


def test_a_new_day_is_appended_and_a_day_baked_again_keeps_its_frames(tmp_path):
    add_day(tmp_path, HIGH)
    add_day(tmp_path, LOW)
    data = json.loads((tmp_path / KEYTIMES_FILE).read_text())
    assert data["version"] == 2 and len(data["days"]) == 2
    # a still between the high day's frames added a direct frame; baking that day again
    # (a section without it) keeps it, moves the day last, and the low day stays
    days = read_days(tmp_path)
    extra = {"direction": _unit(125.0, 60.0), "key": "d" * 16, "file": f"images/{'d' * 16}.exr"}
    days[0]["direct"].append(extra)
    (tmp_path / KEYTIMES_FILE).write_text(json.dumps({"version": 2, "days": days}))
    add_day(tmp_path, HIGH)
    after = read_days(tmp_path)
    assert [d["candidate_suns"] for d in after] == [LOW["candidate_suns"],
                                                    HIGH["candidate_suns"]]
    assert extra in after[1]["direct"]


def test_the_day_serving_the_suns_is_picked(tmp_path):
    add_day(tmp_path, HIGH)
    add_day(tmp_path, LOW)
    high = np.array([_unit(125.0, 60.0)])
    assert read_keytimes(tmp_path, high)[0]["candidate_suns"] == HIGH["candidate_suns"]
    assert read_keytimes(tmp_path)[0]["candidate_suns"] == LOW["candidate_suns"]  # newest
    days = read_days(tmp_path)
    assert pick_day(days, np.array([_unit(125.0, 20.0)])) == 0 + 1
    assert pick_day(days, np.array([_unit(125.0, 60.0), [0.0, 0.0, -1.0]])) == 0  # night


def test_an_edited_day_of_several_is_named(tmp_path):
    bad = {**LOW, "keys": 3}
    (tmp_path / KEYTIMES_FILE).write_text(json.dumps({"version": 2, "days": [HIGH, bad]}))
    with pytest.raises(PovskyError) as info:
        read_days(tmp_path)
    text = str(info.value)
    assert text.startswith(f"{tmp_path / KEYTIMES_FILE}: day 2: 'keys' must be a list")
    (tmp_path / KEYTIMES_FILE).write_text(json.dumps({"version": 2, "days": []}))
    with pytest.raises(PovskyError, match="'days' must be a list of day sections"):
        read_days(tmp_path)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.sampled_from([0, 1, 2]), min_size=1, max_size=8))
def test_extending_never_drops_a_day(tmp_path_factory, order):
    """Whatever order days are baked in (again or not), every day baked is in the record,
    once, the last one baked last."""
    sections = [HIGH, LOW, MID]
    directory = tmp_path_factory.mktemp("days")
    for i in order:
        add_day(directory, sections[i])
    paths = [d["candidate_suns"] for d in read_days(directory)]
    want = {json.dumps(sections[i]["candidate_suns"]) for i in order}
    assert {json.dumps(p) for p in paths} == want and len(paths) == len(want)
    assert paths[-1] == sections[order[-1]]["candidate_suns"]


# --- a real key-time bake: June, then December, into one directory -----------------------


def _renders(bake: Path) -> int:
    """POV-Ray runs so far in the bake directory (one log each)."""
    return len(list((bake / "logs").glob("*.log")))


def _still(bake: Path, out: Path, date: str, **kw) -> tuple[dict, np.ndarray]:
    info = api.still(bake, output=out.with_suffix(".png"), exr=out.with_suffix(".exr"),
                     time="12:00", date=date, sky_colour="none", **PLACE, **kw)
    return info, read_exr(out.with_suffix(".exr"))


@pytest.fixture(scope="module")
def two_days(tmp_path_factory):
    root = tmp_path_factory.mktemp("keydays")
    shutil.copy(REPO / "scenes" / "interior.pov", root / "interior.pov")
    june = api.bake(root / "interior.pov", step=120, basis="keytimes", date=JUNE, **PLACE,
                    **TINY).directory
    _, before = _still(june, root / "june-before", JUNE)
    copy = root / "june-only"  # the June bake alone, for the cloudiness test
    shutil.copytree(june, copy)
    api.bake(root / "interior.pov", step=120, basis="keytimes", date=DECEMBER, **PLACE, **TINY)
    return {"bake": june, "june_before": before, "june_only": copy, "root": root}


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_june_and_december_both_compose_with_nothing_rendered(two_days, tmp_path):
    bake = two_days["bake"]
    assert len(read_days(bake)) == 2
    rendered = _renders(bake)
    info, june = _still(bake, tmp_path / "june", JUNE)
    assert info["sun_render"] is None and np.array_equal(june, two_days["june_before"])
    info, december = _still(bake, tmp_path / "december", DECEMBER)
    assert info["sun_render"] is None and float(december.max()) > 0
    assert not np.array_equal(june, december)
    assert _renders(bake) == rendered  # nothing rendered for either still
    # June baked again: nothing rendered, both days still there, June newest
    api.bake(two_days["root"] / "interior.pov", step=120, basis="keytimes", date=JUNE,
             **PLACE, **TINY)
    assert _renders(bake) == rendered and len(read_days(bake)) == 2
    info, again = _still(bake, tmp_path / "december-again", DECEMBER)
    assert np.array_equal(again, december)


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_an_edited_key_image_is_refused_naming_it(two_days, tmp_path):
    copy = tmp_path / "bake"
    shutil.copytree(two_days["bake"], copy)
    day = read_keytimes(copy, None)[0]
    edited = copy / day["keys"][0]["total"]["file"]
    shutil.copy(copy / day["keys"][-1]["total"]["file"], edited)  # another valid EXR
    result = CliRunner().invoke(main, ["still", str(copy), "--date", DECEMBER, "--time", "12:00",
                                       "--lat", "39.95", "--lon", "-75.19",
                                       "--tz", "America/New_York", "--sky-colour", "none",
                                       "-o", str(tmp_path / "s.png")])
    assert result.exit_code != 0 and "Traceback" not in result.output
    assert str(edited) in result.output and "pixel hash" in result.output
    assert not (tmp_path / "s.png").exists()


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_cloudy_still_renders_the_overcast_image_once_and_matches_a_direct_render(
        two_days, tmp_path):
    bake = two_days["june_only"]
    with pytest.raises(PovskyError) as info:  # the library's composer renders nothing
        list(KeyTimeComposer(bake).frames(read_keytimes(bake)[1].key_suns[:1], b=0.5))
    text = str(info.value)
    assert "--cloudiness" in text and "_" not in text.replace(str(bake), "")  # no function
    still, composite = _still(bake, tmp_path / "cloudy", JUNE, cloudiness=0.5)
    assert still["sun_render"]["rendered"] == 1  # the overcast image, nothing else
    assert read_record(bake)["overcast"] is not None
    again, _ = _still(bake, tmp_path / "cloudy-again", JUNE, cloudiness=0.5)
    assert again["sun_render"] is None
    direct = api.render(two_days["root"] / "interior.pov", sun=(still["azimuth"],
                                                                still["elevation"]),
                        output=tmp_path / "direct.exr", with_sun=True, cloudiness=0.5,
                        out=str(bake), **TINY)
    truth = read_exr(direct.path) * np.float32(1000.0)  # the still's EXR is in cd/m^2
    error = float(np.linalg.norm(composite - truth) / np.linalg.norm(truth))
    assert error <= 0.02, error


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_still_on_another_date_bakes_that_days_key_times_into_the_bake(two_days, tmp_path,
                                                                        capsys):
    """A June key-time bake asked for a December still: December's key times are baked into
    the same directory (said first), the still composes, June stays, and a second December
    still renders nothing."""
    bake = tmp_path / "bake"
    shutil.copytree(two_days["june_only"], bake)
    events = []
    info, december = _still(bake, tmp_path / "december", DECEMBER, progress=events.append)
    said = [e.message for e in events if e.kind == "message" and e.message]
    assert any("rendering" in m and "2026-12-21" in m for m in said), said
    assert len(read_days(bake)) >= 2 and info["sun_render"] is not None
    rendered = _renders(bake)
    again, same = _still(bake, tmp_path / "december-again", DECEMBER)
    assert again["sun_render"] is None and _renders(bake) == rendered
    assert np.array_equal(same, december)
    _, june = _still(bake, tmp_path / "june", JUNE)
    assert _renders(bake) == rendered  # June composes from its own day, nothing rendered
    direct = api.render(two_days["root"] / "interior.pov", sun=(info["azimuth"],
                                                                info["elevation"]),
                        output=tmp_path / "direct.exr", with_sun=True, out=str(bake), **TINY)
    truth = read_exr(direct.path) * np.float32(1000.0)  # the still's EXR is in cd/m^2
    error = float(np.linalg.norm(december - truth) / np.linalg.norm(truth))
    print(f"december still vs direct: {error:.5f} relative RMS")
    assert error <= 0.02, error
