"""A request-planned steerable bake (``--basis steerable``) serves every still
(:mod:`povsky.api.extend`): another date, b = 0.5 (planned clear: no overcast image) and the
CIE sky 3 each render what the bake lacks into it and compose instead of refusing "outside
this bake's key-sun basis"; ``render=False`` refuses naming what is missing; a second call
renders nothing.  One tiny real bake (48x36 draft, 21 June 10:00-14:00 hourly) is made once;
each test composes from its own copy."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from matrix_fixtures import PLACE, TINY, renders, scene_copy
from matrix_fixtures import noon_still as _still

from povsky import api
from povsky.api.extend import NotRenderedError
from povsky.images import read_exr

JUNE, DECEMBER = "2026-06-21", "2026-12-21"
DAY = {"date": JUNE, **PLACE, "start": "10:00", "end": "14:00", "step": 60}
CASES = {"other-date": {"date": DECEMBER, **PLACE},
         "b0.5": {"date": JUNE, **PLACE, "cloudiness": 0.5},
         "cie3": {"date": JUNE, **PLACE, "sky_model": "cie:3"}}


@pytest.fixture(scope="module")
def steerable_bake(tmp_path_factory):
    root = tmp_path_factory.mktemp("extend-steerable")
    job = api.bake(scene_copy(root), **DAY, **TINY, basis="steerable")
    return Path(job.directory)


@pytest.mark.povray
@pytest.mark.timeout(600)
@pytest.mark.parametrize("case", list(CASES))
def test_a_still_renders_what_the_steerable_bake_lacks_once(steerable_bake, tmp_path, case):
    bake = tmp_path / "interior.povsky"
    shutil.copytree(steerable_bake, bake)
    settings = CASES[case]
    before = renders(bake)
    with pytest.raises(NotRenderedError) as info:
        _still(bake, tmp_path / "no", render=False, **settings)
    assert str(info.value).startswith("render=False: ") and str(bake) in str(info.value)
    assert renders(bake) == before
    first = _still(bake, tmp_path / "first", **settings)
    assert renders(bake) > before
    image = read_exr(tmp_path / "first.exr")
    assert np.isfinite(image).all() and float(image.max()) > 0
    done = renders(bake)
    again = _still(bake, tmp_path / "again", **settings)
    assert again["sun_render"] is None and renders(bake) == done
    assert np.array_equal(read_exr(tmp_path / "again.exr"), image)
    del first


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_report_of_the_steerable_bake_renders_its_day_once(steerable_bake, tmp_path):
    bake = tmp_path / "interior.povsky"
    shutil.copytree(steerable_bake, bake)
    day = {"date": JUNE, **PLACE, "frames": 6, "check_frames": 3, "out": str(tmp_path / "r")}
    before = renders(bake)
    with pytest.raises(NotRenderedError) as info:  # sunrise to sunset: its sun is not there
        api.report(bake, render=False, **day)
    assert str(info.value).startswith("render=False: ") and renders(bake) == before
    first = api.report(bake, **day)
    assert renders(bake) > before and first["renders"]["bake"] > 0
    assert first["day"]["basis"] == "steerable" and len(first["day"]["cases"]) == 3
    assert first["day"]["rel_rms_max"] <= 0.02  # measured 0.014 at 48x36 draft
    done = renders(bake)
    again = api.report(bake, render=False, **day)
    assert again["renders"]["rendered_total"] == 0 and renders(bake) == done
    assert again["day"]["rel_rms"] == first["day"]["rel_rms"]
