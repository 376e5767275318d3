"""--weather on the command line and the library (`weather` in the day's settings): the file
is the place and clock, and a bad file or record is one line naming --weather, the file and
the line, before anything runs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from synthetic import make_bake
from weather_files import epw_record, write_epw

from povsky.api import settings
from povsky.cli import main
from povsky.errors import ParameterError


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory) -> Path:
    directory, _ = make_bake(tmp_path_factory.mktemp("bake"))
    return directory


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def _epw(tmp_path: Path, bad_hour: int | None = None) -> Path:
    recs = [epw_record(6, 21, h, dni=9999.0 if h == bad_hour else 500.0, dhi=120.0)
            for h in range(1, 25)]
    return write_epw(tmp_path / "site.epw", recs)


def test_weights_with_a_weather_file_use_its_place_and_clock(bake_dir, tmp_path):
    result = run("weights", str(bake_dir), "--weather", str(_epw(tmp_path)), "--date",
                 "2026-06-21", "--start", "09:00", "--end", "15:00", "--step", "60", "--json")
    assert result.exit_code == 0, result.output
    assert "povsky: note: --weather: EnergyPlus EPW file" in result.stderr
    frames = json.loads(result.stdout)["frames"]
    assert len(frames) == 7 and frames[0]["time"].startswith("2026-06-21T09:00:00-05:00")
    w = frames[3]["weather"]  # 12:00 EST: the records labelled 12:00 and 13:00 (lines 20, 21)
    assert w["lines"] == [20, 21] and w["dni"] == 500.0 and w["dhi"] == 120.0
    assert w["perez"]["sun"] and w["perez"]["zenith_luminance_kcd"] > 0
    assert len(w["perez"]["coefficients"]) == 5


@pytest.mark.parametrize(("make", "words"), [
    (lambda p: p / "none.epw", "cannot read"),
    (lambda p: (p / "b.csv").write_text("time,b\n12:00,1\n") and p / "b.csv",
     "not a weather file"),
    (lambda p: p, "not a folder"),
])
def test_bad_weather_file_is_one_line_naming_the_option(bake_dir, tmp_path, make, words):
    out = tmp_path / "out.mp4"
    result = run("animate", str(bake_dir), "--weather", str(make(tmp_path)), "--date",
                 "2026-06-21", "-o", str(out), "--quiet")
    assert result.exit_code == 2, result.output
    line = result.output.strip().splitlines()[-1]
    assert line.startswith("povsky: error: --weather: ") and words in line
    assert not out.exists() and "Traceback" not in result.output


def test_missing_record_is_named_before_anything_runs(bake_dir, tmp_path):
    path = _epw(tmp_path, bad_hour=13)
    out = tmp_path / "still.png"
    result = run("still", str(bake_dir), "--weather", str(path), "--date", "2026-06-21",
                 "--time", "12:30", "-o", str(out))
    assert result.exit_code == 2, result.output
    assert f"--weather: {path}:21: the record 06-21 13:00 has no valid DNI" in result.output
    assert not out.exists()


def test_library_names_the_weather_parameter(tmp_path):
    with pytest.raises(ParameterError) as err:
        settings.day_timeline(date="2026-06-21", weather=str(tmp_path / "none.epw"))
    assert err.value.parameter == "weather"
    path = _epw(tmp_path)
    tl = settings.day_timeline(date="2026-06-21", start="10:00", end="12:00", step=60,
                               weather=str(path))
    assert (tl.latitude, tl.longitude, tl.place) == (40.0, -75.0, "Testville")
    frames = settings.day_weather(tl, str(path))
    assert len(frames) == 3 and frames[0].sky.sky and frames[0].has_sun
    # --lat/--lon/--tz given win over the file's
    tl = settings.day_timeline(date="2026-06-21", start="10:00", end="10:00", lat=41.0,
                               lon=-74.0, tz="America/New_York", weather=str(path))
    assert tl.latitude == 41.0 and tl.times[0].utcoffset().total_seconds() == -4 * 3600
