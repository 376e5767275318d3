"""A key-time bake serves every still (:mod:`povsky.api.extend`): another date, b = 0.5, the
CIE sky 3 and a weather file's hour each render what the bake lacks into it and compose; with
``render=False`` (``--no-render``) each is refused in one line naming what is missing and the
flag; a second call renders nothing.

One tiny real bake (48x36 draft, key times of 21 June 10:00-14:00 hourly) is made once; each
test composes from its own copy."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from matrix_fixtures import PLACE, TINY, renders, scene_copy, write_two_day_epw
from matrix_fixtures import noon_still as _still

from povsky import api
from povsky.api.extend import NotRenderedError, serves
from povsky.cli import main
from povsky.errors import ParameterError
from povsky.images import read_exr

JUNE, DECEMBER = "2026-06-21", "2026-12-21"
DAY = {"date": JUNE, **PLACE, "start": "10:00", "end": "14:00", "step": 60}
#: the still of each case: its day settings and sky_model
CASES = {"other-date": {"date": DECEMBER, **PLACE},
         "b0.5": {"date": JUNE, **PLACE, "cloudiness": 0.5},
         "cie3": {"date": JUNE, **PLACE, "sky_model": "cie:3"},
         "weather": {"date": JUNE}}


@pytest.fixture(scope="module")
def keytime_bake(tmp_path_factory):
    root = tmp_path_factory.mktemp("extend-keytimes")
    scene = scene_copy(root)
    job = api.bake(scene, **DAY, **TINY, sky_colour="none")
    assert job.plan.basis == "keytimes"
    return {"bake": Path(job.directory), "epw": write_two_day_epw(root / "june.epw")}


def _copy(keytime_bake, tmp_path: Path) -> Path:
    copy = tmp_path / "interior.povsky"
    shutil.copytree(keytime_bake["bake"], copy)
    return copy


def _settings(keytime_bake, case: str) -> dict:
    s = dict(CASES[case])
    if case == "weather":
        s["weather"] = str(keytime_bake["epw"])
    return s


@pytest.mark.povray
@pytest.mark.timeout(600)
@pytest.mark.parametrize("case", list(CASES))
def test_a_still_renders_what_the_key_time_bake_lacks_once(keytime_bake, tmp_path, case):
    bake = _copy(keytime_bake, tmp_path)
    settings = _settings(keytime_bake, case)
    before = renders(bake)
    with pytest.raises(ParameterError) as info:  # render=False: refused, nothing rendered
        _still(bake, tmp_path / "no", render=False, **settings)
    assert isinstance(info.value, NotRenderedError)
    text = str(info.value)
    assert text.startswith("render=False: ") and "render=True" in text
    assert str(bake) in text and "_" not in text.replace(str(bake), "").replace(
        "render=", "")
    assert renders(bake) == before and not (tmp_path / "no.png").exists()

    first = _still(bake, tmp_path / "first", **settings)
    assert first["sun_render"] is not None and renders(bake) > before
    image = read_exr(tmp_path / "first.exr")
    assert np.isfinite(image).all() and float(image.max()) > 0
    done = renders(bake)
    again = _still(bake, tmp_path / "again", **settings)  # everything is stored now
    assert again["sun_render"] is None and renders(bake) == done
    assert np.array_equal(read_exr(tmp_path / "again.exr"), image)
    # served: no refusal (a weather hour's Perez sky too, which this order's images fit only
    # to 0.025 > the 0.02 tolerance: no image would bring it closer, the plan said so)
    stored = _still(bake, tmp_path / "stored", render=False, **settings)
    assert stored["sun_render"] is None and renders(bake) == done


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_no_render_on_the_command_line_exits_2_naming_the_flag(keytime_bake, tmp_path):
    bake = _copy(keytime_bake, tmp_path)
    before = renders(bake)
    result = CliRunner().invoke(main, [
        "still", str(bake), "--date", DECEMBER, "--time", "12:00", "--lat", str(PLACE["lat"]),
        "--lon", str(PLACE["lon"]), "--tz", PLACE["tz"], "--sky-colour", "none",
        "--no-render", "-o", str(tmp_path / "s.png")])
    assert result.exit_code == 2 and "Traceback" not in result.output
    line = result.output.strip()
    assert line.startswith("povsky: error: --no-render: ") and "\n" not in line
    assert "leave --no-render out" in line and str(bake) in line
    assert renders(bake) == before and not (tmp_path / "s.png").exists()


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_serves_says_what_a_key_time_bake_holds(keytime_bake):
    from povsky.api.settings import day_timeline
    from povsky.compose.outputs import _frame_skies

    bake = keytime_bake["bake"]
    june = day_timeline(**{**PLACE, "date": JUNE, "start": "12:00", "end": "12:00"})
    december = day_timeline(**{**PLACE, "date": DECEMBER, "start": "12:00", "end": "12:00"})
    assert serves(bake, suns=june.suns, b=june.b) is None
    text = serves(bake, suns=december.suns, b=december.b)
    assert text is not None and text.startswith(str(bake)) and "key-time days" in text
    other = serves(bake, suns=june.suns, b=june.b, skies=_frame_skies("cie:3", 1))
    assert other is not None and "steerable sky basis" in other
