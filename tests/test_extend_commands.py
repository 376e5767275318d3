"""Every command on a bake directory renders what it lacks (:mod:`povsky.api.extend`), or with
``render=False`` / ``--no-render`` refuses naming it: ``povsky report BAKE`` (the report's day
composed from the bake against direct renders), the mixed store (key times, then a CIE 3
still that needs the steerable basis in the same directory, then the key-time day again:
composed from key times with nothing rendered, and CIE 3 again renders nothing), and
``animate BAKE --no-render`` / ``weights BAKE --no-render`` (exit 2 naming the flag).

One tiny real bake (48x36 draft, key times of 21 June 10:00-14:00 hourly) is made once; each
test works on its own copy."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from matrix_fixtures import PLACE, TINY, renders, scene_copy

from povsky import api
from povsky.api.extend import NotRenderedError
from povsky.cli import main
from povsky.images import read_exr

JUNE, DECEMBER = "2026-06-21", "2026-12-21"
DAY = {"date": JUNE, **PLACE, "start": "10:00", "end": "14:00", "step": 60}
#: the command line's place of the requests
WHERE = ["--lat", str(PLACE["lat"]), "--lon", str(PLACE["lon"]), "--tz", PLACE["tz"]]
#: the report's day: 4 frames from sunrise to sunset (the bake holds 10:00-14:00 only), 2 checked
REPORT_DAY = {"date": JUNE, **PLACE, "frames": 4, "check_frames": 2}


@pytest.fixture(scope="module")
def keytime_bake(tmp_path_factory):
    root = tmp_path_factory.mktemp("extend-commands")
    job = api.bake(scene_copy(root), **DAY, **TINY, sky_colour="none")
    assert job.plan.basis == "keytimes"
    return Path(job.directory)


@pytest.fixture
def bake(keytime_bake, tmp_path) -> Path:
    copy = tmp_path / "interior.povsky"
    shutil.copytree(keytime_bake, copy)
    return copy


def _refused(result, bake: Path, before: int) -> str:
    """The one error line of a ``--no-render`` refusal (exit 2, nothing rendered)."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    line = result.output.strip()
    assert line.startswith("povsky: error: --no-render: ") and "\n" not in line
    assert "leave --no-render out" in line and str(bake) in line
    assert renders(bake) == before
    return line


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_report_of_a_bake_renders_what_its_day_lacks_once(bake, tmp_path):
    before = renders(bake)
    out = tmp_path / "r"
    result = CliRunner().invoke(main, [
        "report", str(bake), "--date", JUNE, *WHERE, "--frames", "4", "--check-frames", "2",
        "--out", str(out), "--no-render", "--quiet"])
    line = _refused(result, bake, before)
    assert f"3 of the 4 sunlit frames of {JUNE}" in line  # the key times cover 10:00-14:00
    assert not (out / "report.json").exists()

    first = api.report(bake, out=str(out), **REPORT_DAY)
    assert renders(bake) > before  # the day's missing key times, into the same bake
    assert first["kind"] == "bake" and first["renders"]["bake"] > 0
    day = first["day"]
    assert day["basis"] == "keytimes" and len(day["cases"]) == 2
    assert all(np.isfinite(c["day_rel_rms"]) for c in day["cases"])
    assert day["rel_rms_max"] <= 0.02  # against direct renders of the exact sky + sun
    assert json.loads((out / "report.json").read_text())["day"]["checked"] == day["checked"]
    assert (out / "report.md").read_text().startswith(f"# povsky report: {bake.resolve()}")
    assert (out / "day.csv").is_file()

    done = renders(bake)
    again = api.report(bake, out=str(out), render=False, **REPORT_DAY)  # stored now
    assert again["served"] is None and again["renders"]["rendered_total"] == 0
    assert renders(bake) == done


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_report_of_a_scene_refuses_render_false(tmp_path):
    with pytest.raises(api.ParameterError) as info:
        api.report(scene_copy(tmp_path), render=False, **REPORT_DAY)
    assert "bake directory" in str(info.value)


def _still(bake: Path, out: Path, render: bool = True, **settings) -> dict:
    return api.still(bake, output=out.with_suffix(".png"), exr=out.with_suffix(".exr"),
                     time="12:00", sky_colour="none", date=JUNE, **PLACE, render=render,
                     **settings)


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_the_mixed_store_composes_each_request_from_what_it_holds(bake, tmp_path):
    own = _still(bake, tmp_path / "own")
    assert own["basis"] == "keytimes" and own["sun_render"] is None
    held = renders(bake)
    with pytest.raises(NotRenderedError):  # CIE 3 needs the steerable basis: not there yet
        _still(bake, tmp_path / "no", render=False, sky_model="cie:3")
    assert renders(bake) == held

    cie3 = _still(bake, tmp_path / "cie3", sky_model="cie:3")  # the basis into the same bake
    assert cie3["sun_render"] is not None and renders(bake) > held
    both = renders(bake)

    again = _still(bake, tmp_path / "again", render=False)  # the key-time day, nothing new
    assert again["basis"] == "keytimes" and renders(bake) == both
    assert np.array_equal(read_exr(tmp_path / "again.exr"), read_exr(tmp_path / "own.exr"))
    cie3_again = _still(bake, tmp_path / "cie3-again", sky_model="cie:3")
    assert cie3_again["sun_render"] is None and renders(bake) == both
    assert np.array_equal(read_exr(tmp_path / "cie3-again.exr"), read_exr(tmp_path / "cie3.exr"))
    _still(bake, tmp_path / "cie3-stored", render=False, sky_model="cie:3")
    assert renders(bake) == both


@pytest.mark.povray
@pytest.mark.timeout(300)
@pytest.mark.parametrize("command", ["animate", "weights"])
def test_no_render_refuses_a_day_the_bake_lacks(bake, tmp_path, command):
    before = renders(bake)
    args = [command, str(bake), "--date", DECEMBER, *WHERE, "--no-render"]
    if command == "animate":
        args += ["--start", "11:00", "--end", "13:00", "--step", "60", "--sky-colour", "none",
                 "-o", str(tmp_path / "day.mp4")]
    line = _refused(CliRunner().invoke(main, args), bake, before)
    assert DECEMBER in line and "key-time days" in line
    assert not (tmp_path / "day.mp4").exists()
