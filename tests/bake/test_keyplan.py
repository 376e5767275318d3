"""Key times as the default basis of a one-day request with the sun (issue 22).

The basis choice is tested without renders (:func:`povsky.bake.keyplan.choose_basis` on the
requests ``plan`` builds); one tiny key-time day (48x36 draft, module-scoped) is baked and
composed through ``api.animate`` and checked against ``api.render(with_sun=True)``, then the
other commands on that bake directory (still on and off the path, weights, view).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import povsky.api.settings as _s
from povsky import api
from povsky.bake.bakedir import bake_basis, load_bake
from povsky.bake.context import BakeOptions, parse_size
from povsky.bake.keyplan import choose_basis
from povsky.bake.request import Request
from povsky.compose.keybake import load_keytime_bake
from povsky.daylight.frames import math_to_compass
from povsky.errors import ParameterError, PovskyError
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from tests.weather_files import epw_record, write_epw

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "interior.pov"
DAY = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
TINY = {"size": "48x36", "quality": "draft"}
OPTIONS = BakeOptions(size=parse_size("48x36"), quality=get_quality("draft"))
AUTO = {"sun": True, "full": False, "tolerance": None, "sun_key_spacing": None}


def _request(**day) -> Request:
    return Request.from_timeline(_s.day_timeline(**{**DAY, "step": 60, **day}))


def test_a_clear_day_with_the_sun_picks_key_times_and_says_why():
    basis, why = choose_basis("auto", _request(), OPTIONS, **AUTO)
    assert basis == "keytimes" and "one day with the sun" in why
    # a cloudiness below 1 is fine (the overcast image is added), and so is an intermediate sky
    cloudy = _request(cloudiness=0.4)
    assert choose_basis("auto", cloudy, OPTIONS, **AUTO)[0] == "keytimes"
    intermediate = BakeOptions(size=(48, 36), quality=get_quality("draft"), sky="cie:8")
    assert choose_basis("auto", _request(), intermediate, **AUTO)[0] == "keytimes"


@pytest.mark.parametrize("change, word", [
    ({"full": True}, "--full"), ({"sun": False}, "no sun"),
    ({"tolerance": 0.05}, "--tolerance"), ({"sun_key_spacing": 10.0}, "--sun-key-spacing")])
def test_steerable_settings_keep_the_steerable_basis(change, word):
    basis, why = choose_basis("auto", _request(), OPTIONS, **{**AUTO, **change})
    assert basis == "steerable" and word in why


def test_several_days_fall_back_to_the_steerable_basis():
    days = Request.from_timeline(_s.day_timeline(
        **{k: v for k, v in DAY.items() if k != "date"}, dates="2026-06-21,2026-12-21",
        step=120))
    basis, why = choose_basis("auto", days, OPTIONS, **AUTO)
    assert basis == "steerable" and "2 days" in why
    with pytest.raises(ParameterError, match="key times cannot serve") as err:
        choose_basis("keytimes", days, OPTIONS, **AUTO)
    assert err.value.parameter == "basis"


def test_a_weather_file_falls_back_to_the_steerable_basis(tmp_path):
    recs = [epw_record(6, d, h, 600.0, 120.0) for d in (21, 22) for h in range(1, 25)]
    epw = write_epw(tmp_path / "w.epw", recs)
    weather = Request.from_timeline(_s.day_timeline(date="2026-06-21", weather=str(epw),
                                                    step=60))
    basis, why = choose_basis("auto", weather, OPTIONS, **AUTO)
    assert basis == "steerable" and "own skies" in why


def test_an_overcast_cie_sky_falls_back_to_the_steerable_basis():
    overcast = BakeOptions(size=(48, 36), quality=get_quality("draft"), sky="cie:3")
    basis, why = choose_basis("auto", _request(), overcast, **AUTO)
    assert basis == "steerable" and "cie:3" in why
    night = Request(np.array([[0.0, 0.3, -0.2]]), [1.0])
    assert "above the horizon" in choose_basis("auto", night, OPTIONS, **AUTO)[1]


def test_basis_is_checked():
    with pytest.raises(ParameterError) as err:
        choose_basis("best", _request(), OPTIONS, **AUTO)
    assert err.value.parameter == "basis"
    assert choose_basis("steerable", _request(), OPTIONS, **AUTO)[0] == "steerable"


# --------------------------------------------------------------------------------------------
# one tiny key-time day, baked and composed by animate


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    root = tmp_path_factory.mktemp("keyplan")
    summary = api.animate(SCENE, output=root / "day.mp4", frames_dir=root / "frames",
                          frames_format="exr", sky_colour="none", out=str(root / "BAKE"),
                          step=120, plot=True, **DAY, **TINY)
    return root, summary


@pytest.mark.povray
@pytest.mark.timeout(240)
def test_animate_bakes_key_times_by_default_and_matches_a_direct_render(day):
    root, summary = day
    plan = summary["plan"]
    assert plan.basis == "keytimes" and summary["basis"] == "keytimes"
    text = plan.format()
    assert "basis: key times, because one day with the sun" in text
    assert "error budget 0.02 per frame" in text  # KeyTimes.format()'s split
    assert bake_basis(root / "BAKE") == "keytimes"
    assert (root / "day.mp4").stat().st_size > 0 and Path(summary["plot"]).is_file()
    # the frame at a key time against a direct render of the exact sky + sun (same settings)
    kt = load_keytime_bake(root / "BAKE").keytimes
    times = plan.request.times
    i = int(np.argmax(plan.request.suns @ kt.key_suns[1]))
    frame = read_exr(root / "frames" / f"frame_{i + 1:05d}.exr")
    az, el = (float(v) for v in math_to_compass(plan.request.suns[i]))
    direct = api.render(SCENE, sun=(az, el), output=root / "direct.exr", with_sun=True,
                        sky_colour="none", out=str(root / "BAKE"), **TINY)
    truth = read_exr(direct.path) * np.float32(1000.0)  # the frames are in cd/m^2
    assert np.linalg.norm(frame - truth) / np.linalg.norm(truth) <= 0.02, times[i]


@pytest.mark.povray
def test_commands_on_a_key_time_bake_say_what_it_serves(day, tmp_path):
    root, _ = day
    bake = root / "BAKE"
    info = api.still(bake, output=tmp_path / "noon.png", time="12:00", sky_colour="none",
                     **DAY)
    assert info["basis"] == "keytimes" and info["sun"] and info["sun_render"] is None
    # a covered time between the frames: only its direct sun is rendered (radiosity off)
    between = api.still(bake, output=tmp_path / "b.png", time="13:10", sky_colour="none",
                        **DAY)
    assert between["sun_render"]["rendered"] == 1
    # a sun position off the day's path: with rendering disabled, one line naming what is
    # missing and the flag (with rendering on it is planned into the bake: tests/test_extend_*)
    with pytest.raises(PovskyError, match="render=True"):
        api.still(bake, output=tmp_path / "north.png", sun="0,10", sky_colour="none",
                  render=False)
    # weights per key and tile (povsky.compose.keyweights), not a refusal
    table = api.weights(bake, sky_colour="none", **DAY)
    assert table["basis"] == "keytimes" and table["frames"]
    with pytest.raises(PovskyError, match="holds key times only.*--basis steerable"):
        load_bake(bake)  # a directory of key times alone has no steerable basis to load
    # the view of a key-time bake adds the steerable basis for its day; with rendering
    # disabled it says what that needs and the flag
    with pytest.raises(PovskyError, match="render=True"):
        api.view(bake, wait=False, render=False)
    again = api.animate(bake, output=tmp_path / "again.mp4", sky_colour="none", step=120,
                        plot=False, **DAY)
    assert again["basis"] == "keytimes" and again["frames"] == len(day[1]["plan"].request)
